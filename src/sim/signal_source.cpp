#include "omega/sim/signal_source.hpp"

#include <algorithm>
#include <stdexcept>
#include <string>
#include <utility>

#include "omega/sim/noise.hpp"

namespace omega::sim {

std::uint64_t sensor_noise_seed(std::uint64_t seed, std::size_t sensor) noexcept {
  // Offset from the error-drawing streams of draw_rig_errors (keys 0 and 1),
  // so a caller who passes one seed to both gets unrelated numbers.
  return mix_seed(seed, 0x4E01'5E00ULL + sensor);
}

namespace {

const Rig& checked(const Rig& rig) {
  check_rig(rig);
  return rig;
}

std::size_t checked_sensor(std::size_t sensor) {
  if (sensor > 1) {
    throw std::invalid_argument("SimulatedImuSource: sensor = " + std::to_string(sensor) +
                                "; give 0 (sensor 1) or 1 (sensor 2)");
  }
  return sensor;
}

}  // namespace

SimulatedImuSource::SimulatedImuSource(std::shared_ptr<const MotionProfile> motion, const Rig& rig,
                                       std::size_t sensor, const ImuErrors& errors,
                                       const SourceNoise& noise, MonoNs t0_ns)
    : motion_(std::move(motion)),
      rig_(checked(rig)),
      sensor_(checked_sensor(sensor)),
      model_(errors, sensor_noise_seed(noise.seed, sensor), noise.accel_bandwidth_hz,
             noise.gyro_bandwidth_hz),
      t0_ns_(t0_ns) {
  if (!motion_) {
    throw std::invalid_argument(
        "SimulatedImuSource: no motion profile; pass one (e.g. a "
        "PendulumMotion)");
  }
}

ImuSample SimulatedImuSource::sample(MonoNs t) noexcept {
  double ts = sim_time(t);
  if (ts < motion_->start_time() || ts > motion_->end_time()) {
    ++out_of_span_;
    ts = std::clamp(ts, motion_->start_time(), motion_->end_time());
  }
  RigidState state;
  try {
    state = motion_->state(ts);
  } catch (...) {
    ++out_of_span_;
    return last_;
  }
  const RigSensor& sensor = rig_.sensors[sensor_];
  const Vec3 accel =
      sensor.body_from_sensor.transpose() * specific_force_at(state, sensor.position);
  const Vec3 rate = sensor.body_from_sensor.transpose() * state.omega;
  last_ = model_.output(accel, rate, ts, static_cast<std::uint64_t>(t - t0_ns_));
  return last_;
}

RigTruth SimulatedImuSource::truth(MonoNs t) const {
  return rig_truth(*motion_, rig_, sim_time(t));
}

std::array<std::unique_ptr<SimulatedImuSource>, 2> make_sources(
    const std::shared_ptr<const MotionProfile>& motion, const Rig& rig,
    const std::array<ImuErrors, 2>& errors, const SourceNoise& noise, MonoNs t0_ns) {
  return {std::make_unique<SimulatedImuSource>(motion, rig, 0, errors[0], noise, t0_ns),
          std::make_unique<SimulatedImuSource>(motion, rig, 1, errors[1], noise, t0_ns)};
}

}  // namespace omega::sim
