// The article's impact-test pendulum: a rigid arm pivoting at CR about body Y.
//
// Axes (the article's, section 1): sensor X along the arm, Y the rotation
// axis, Z tangential in the swing plane. X points from the sensor towards CR,
// i.e. up when the arm hangs: the article's five-angle table reads X = +1 g at
// 0 deg and Z = +sin(theta) g at arm angle theta, which fixes both signs. The
// body origin is CR, which does not move, so origin_accel is zero and a sensor
// at radius r sits at body position (-r, 0, 0).
//
// World: pivot axis = world Y, world Z up. The arm hangs down at theta = 0;
// orientation(theta) = AngleAxis(theta - pi/2, world Y), so body X in world is
// (sin theta, 0, cos theta) and omega = (0, theta', 0) in body axes.
//
// Dynamics (physical pendulum with viscous damping):
//   theta'' = -(m g l / I) sin(theta) - c theta'
// with m the mass, l the distance from CR to the centre of mass, I the moment
// of inertia about CR, c = damping_per_s. Energy E = I theta'^2 / 2 +
// m g l (1 - cos theta) then obeys dE/dt = -c I theta'^2.
//
// Release: the arm is held at release_angle_rad for t < 0 and let go at t = 0.
// With release_period_s > 0 it is caught and released again periodically, at
// turning points on the release side (theta' = 0 there, so the rate is
// continuous; the angle steps back up from the decayed amplitude).
#pragma once

#include <array>
#include <vector>

#include "omega/sim/motion.hpp"

namespace omega::sim {

struct PendulumParams {
  double mass_kg = 0.0;
  double pivot_to_com_m = 0.0;                  ///< l
  double inertia_kgm2 = 0.0;                    ///< I about the pivot CR
  double damping_per_s = 0.0;                   ///< c >= 0
  double release_angle_rad = 30.0 * kDegToRad;  ///< |angle| < 180 deg
  /// 0: released once at t = 0. > 0: released again every period, the period
  /// being moved to the nearest release-side turning point (see
  /// PendulumMotion::release_period()); must be at least about one swing.
  double release_period_s = 0.0;
  /// Span simulated when not periodic; queries beyond it throw.
  double duration_s = 600.0;

  /// m g l / I, the square of the small-angle natural frequency, 1/s^2.
  [[nodiscard]] double natural_frequency_squared() const noexcept {
    return mass_kg * kStandardGravity * pivot_to_com_m / inertia_kgm2;
  }
  /// 2 pi sqrt(I / (m g l)).
  [[nodiscard]] double small_angle_period() const noexcept;
};

/// An arm that fits the article (which gives no masses): a uniform steel bar
/// 1.85 m long of 8 kg, carrying a 20 kg striker head centred at 1.70 m from CR
/// (a 0.2 m x 0.1 m block in the swing plane), the outer sensor at 1.77 m on
/// the head. This gives
///   m = 28 kg, l = 41.4 / 28 = 1.47857 m,
///   I = 8 * 1.85^2 / 3 + 20 * 1.70^2 + 20 * (0.2^2 + 0.1^2) / 12 = 67.0100 kg m^2,
/// equivalent length I / (m l) = 1.6186 m, small-angle period 2.5526 s, and
/// peak rates of 0.643, 1.274, 1.884 rad/s (36.8, 73.0, 107.9 deg/s) from 15,
/// 30, 45 deg. At 45 deg the outer sensor peaks at 1.64 g: inside +-2 g.
[[nodiscard]] PendulumParams article_pendulum(double release_angle_deg, double damping_per_s = 0.0);

class PendulumMotion final : public MotionProfile {
 public:
  /// Throws std::invalid_argument naming the bad parameter and what is allowed.
  explicit PendulumMotion(const PendulumParams& params);

  [[nodiscard]] RigidState state(double t) const override;
  [[nodiscard]] double end_time() const noexcept override;

  struct Swing {
    double theta = 0.0;       ///< rad, 0 = hanging
    double theta_dot = 0.0;   ///< rad/s
    double theta_ddot = 0.0;  ///< rad/s^2
  };
  [[nodiscard]] Swing swing(double t) const;
  /// I theta'^2 / 2 + m g l (1 - cos theta), J.
  [[nodiscard]] double energy(double t) const;
  /// The effective re-release period (a release-side turning point), or 0.
  [[nodiscard]] double release_period() const noexcept { return period_; }
  [[nodiscard]] const PendulumParams& params() const noexcept { return params_; }

 private:
  using Phase = std::array<double, 2>;  ///< theta, theta_dot
  [[nodiscard]] Phase derivative(const Phase& x) const noexcept;
  [[nodiscard]] Phase rk4(const Phase& x, double h) const noexcept;
  [[nodiscard]] Phase advance(const Phase& x, double span) const noexcept;
  [[nodiscard]] double find_release_period(double target) const;
  [[nodiscard]] Phase phase_at(double t) const;

  PendulumParams params_;
  double w2_;      ///< m g l / I
  double period_;  ///< 0 when released only once
  std::vector<Phase> checkpoints_;
};

/// Article facts (section 1): outer sensor radius and the three baselines.
inline constexpr double kArticleOuterRadius = 1.77;
inline constexpr std::array<double, 3> kArticleBaselines = {0.533, 0.833, 1.133};
inline constexpr std::array<double, 3> kArticleReleaseAnglesDeg = {15.0, 30.0, 45.0};

}  // namespace omega::sim
