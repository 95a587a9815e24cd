// What a fused estimator's tuning (FusedConfig, omega/estimators.hpp) must
// be, checked before a filter is built. Private to the estimators.
#pragma once

#include "omega/estimators.hpp"

namespace omega::fused_detail {

/// Throws std::invalid_argument naming the setting, its value and what it
/// means, for a tuning the fused estimator cannot run with.
void check_fused_config(const FusedConfig& config);

}  // namespace omega::fused_detail
