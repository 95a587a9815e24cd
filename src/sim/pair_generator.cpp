#include "omega/sim/pair_generator.hpp"

#include <cmath>
#include <stdexcept>
#include <utility>

#include "detail.hpp"
#include "omega/sim/signal_source.hpp"

namespace omega::sim {

namespace {

MonoNs period_from_rate(double rate_hz) {
  detail::require(std::isfinite(rate_hz) && rate_hz >= 1.0 && rate_hz <= 1e6, "PairGenerator",
                  "sample_rate_hz", rate_hz, "give a rate from 1 Hz to 1 MHz");
  return std::llround(1e9 / rate_hz);
}

double bandwidth_of(const PairGeneratorConfig& config) {
  detail::require(std::isfinite(config.noise_bandwidth_hz) && config.noise_bandwidth_hz >= 0.0,
                  "PairGenerator", "noise_bandwidth_hz", config.noise_bandwidth_hz,
                  "give 0 (Nyquist, sample_rate_hz / 2) or a bandwidth in Hz");
  return config.noise_bandwidth_hz > 0.0 ? config.noise_bandwidth_hz : config.sample_rate_hz / 2.0;
}

ImuErrorModel model_for(const std::array<ImuErrors, 2>& errors, const PairGeneratorConfig& config,
                        std::size_t sensor) {
  const double bandwidth = bandwidth_of(config);
  return ImuErrorModel(errors[sensor], sensor_noise_seed(config.noise_seed, sensor), bandwidth,
                       bandwidth);
}

}  // namespace

PairGenerator::PairGenerator(std::shared_ptr<const MotionProfile> motion, const Rig& rig,
                             const std::array<ImuErrors, 2>& errors,
                             const PairGeneratorConfig& config)
    : motion_(std::move(motion)),
      rig_(rig),
      config_(config),
      period_ns_(period_from_rate(config.sample_rate_hz)),
      models_{model_for(errors, config, 0), model_for(errors, config, 1)} {
  if (!motion_) {
    throw std::invalid_argument(
        "PairGenerator: no motion profile; pass one (e.g. a "
        "PendulumMotion)");
  }
  check_rig(rig_);
}

MonoNs PairGenerator::tick_of(std::uint64_t seq) const noexcept {
  return config_.t0_ns + static_cast<MonoNs>(seq) * period_ns_;
}

double PairGenerator::time_of(std::uint64_t seq) const noexcept {
  return sim_seconds(tick_of(seq), config_.t0_ns);
}

SimPair PairGenerator::at(std::uint64_t seq) const {
  const MonoNs tick = tick_of(seq);
  const double t = sim_seconds(tick, config_.t0_ns);
  const auto key = static_cast<std::uint64_t>(tick - config_.t0_ns);
  SimPair out;
  out.truth = rig_truth(*motion_, rig_, t);
  out.pair.seq = seq;
  out.pair.tick_ns = tick;
  out.pair.read_done_ns = {tick, tick};
  out.pair.fsync_tag = {1, 1};
  out.pair.flags = kPairHardwareSync;
  for (std::size_t i = 0; i < 2; ++i) {
    out.analog[i] = models_[i].output(out.truth.accel_ideal[i], out.truth.gyro_ideal[i], t, key);
    out.pair.raw[i] = quantize(out.analog[i], config_.accel_range, config_.gyro_range);
    out.pair.imu[i] = to_si(out.pair.raw[i], config_.accel_range, config_.gyro_range);
  }
  return out;
}

}  // namespace omega::sim
