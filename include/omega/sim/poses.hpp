// Calibration poses: a rig held still (or turned on a table) while both chips
// are sampled and averaged, as an operator would do it.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

#include "omega/sim/imu_errors.hpp"
#include "omega/sim/motion.hpp"
#include "omega/sim/pair_generator.hpp"
#include "omega/sim/rig.hpp"

namespace omega::sim {

/// Per-sensor averages over one pose, each sensor in its own axes.
struct PoseAverage {
  /// Means of the quantised SI readings (m/s^2, rad/s).
  std::array<Vec3, 2> accel{Vec3::Zero(), Vec3::Zero()};
  std::array<Vec3, 2> gyro{Vec3::Zero(), Vec3::Zero()};
  /// Means of the ideal readings: error-free, unquantised.
  std::array<Vec3, 2> accel_truth{Vec3::Zero(), Vec3::Zero()};
  std::array<Vec3, 2> gyro_truth{Vec3::Zero(), Vec3::Zero()};
  std::size_t samples = 0;
};

/// Averages the first `samples` pairs of a generator (samples >= 1).
[[nodiscard]] PoseAverage average_pairs(const PairGenerator& generator, std::size_t samples);

/// The rig held still with body->world rotation `orientation`, sampled
/// `samples` times at config's rate and averaged. Noise for pose number
/// `pose` comes from mix_seed(config.noise_seed, pose), so every pose of a
/// session has its own noise.
[[nodiscard]] PoseAverage average_static_pose(const Rig& rig,
                                              const std::array<ImuErrors, 2>& errors,
                                              const Quat& orientation, std::size_t samples,
                                              const PairGeneratorConfig& config,
                                              std::uint64_t pose);

/// The rig on a level turntable turning at rate_radps about world Z, the
/// body's `up_axis` (body axes) pointing up along the table's axis. The table
/// axis passes through the body origin; off-axis sensors also feel the
/// (constant) centripetal acceleration.
[[nodiscard]] PoseAverage average_turntable_pose(
    const Rig& rig, const std::array<ImuErrors, 2>& errors, const Vec3& up_axis, double rate_radps,
    std::size_t samples, const PairGeneratorConfig& config, std::uint64_t pose);

/// The body->world rotation that points the body vector `axis` straight up.
[[nodiscard]] Quat orientation_with_up(const Vec3& axis);

/// The six positions for a sensor whose axes are body_from_sensor (columns in
/// body axes), in the order +X, -X, +Y, -Y, +Z, -Z up.
[[nodiscard]] std::array<Quat, 6> six_position_orientations(
    const Mat3& body_from_sensor = Mat3::Identity());

/// n orientations drawn uniformly over the rotation group (std::mt19937_64(seed)).
[[nodiscard]] std::vector<Quat> random_orientations(std::size_t n, std::uint64_t seed);

/// A calibration session as a motion: the body held still in a cycle of
/// orientations, each for hold_s, then turned to the next over move_s by a
/// raised-cosine slew about the body origin, so that the rate and its
/// derivative are continuous and the turn shows in both gyros and
/// accelerometers. Before time 0 it rests in the first pose. (omegad's
/// simulation.profile = "poses" rehearses a guided calibration on it.)
class StillPosesMotion final : public MotionProfile {
 public:
  /// Throws std::invalid_argument for no poses, hold_s < 0 or move_s <= 0.
  StillPosesMotion(std::vector<Quat> poses, double hold_s, double move_s);
  [[nodiscard]] RigidState state(double t) const override;

 private:
  std::vector<Quat> poses_;
  double hold_s_;
  double move_s_;
};

}  // namespace omega::sim
