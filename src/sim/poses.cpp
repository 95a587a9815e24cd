#include "omega/sim/poses.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <random>
#include <stdexcept>
#include <utility>

#include "detail.hpp"
#include "omega/sim/noise.hpp"

namespace omega::sim {

PoseAverage average_pairs(const PairGenerator& generator, std::size_t samples) {
  if (samples == 0) {
    throw std::invalid_argument("average_pairs: samples = 0; average at least one pair");
  }
  PoseAverage out;
  for (std::size_t k = 0; k < samples; ++k) {
    const SimPair p = generator.at(k);
    for (std::size_t i = 0; i < 2; ++i) {
      out.accel[i] += p.pair.imu[i].accel_mps2;
      out.gyro[i] += p.pair.imu[i].gyro_radps;
      out.accel_truth[i] += p.truth.accel_ideal[i];
      out.gyro_truth[i] += p.truth.gyro_ideal[i];
    }
  }
  const double n = static_cast<double>(samples);
  for (std::size_t i = 0; i < 2; ++i) {
    out.accel[i] /= n;
    out.gyro[i] /= n;
    out.accel_truth[i] /= n;
    out.gyro_truth[i] /= n;
  }
  out.samples = samples;
  return out;
}

namespace {

PoseAverage average_motion(std::shared_ptr<const MotionProfile> motion, const Rig& rig,
                           const std::array<ImuErrors, 2>& errors, std::size_t samples,
                           PairGeneratorConfig config, std::uint64_t pose) {
  config.noise_seed = mix_seed(config.noise_seed, pose);
  const PairGenerator generator(std::move(motion), rig, errors, config);
  return average_pairs(generator, samples);
}

}  // namespace

PoseAverage average_static_pose(const Rig& rig, const std::array<ImuErrors, 2>& errors,
                                const Quat& orientation, std::size_t samples,
                                const PairGeneratorConfig& config, std::uint64_t pose) {
  ConstantSpinParams still;
  still.rate_radps = 0.0;
  still.initial_orientation = orientation;
  return average_motion(std::make_shared<ConstantSpin>(still), rig, errors, samples, config, pose);
}

PoseAverage average_turntable_pose(const Rig& rig, const std::array<ImuErrors, 2>& errors,
                                   const Vec3& up_axis, double rate_radps, std::size_t samples,
                                   const PairGeneratorConfig& config, std::uint64_t pose) {
  ConstantSpinParams table;
  table.axis = up_axis;
  table.rate_radps = rate_radps;
  table.initial_orientation = orientation_with_up(up_axis);
  return average_motion(std::make_shared<ConstantSpin>(table), rig, errors, samples, config, pose);
}

Quat orientation_with_up(const Vec3& axis) {
  const double norm = axis.norm();
  detail::require(std::isfinite(norm) && norm > 1e-12, "orientation_with_up", "|axis|", norm,
                  "give a non-zero body axis");
  // FromTwoVectors also handles the antiparallel case (-Z up) deterministically.
  return Quat::FromTwoVectors(axis / norm, Vec3::UnitZ());
}

std::array<Quat, 6> six_position_orientations(const Mat3& body_from_sensor) {
  std::array<Quat, 6> out;
  for (int axis = 0; axis < 3; ++axis) {
    const Vec3 column = body_from_sensor.col(axis);
    out[static_cast<std::size_t>(2 * axis)] = orientation_with_up(column);
    out[static_cast<std::size_t>(2 * axis + 1)] = orientation_with_up(-column);
  }
  return out;
}

std::vector<Quat> random_orientations(std::size_t n, std::uint64_t seed) {
  // A normalised 4-D Gaussian is uniform on the unit quaternions.
  std::mt19937_64 engine(seed);
  std::vector<Quat> out;
  out.reserve(n);
  for (std::size_t k = 0; k < n; ++k) {
    const double x = detail::standard_normal(engine);
    const double y = detail::standard_normal(engine);
    const double z = detail::standard_normal(engine);
    const double w = detail::standard_normal(engine);
    out.push_back(Quat(w, x, y, z).normalized());
  }
  return out;
}

StillPosesMotion::StillPosesMotion(std::vector<Quat> poses, double hold_s, double move_s)
    : poses_(std::move(poses)), hold_s_(hold_s), move_s_(move_s) {
  if (poses_.empty()) throw std::invalid_argument("a cycle of poses needs at least one pose");
  if (!(hold_s_ >= 0.0) || !(move_s_ > 0.0)) {
    throw std::invalid_argument("a cycle of poses needs hold_s >= 0 and move_s > 0");
  }
}

RigidState StillPosesMotion::state(double t) const {
  const double period = hold_s_ + move_s_;
  const double since = std::max(t, 0.0);
  const double cycles = std::floor(since / period);
  const double phase = since - cycles * period;
  const auto k = static_cast<std::size_t>(cycles) % poses_.size();
  RigidState s;
  s.orientation = poses_[k];
  if (phase < hold_s_) return s;
  const Quat& next = poses_[(k + 1) % poses_.size()];
  const Eigen::AngleAxisd turn(poses_[k].conjugate() * next);  // in body axes
  const double x = std::numbers::pi * (phase - hold_s_) / move_s_;
  const double fraction = 0.5 * (1.0 - std::cos(x));
  const double rate = 0.5 * std::numbers::pi / move_s_ * std::sin(x);
  const double accel =
      0.5 * std::numbers::pi * std::numbers::pi / (move_s_ * move_s_) * std::cos(x);
  s.orientation = poses_[k] * Quat(Eigen::AngleAxisd(fraction * turn.angle(), turn.axis()));
  s.omega = rate * turn.angle() * turn.axis();
  s.alpha = accel * turn.angle() * turn.axis();
  return s;
}

}  // namespace omega::sim
