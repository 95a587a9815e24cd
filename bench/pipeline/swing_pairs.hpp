// The pairs both pipeline benchmarks feed in: the article's arm swinging
// from 30 degrees, D = 0.533 m, residual calibration errors and datasheet
// noise, as the pipeline sees them in service. Generated before any timing.
#pragma once

#include <memory>
#include <vector>

#include "omega/pipeline.hpp"
#include "omega/sim/imu_errors.hpp"
#include "omega/sim/pair_generator.hpp"
#include "omega/sim/pendulum.hpp"
#include "omega/sim/rig.hpp"

namespace omega::bench {

inline constexpr double kBaselineM = 0.533;

inline std::vector<SamplePair> swing_pairs(double rate_hz, std::size_t count) {
  const auto pendulum = std::make_shared<sim::PendulumMotion>(sim::article_pendulum(30.0));
  sim::PairGeneratorConfig config;
  config.sample_rate_hz = rate_hz;
  config.accel_range = AccelRange::k4g;
  config.gyro_range = GyroRange::k500dps;
  const sim::PairGenerator generator(
      pendulum, sim::article_rig(kBaselineM),
      sim::draw_rig_errors(sim::ErrorSigmas::residual_after_calibration(), 1), config);
  std::vector<SamplePair> pairs;
  pairs.reserve(count);
  for (std::size_t k = 0; k < count; ++k) pairs.push_back(generator.at(k).pair);
  return pairs;
}

/// The daemon's pipeline for those pairs (config/sim.toml's filter and estimators).
inline PipelineConfig swing_pipeline_config(double rate_hz) {
  PipelineConfig config;
  config.sample_rate_hz = rate_hz;
  config.baseline_m = Vec3(kBaselineM, 0.0, 0.0);
  config.sign_axis = Vec3::UnitY();
  return config;
}

}  // namespace omega::bench
