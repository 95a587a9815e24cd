#include "protocol/pipeline_json.hpp"

#include <fmt/format.h>

#include <string_view>

namespace omega::protocol {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;

ordered_json vec_json(const Vec3& v) {
  return ordered_json::array({v.x(), v.y(), v.z()});
}

const json& field(const json& object, std::string_view name) {
  const auto it = object.find(name);
  if (it == object.end()) {
    throw StatusError(fmt::format(
        "STATUS pipeline has no \"{}\": the daemon is older than this client; upgrade omegad",
        name));
  }
  return *it;
}

double number(const json& object, std::string_view name) {
  const json& value = field(object, name);
  if (!value.is_number()) {
    throw StatusError(
        fmt::format("STATUS pipeline \"{}\" is {}, not a number", name, value.dump()));
  }
  return value.get<double>();
}

Vec3 vec(const json& object, std::string_view name) {
  const json& value = field(object, name);
  if (!value.is_array() || value.size() != 3 || !value[0].is_number() || !value[1].is_number() ||
      !value[2].is_number()) {
    throw StatusError(
        fmt::format("STATUS pipeline \"{}\" is {}, not three numbers", name, value.dump()));
  }
  return Vec3(value[0].get<double>(), value[1].get<double>(), value[2].get<double>());
}

}  // namespace

ordered_json pipeline_json(const PipelineConfig& config) {
  const AccelErrorModel& e = config.estimators.accel_errors;
  return {{"sample_rate_hz", config.sample_rate_hz},
          {"filter_order", config.filter_order},
          {"filter_cutoff_hz", config.filter_cutoff_hz},
          {"baseline_m", vec_json(config.baseline_m)},
          {"sign_axis", vec_json(config.sign_axis)},
          {"accel_noise_bandwidth_hz", e.noise_bandwidth_hz},
          {"accel_bias_sigma_mps2", e.bias_sigma_mps2},
          {"accel_scale_sigma", e.scale_sigma},
          {"accel_misalignment_sigma_rad", e.misalignment_sigma_rad},
          {"max_gap_s", config.max_gap_s},
          {"hold_on_tag_mismatch", config.hold_on_tag_mismatch},
          {"sign_from_gyro", config.estimators.fused.sign_from_gyro},
          {"gyro_bias_bound_radps", config.estimators.fused.gyro_bias_bound_radps}};
}

PipelineConfig pipeline_from_json(const json& pipeline) {
  if (!pipeline.is_object()) throw StatusError("STATUS pipeline is not an object");
  PipelineConfig config;
  config.sample_rate_hz = number(pipeline, "sample_rate_hz");
  const double order = number(pipeline, "filter_order");
  config.filter_order = static_cast<int>(order);
  if (static_cast<double>(config.filter_order) != order) {
    throw StatusError(fmt::format("STATUS pipeline \"filter_order\" {} is not whole", order));
  }
  config.filter_cutoff_hz = number(pipeline, "filter_cutoff_hz");
  config.baseline_m = vec(pipeline, "baseline_m");
  config.sign_axis = vec(pipeline, "sign_axis");
  AccelErrorModel& e = config.estimators.accel_errors;
  e.noise_bandwidth_hz = number(pipeline, "accel_noise_bandwidth_hz");
  e.bias_sigma_mps2 = number(pipeline, "accel_bias_sigma_mps2");
  e.scale_sigma = number(pipeline, "accel_scale_sigma");
  e.misalignment_sigma_rad = number(pipeline, "accel_misalignment_sigma_rad");
  config.max_gap_s = number(pipeline, "max_gap_s");
  const json& hold = field(pipeline, "hold_on_tag_mismatch");
  if (!hold.is_boolean()) {
    throw StatusError(
        fmt::format("STATUS pipeline \"hold_on_tag_mismatch\" is {}, not true or "
                    "false",
                    hold.dump()));
  }
  config.hold_on_tag_mismatch = hold.get<bool>();
  // Newer than the fields above: a daemon without them had no gyro witness.
  FusedConfig& fused = config.estimators.fused;
  if (const auto witness = pipeline.find("sign_from_gyro"); witness != pipeline.end()) {
    if (!witness->is_boolean()) {
      throw StatusError(fmt::format("STATUS pipeline \"sign_from_gyro\" is {}, not true or false",
                                    witness->dump()));
    }
    fused.sign_from_gyro = witness->get<bool>();
    fused.gyro_bias_bound_radps = number(pipeline, "gyro_bias_bound_radps");
  }
  return config;
}

}  // namespace omega::protocol
