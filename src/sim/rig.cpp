#include "omega/sim/rig.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

#include "detail.hpp"
#include "omega/sim/pendulum.hpp"

namespace omega::sim {

void check_rig(const Rig& rig) {
  const double length = rig.baseline().norm();
  detail::require(std::isfinite(length) && length >= 1e-3, "Rig", "|p2 - p1|", length,
                  "place the two sensors at least 1 mm apart (finite positions, metres)");
  for (std::size_t i = 0; i < rig.sensors.size(); ++i) {
    const Mat3& m = rig.sensors[i].body_from_sensor;
    const double off = (m.transpose() * m - Mat3::Identity()).norm();
    if (!(off < 1e-9 && m.determinant() > 0.0)) {
      throw std::invalid_argument("Rig: sensor " + std::to_string(i + 1) +
                                  " body_from_sensor is not a rotation (|M^T M - I| = " +
                                  detail::num(off) + "); give an orthonormal, right-handed matrix");
    }
  }
}

Rig article_rig(double baseline_m) {
  detail::require(std::isfinite(baseline_m) && baseline_m > 0.0 && baseline_m < kArticleOuterRadius,
                  "article_rig", "baseline_m", baseline_m,
                  "give 0 < D < 1.77 m (the inner sensor must stay outside CR)");
  Rig rig;
  rig.sensors[0].position = Vec3(-kArticleOuterRadius, 0.0, 0.0);
  rig.sensors[1].position = Vec3(-(kArticleOuterRadius - baseline_m), 0.0, 0.0);
  return rig;
}

Vec3 specific_force_at(const RigidState& state, const Vec3& position) {
  const Vec3 translational = state.orientation.conjugate() * (state.origin_accel - gravity_world());
  return translational + kinematic_difference(state.omega, state.alpha, position);
}

Vec3 kinematic_difference(const Vec3& omega, const Vec3& alpha, const Vec3& d) {
  return alpha.cross(d) + omega.cross(omega.cross(d));
}

RigTruth rig_truth(const RigidState& state, const Rig& rig, double t) {
  RigTruth truth;
  truth.t = t;
  truth.state = state;
  truth.baseline = rig.baseline();
  const double length = truth.baseline.norm();
  const Vec3 unit = length > 0.0 ? Vec3(truth.baseline / length) : Vec3::Zero();
  truth.omega_parallel = state.omega.dot(unit);
  truth.omega_perp = state.omega - truth.omega_parallel * unit;
  truth.alpha_perp = state.alpha - state.alpha.dot(unit) * unit;
  for (std::size_t i = 0; i < rig.sensors.size(); ++i) {
    const RigSensor& sensor = rig.sensors[i];
    truth.specific_force[i] = specific_force_at(state, sensor.position);
    truth.accel_ideal[i] = sensor.body_from_sensor.transpose() * truth.specific_force[i];
    truth.gyro_ideal[i] = sensor.body_from_sensor.transpose() * state.omega;
  }
  return truth;
}

RigTruth rig_truth(const MotionProfile& motion, const Rig& rig, double t) {
  return rig_truth(motion.state(t), rig, t);
}

}  // namespace omega::sim
