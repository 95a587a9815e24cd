#include "fused_config.hpp"

#include <cmath>
#include <stdexcept>
#include <string>

namespace omega::fused_detail {
namespace {

void check_positive(double value, const char* name, const char* meaning) {
  if (!(value > 0.0) || !std::isfinite(value)) {
    throw std::invalid_argument(std::string("fused estimator: ") + name + " = " +
                                std::to_string(value) + " must be positive and finite (" + meaning +
                                ")");
  }
}

}  // namespace

void check_fused_config(const FusedConfig& config) {
  check_positive(config.converged_sigma_radps, "converged_sigma_radps",
                 "rad/s; the 1-sigma below which the rate counts as converged");
  check_positive(config.initial_rate_sigma_radps, "initial_rate_sigma_radps",
                 "rad/s; the 1-sigma of the rate when starting from rest");
  check_positive(config.rest_rate_sigma_radps, "rest_rate_sigma_radps",
                 "rad/s; the 1-sigma of the rate pinned to zero at rest");
  check_positive(config.still_block_s, "still_block_s",
                 "s; the block length of the stillness test, e.g. 0.1");
  if (config.still_blocks < 1) {
    throw std::invalid_argument(
        "fused estimator: still_blocks = " + std::to_string(config.still_blocks) +
        " must be at least 1 (blocks of stillness before zero-rate updates)");
  }
  check_positive(config.coast_jerk_sigma_radps3, "coast_jerk_sigma_radps3",
                 "rad/s^3; how fast alpha may change while it is not measured");
  check_positive(config.gyro_bias_bound_radps, "gyro_bias_bound_radps",
                 "rad/s; the largest bias the gyros' rate may carry, e.g. 0.35 (20 deg/s)");
  if (!(config.rate_model_noise >= 0.0) || !std::isfinite(config.rate_model_noise)) {
    throw std::invalid_argument(
        "fused estimator: rate_model_noise = " + std::to_string(config.rate_model_noise) +
        " must be zero or positive, (rad/s)^2/s");
  }
}

}  // namespace omega::fused_detail
