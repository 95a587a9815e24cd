// Rigid-body motion profiles: the true state of the body at any time.
//
// Frames: world axes have Z up and gravity (0, 0, -kStandardGravity). Body axes
// are fixed to the body; the body origin is the point whose acceleration a
// profile reports (for the pendulum, the pivot CR).
//
// Every profile is a pure function of time: state(t) depends only on t and the
// profile's parameters, never on earlier calls, and is safe to call from
// several threads at once. Profiles that need numerical integration do it at
// construction (checkpoints every 10 ms) and finish each query with at most
// ten RK4 steps of <= 1 ms from the checkpoint below t, so alpha is the exact
// derivative of omega and the orientation follows omega to ~1e-12.
#pragma once

#include <Eigen/Geometry>
#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "omega/types.hpp"

namespace omega::sim {

using Quat = Eigen::Quaterniond;

/// World gravity vector g_world = (0, 0, -kStandardGravity).
[[nodiscard]] inline Vec3 gravity_world() {
  return Vec3(0.0, 0.0, -kStandardGravity);
}

struct RigidState {
  Quat orientation = Quat::Identity();  ///< rotates body-axis vectors into world axes
  Vec3 omega = Vec3::Zero();            ///< angular rate, body axes, rad/s
  Vec3 alpha = Vec3::Zero();            ///< d(omega)/dt, body axes, rad/s^2
  Vec3 origin_accel = Vec3::Zero();     ///< acceleration of the body origin, world axes, m/s^2
};

class MotionProfile {
 public:
  virtual ~MotionProfile() = default;
  /// The state at body time t in seconds. Throws std::out_of_range (with the
  /// valid span and how to extend it) when t is outside [start_time(), end_time()].
  [[nodiscard]] virtual RigidState state(double t) const = 0;
  [[nodiscard]] virtual double start_time() const noexcept {
    return -std::numeric_limits<double>::infinity();
  }
  [[nodiscard]] virtual double end_time() const noexcept {
    return std::numeric_limits<double>::infinity();
  }
};

/// Constant rate about a body-fixed axis: omega = rate * axis, alpha = 0,
/// orientation(t) = initial * AngleAxis(rate * t, axis) (closed form).
struct ConstantSpinParams {
  Vec3 axis = Vec3::UnitZ();  ///< body axes; normalised by the profile; must be non-zero
  double rate_radps = 1.0;
  Quat initial_orientation = Quat::Identity();  ///< at t = 0
  Vec3 origin_accel = Vec3::Zero();             ///< constant, world axes
};

class ConstantSpin final : public MotionProfile {
 public:
  /// Throws std::invalid_argument for a zero axis or non-finite values.
  explicit ConstantSpin(const ConstantSpinParams& params);
  [[nodiscard]] RigidState state(double t) const override;

 private:
  ConstantSpinParams params_;
};

/// How a ramp goes from one rate to the other.
enum class RampShape : std::uint8_t {
  kLinear,  ///< constant alpha during the ramp (alpha steps at both ends)
  kSmooth,  ///< raised cosine: alpha is continuous, zero at both ends
};

/// Spin-up (rate_end > rate_start) or spin-down about a body-fixed axis:
/// rate_start until ramp_start_s, ramp over ramp_duration_s, rate_end after.
/// Orientation and rate are closed forms.
struct SpinRampParams {
  Vec3 axis = Vec3::UnitZ();  ///< body axes; normalised; must be non-zero
  double rate_start_radps = 0.0;
  double rate_end_radps = 10.0;
  double ramp_start_s = 0.0;
  double ramp_duration_s = 1.0;  ///< must be > 0
  RampShape shape = RampShape::kSmooth;
  Quat initial_orientation = Quat::Identity();  ///< at t = 0
  Vec3 origin_accel = Vec3::Zero();             ///< constant, world axes
};

class SpinRamp final : public MotionProfile {
 public:
  explicit SpinRamp(const SpinRampParams& params);
  [[nodiscard]] RigidState state(double t) const override;
  /// Rotation angle about the axis since t = 0, rad.
  [[nodiscard]] double angle(double t) const noexcept;

 private:
  SpinRampParams params_;
};

/// A smooth random 3-D tumble. Each body-axis rate is
///   omega_i(t) = mean_i + sum_k A sin(2 pi f_ki t + phi_ki),  A = rms * sqrt(2 / components),
/// with f_ki uniform in [min_frequency_hz, max_frequency_hz] and phi_ki uniform,
/// drawn from seed; alpha is the exact derivative. The origin accelerates in
/// world axes by a second sum of sinusoids in the same band, so rigs see a
/// common translational part. Orientation is integrated (RK4, quaternion).
struct RandomTumbleParams {
  std::uint64_t seed = 1;
  double duration_s = 60.0;       ///< valid span is [0, duration_s]
  double rate_rms_radps = 1.5;    ///< per body axis, of the varying part
  Vec3 mean_rate = Vec3::Zero();  ///< constant part, body axes
  double min_frequency_hz = 0.05;
  double max_frequency_hz = 1.5;
  int components = 4;                  ///< sinusoids per axis, >= 1
  double origin_accel_rms_mps2 = 1.0;  ///< per world axis; 0 for no translation
  /// If set, the rate component along this body axis is removed (omega and
  /// alpha are projected onto the plane perpendicular to it), e.g. to make the
  /// rate about a rig's baseline zero.
  std::optional<Vec3> zero_rate_about;
  Quat initial_orientation = Quat::Identity();
};

class RandomTumble final : public MotionProfile {
 public:
  explicit RandomTumble(const RandomTumbleParams& params);
  [[nodiscard]] RigidState state(double t) const override;
  [[nodiscard]] double start_time() const noexcept override { return 0.0; }
  [[nodiscard]] double end_time() const noexcept override { return duration_; }

 private:
  // Plain arrays rather than Eigen types: the attitude is integrated at
  // construction, and this inner loop is the cost of a tumble (it has to stay
  // cheap in unoptimised sanitizer builds too).
  using Coeffs = std::array<double, 4>;  ///< quaternion x, y, z, w (Eigen's order)
  using Triple = std::array<double, 3>;
  struct Sine {
    double amplitude = 0.0;
    double angular_frequency = 0.0;
    double phase = 0.0;
  };
  using AxisSines = std::array<Sine, 3>;  ///< one sinusoid per axis

  [[nodiscard]] Triple rate_at(double t) const noexcept;
  void rate_and_accel(double t, Vec3& omega, Vec3& alpha) const noexcept;
  [[nodiscard]] Triple project(const Triple& v) const noexcept;
  /// RK4 from (t0, q) over span in equal steps of at most kMaxSubstep.
  [[nodiscard]] Coeffs integrate(Coeffs q, double t0, double span) const noexcept;

  double duration_;
  Triple mean_rate_;
  std::array<double, 9> projector_;  ///< row-major; identity, or I - u u^T
  std::vector<AxisSines> rate_terms_;
  std::vector<AxisSines> accel_terms_;
  std::vector<Coeffs> checkpoints_;  ///< attitude at k * kCheckpointStep
};

}  // namespace omega::sim
