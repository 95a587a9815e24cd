// STATUS "pipeline": every setting of the pipeline the daemon runs except the
// calibration maps (those are in the file STATUS "calibration" names, by its
// digest), so that a client can run the same pipeline on the same pairs
// (omegactl record writes them into a recording's header) without reading
// the daemon's configuration file.
//
// Doubles are written in the shortest form that reads back to the same bits.
#pragma once

#include <nlohmann/json.hpp>
#include <stdexcept>

#include "omega/pipeline.hpp"

namespace omega::protocol {

/// A STATUS object that lacks a field, or has one of the wrong type.
class StatusError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// `config` without its calibration, as STATUS "pipeline" carries it.
[[nodiscard]] nlohmann::ordered_json pipeline_json(const PipelineConfig& config);

/// The settings pipeline_json() wrote (calibration: the identity). Throws
/// StatusError naming the field and saying the daemon may be older than the
/// client when a field is missing.
[[nodiscard]] PipelineConfig pipeline_from_json(const nlohmann::json& pipeline);

}  // namespace omega::protocol
