// Two sensors fixed to the moving body, and the truth they experience.
//
// Specific force at body position p (what an ideal accelerometer reads, body axes):
//   f = R^T (a_origin - g_world) + alpha x p + omega x (omega x p)
// The difference between the sensors, with baseline d = p2 - p1, is
//   f2 - f1 = alpha x d + omega x (omega x d),
// gravity and the common translation cancelling: the identity the estimators invert.
#pragma once

#include <array>

#include "omega/sim/motion.hpp"

namespace omega::sim {

struct RigSensor {
  Vec3 position = Vec3::Zero();  ///< body axes, metres from the body origin
  /// Columns are the sensor's axes expressed in body axes (a rotation). An
  /// ideal sensor reads body_from_sensor^T times the body-axis truth.
  Mat3 body_from_sensor = Mat3::Identity();
};

struct Rig {
  std::array<RigSensor, 2> sensors{};
  /// d = p2 - p1, body axes.
  [[nodiscard]] Vec3 baseline() const { return sensors[1].position - sensors[0].position; }
};

/// Throws std::invalid_argument if the baseline is shorter than 1 mm or a
/// mount matrix is not a rotation (to 1e-9).
void check_rig(const Rig& rig);

/// The article's rig (section 1): sensor 1 at 1.77 m from CR, sensor 2 at
/// 1.77 - D, both with the same axes: p1 = (-1.77, 0, 0), p2 = (-(1.77 - D), 0, 0),
/// so d = (+D, 0, 0) (X points towards CR; see pendulum.hpp).
[[nodiscard]] Rig article_rig(double baseline_m);

/// f at body position p for a state (body axes).
[[nodiscard]] Vec3 specific_force_at(const RigidState& state, const Vec3& position);

/// alpha x d + omega x (omega x d).
[[nodiscard]] Vec3 kinematic_difference(const Vec3& omega, const Vec3& alpha, const Vec3& d);

/// Everything true about the rig at one instant.
struct RigTruth {
  double t = 0.0;
  RigidState state;
  Vec3 baseline = Vec3::Zero();    ///< d, body axes
  Vec3 omega_perp = Vec3::Zero();  ///< omega minus its component along d
  double omega_parallel = 0.0;     ///< omega . d / |d|, not observable from the pair
  Vec3 alpha_perp = Vec3::Zero();  ///< alpha minus its component along d
  /// Per sensor, body axes.
  std::array<Vec3, 2> specific_force{Vec3::Zero(), Vec3::Zero()};
  /// What an ideal accelerometer and gyro read, per sensor, in its own axes.
  std::array<Vec3, 2> accel_ideal{Vec3::Zero(), Vec3::Zero()};
  std::array<Vec3, 2> gyro_ideal{Vec3::Zero(), Vec3::Zero()};
  /// f2 - f1, body axes.
  [[nodiscard]] Vec3 specific_force_difference() const {
    return specific_force[1] - specific_force[0];
  }
};

[[nodiscard]] RigTruth rig_truth(const RigidState& state, const Rig& rig, double t);
[[nodiscard]] RigTruth rig_truth(const MotionProfile& motion, const Rig& rig, double t);

}  // namespace omega::sim
