// The pipeline omegad runs, from its configuration: the one place that turns
// omegad.toml's settings into a PipelineConfig. The sampler runs it and the
// recorder writes it into a recording's header (recording::set_pipeline), so
// a replay runs the same pipeline.
#pragma once

#include "omega/affine.hpp"
#include "omega/pipeline.hpp"
#include "omegad/config.hpp"

namespace omega::service {

[[nodiscard]] PipelineConfig daemon_pipeline_config(const Config& config,
                                                    const CalibrationSet& calibration);

}  // namespace omega::service
