// What the accuracy and restart benches share: the article's rig on a motion,
// its chips' errors drawn from a seed, the daemon's pipeline for it, and the
// reference (the true rate through that pipeline's own low-pass).
#pragma once

#include <cstdint>
#include <memory>
#include <utility>

#include "omega/bessel.hpp"
#include "omega/pipeline.hpp"
#include "omega/sim/imu_errors.hpp"
#include "omega/sim/motion.hpp"
#include "omega/sim/pair_generator.hpp"
#include "omega/sim/pendulum.hpp"
#include "omega/sim/rig.hpp"

namespace omega::bench {

/// The article's rig with baseline `baseline_m` on `motion`, both chips'
/// errors drawn from `sigmas` and `seed`, sampled at `rate_hz`.
inline sim::PairGenerator article_generator(std::shared_ptr<const sim::MotionProfile> motion,
                                            double baseline_m, const sim::ErrorSigmas& sigmas,
                                            double rate_hz, std::uint64_t seed) {
  sim::PairGeneratorConfig config;
  config.sample_rate_hz = rate_hz;
  config.noise_seed = seed;
  return sim::PairGenerator(std::move(motion), sim::article_rig(baseline_m),
                            sim::draw_rig_errors(sigmas, seed), config);
}

/// The pipeline as the daemon runs it for that rig: rate about Y.
inline PipelineConfig article_pipeline_config(const sim::PairGenerator& generator) {
  PipelineConfig config;
  config.sample_rate_hz = generator.config().sample_rate_hz;
  config.baseline_m = generator.rig().baseline();
  config.sign_axis = Vec3::UnitY();
  return config;
}

/// The true rate about Y through the pipeline's own low-pass, started
/// steady at `initial_radps`: what a perfect gyro shows after that filter.
inline BesselFilter reference_filter(const PipelineConfig& config, double initial_radps) {
  BesselFilter filter(
      design_bessel_lowpass(config.filter_order, config.filter_cutoff_hz, config.sample_rate_hz));
  filter.reset_steady(initial_radps);
  return filter;
}

}  // namespace omega::bench
