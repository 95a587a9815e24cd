#include "recording/format.hpp"

#include <fmt/format.h>

#include <array>
#include <charconv>
#include <iterator>
#include <vector>

namespace omega::recording {
namespace {

/// The data columns, in file order; ref_omega follows when present.
constexpr std::array<std::string_view, 37> kColumns = {
    "seq",        "tick_ns",  "read_done_ns_1", "read_done_ns_2", "fsync_1",    "fsync_2",
    "pair_flags", "raw_ax_1", "raw_ay_1",       "raw_az_1",       "raw_temp_1", "raw_gx_1",
    "raw_gy_1",   "raw_gz_1", "raw_ax_2",       "raw_ay_2",       "raw_az_2",   "raw_temp_2",
    "raw_gx_2",   "raw_gy_2", "raw_gz_2",       "ax_1",           "ay_1",       "az_1",
    "gx_1",       "gy_1",     "gz_1",           "temp_c_1",       "sat_1",      "ax_2",
    "ay_2",       "az_2",     "gx_2",           "gy_2",           "gz_2",       "temp_c_2",
    "sat_2"};
constexpr std::size_t kColumnCount = kColumns.size();
constexpr std::string_view kReferenceColumn = "ref_omega";

/// sat_i bits.
constexpr int kSatAccel = 1;
constexpr int kSatGyro = 2;

std::string one_line(std::string_view text) {
  std::string out(text);
  for (char& c : out) {
    if (c == '\n' || c == '\r') c = ' ';
  }
  return out;
}

void append_affine(std::string& out, std::string_view key, const AffineMap& map) {
  fmt::format_to(std::back_inserter(out), "# {} =", key);
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) fmt::format_to(std::back_inserter(out), " {}", map.matrix(r, c));
  }
  for (int r = 0; r < 3; ++r) fmt::format_to(std::back_inserter(out), " {}", map.offset(r));
  out.push_back('\n');
}

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

template <typename T>
bool parse_number(std::string_view text, T& value) {
  text = trim(text);
  if (text.empty()) return false;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  return error == std::errc() && end == text.data() + text.size();
}

std::vector<double> parse_doubles(std::string_view text) {
  std::vector<double> out;
  text = trim(text);
  while (!text.empty()) {
    const std::size_t space = text.find(' ');
    const std::string_view word = text.substr(0, space);
    double v = 0.0;
    if (!parse_number(word, v)) return {};
    out.push_back(v);
    if (space == std::string_view::npos) break;
    text = trim(text.substr(space));
  }
  return out;
}

[[noreturn]] void fail(const std::string& where, const std::string& message) {
  throw RecordingError(where + ": " + message);
}

bool parse_bool(std::string_view text, const std::string& where, std::string_view key) {
  if (text == "true") return true;
  if (text == "false") return false;
  fail(where, fmt::format("{} = \"{}\" is not a boolean; write true or false", key, text));
}

Vec3 parse_vec3(std::string_view text, const std::string& where, std::string_view key) {
  const std::vector<double> v = parse_doubles(text);
  if (v.size() != 3) {
    fail(where,
         fmt::format("{} = \"{}\" is not three numbers; write e.g. \"0.533 0 0\"", key, text));
  }
  return Vec3(v[0], v[1], v[2]);
}

AffineMap parse_affine(std::string_view text, const std::string& where, std::string_view key) {
  const std::vector<double> v = parse_doubles(text);
  if (v.size() != 12) {
    fail(where, fmt::format("{} holds {} numbers; it needs 12: the 3x3 matrix row by row, then "
                            "the offset",
                            key, v.size()));
  }
  AffineMap map;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) map.matrix(r, c) = v[static_cast<std::size_t>(3 * r + c)];
    map.offset(r) = v[static_cast<std::size_t>(9 + r)];
  }
  return map;
}

}  // namespace

int saturation_mask(const ImuSample& s) noexcept {
  return (s.accel_saturated ? kSatAccel : 0) | (s.gyro_saturated ? kSatGyro : 0);
}

bool set_saturation(ImuSample& s, int mask) noexcept {
  if (mask < 0 || mask > (kSatAccel | kSatGyro)) return false;
  s.accel_saturated = (mask & kSatAccel) != 0;
  s.gyro_saturated = (mask & kSatGyro) != 0;
  return true;
}

std::string_view to_string(ReferenceSource source) noexcept {
  switch (source) {
    case ReferenceSource::kNone: return "none";
    case ReferenceSource::kTruth: return "truth";
    case ReferenceSource::kGyro1: return "gyro1";
  }
  return "none";
}

bool is_estimator_kind(std::string_view kind) noexcept {
  return kind == "fused" || kind == "centripetal" || kind == "tangential";
}

std::string format_header(const RecordingHeader& h) {
  std::string out;
  fmt::format_to(std::back_inserter(out), "{}{}\n", kMagic, h.version);
  out += "# docs/recording.md describes every key and column.\n";
  append_header_keys(out, h);
  for (std::size_t i = 0; i < kColumnCount; ++i) {
    if (i > 0) out.push_back(',');
    out += kColumns[i];
  }
  if (h.reference != ReferenceSource::kNone)
    fmt::format_to(std::back_inserter(out), ",{}", kReferenceColumn);
  out.push_back('\n');
  return out;
}

void append_header_keys(std::string& out, const RecordingHeader& h) {
  auto line = [&out](std::string_view key, const auto& value) {
    fmt::format_to(std::back_inserter(out), "# {} = {}\n", key, value);
  };
  auto vec = [&out](std::string_view key, const Vec3& v) {
    fmt::format_to(std::back_inserter(out), "# {} = {} {} {}\n", key, v.x(), v.y(), v.z());
  };
  line("created_utc", one_line(h.created_utc));
  line("source", one_line(h.source));
  line("simulated", h.simulated);
  line("sample_rate_hz", h.sample_rate_hz);
  line("accel_range", to_string(h.accel_range));
  line("gyro_range", to_string(h.gyro_range));
  line("filter_order", h.filter_order);
  line("filter_cutoff_hz", h.filter_cutoff_hz);
  line("estimator_kind", one_line(h.estimator_kind));
  vec("baseline_m", h.baseline_m);
  vec("sign_axis", h.sign_axis);
  line("accel_noise_bandwidth_hz", h.accel_noise_bandwidth_hz);
  line("accel_bias_sigma_mps2", h.accel_bias_sigma_mps2);
  line("accel_scale_sigma", h.accel_scale_sigma);
  line("accel_misalignment_sigma_rad", h.accel_misalignment_sigma_rad);
  line("max_gap_s", h.max_gap_s);
  line("hold_on_tag_mismatch", h.hold_on_tag_mismatch);
  line("sign_from_gyro", h.sign_from_gyro);
  line("gyro_bias_bound_radps", h.gyro_bias_bound_radps);
  line("calibration_applied", h.calibration_applied);
  line("calibration_file", one_line(h.calibration_file));
  line("calibration_method", one_line(h.calibration_method));
  line("calibration_created_utc", one_line(h.calibration_created_utc));
  line("calibration_identity", one_line(h.calibration_identity));
  line("calibration_digest", one_line(h.calibration_digest));
  append_affine(out, "calibration_accel_1", h.calibration.accel[0]);
  append_affine(out, "calibration_accel_2", h.calibration.accel[1]);
  append_affine(out, "calibration_gyro_1", h.calibration.gyro[0]);
  append_affine(out, "calibration_gyro_2", h.calibration.gyro[1]);
  line("reference", to_string(h.reference));
  for (const auto& [key, value] : h.extra) line(one_line(key), one_line(value));
}

void append_row(std::string& out, const RecordedPair& row, bool with_reference) {
  const SamplePair& p = row.pair;
  auto it = std::back_inserter(out);
  fmt::format_to(it, "{},{},{},{},{},{},{}", p.seq, p.tick_ns, p.read_done_ns[0], p.read_done_ns[1],
                 p.fsync_tag[0], p.fsync_tag[1], p.flags);
  for (const RawImu& r : p.raw) {
    fmt::format_to(it, ",{},{},{},{},{},{},{}", r.accel[0], r.accel[1], r.accel[2], r.temperature,
                   r.gyro[0], r.gyro[1], r.gyro[2]);
  }
  for (const ImuSample& s : p.imu) {
    const int sat = saturation_mask(s);
    fmt::format_to(it, ",{},{},{},{},{},{},{},{}", s.accel_mps2.x(), s.accel_mps2.y(),
                   s.accel_mps2.z(), s.gyro_radps.x(), s.gyro_radps.y(), s.gyro_radps.z(),
                   s.temperature_c, sat);
  }
  if (with_reference) fmt::format_to(it, ",{}", row.ref_omega);
  out.push_back('\n');
}

PipelineConfig pipeline_config(const RecordingHeader& h) {
  if (!is_estimator_kind(h.estimator_kind)) {
    throw RecordingError(
        fmt::format("estimator_kind \"{}\" is not known; use fused, centripetal or tangential",
                    h.estimator_kind));
  }
  PipelineConfig config;
  config.sample_rate_hz = h.sample_rate_hz;
  config.filter_order = h.filter_order;
  config.filter_cutoff_hz = h.filter_cutoff_hz;
  config.baseline_m = h.baseline_m;
  config.sign_axis = h.sign_axis;
  config.calibration = h.calibration;
  if (h.accel_noise_bandwidth_hz > 0.0) {
    config.estimators.accel_errors.noise_bandwidth_hz = h.accel_noise_bandwidth_hz;
  }
  config.estimators.accel_errors.bias_sigma_mps2 = h.accel_bias_sigma_mps2;
  config.estimators.accel_errors.scale_sigma = h.accel_scale_sigma;
  config.estimators.accel_errors.misalignment_sigma_rad = h.accel_misalignment_sigma_rad;
  config.max_gap_s = h.max_gap_s;
  config.hold_on_tag_mismatch = h.hold_on_tag_mismatch;
  config.estimators.fused.sign_from_gyro = h.sign_from_gyro;
  config.estimators.fused.gyro_bias_bound_radps = h.gyro_bias_bound_radps;
  return config;
}

void set_pipeline(RecordingHeader& h, const PipelineConfig& config) {
  h.sample_rate_hz = config.sample_rate_hz;
  h.filter_order = config.filter_order;
  h.filter_cutoff_hz = config.filter_cutoff_hz;
  h.baseline_m = config.baseline_m;
  h.sign_axis = config.sign_axis;
  const AccelErrorModel& e = config.estimators.accel_errors;
  h.accel_noise_bandwidth_hz = e.noise_bandwidth_hz;
  h.accel_bias_sigma_mps2 = e.bias_sigma_mps2;
  h.accel_scale_sigma = e.scale_sigma;
  h.accel_misalignment_sigma_rad = e.misalignment_sigma_rad;
  h.max_gap_s = config.max_gap_s;
  h.hold_on_tag_mismatch = config.hold_on_tag_mismatch;
  h.sign_from_gyro = config.estimators.fused.sign_from_gyro;
  h.gyro_bias_bound_radps = config.estimators.fused.gyro_bias_bound_radps;
  h.calibration = config.calibration;
}

void parse_header_line(std::string_view line, RecordingHeader& h, const std::string& where) {
  if (line.empty() || line.front() != '#') fail(where, "a header line must start with '#'");
  line.remove_prefix(1);
  const std::size_t eq = line.find('=');
  if (eq == std::string_view::npos) return;  // a comment
  const std::string key(trim(line.substr(0, eq)));
  const std::string_view value = trim(line.substr(eq + 1));
  const auto number = [&](auto& out) {
    if (!parse_number(value, out)) {
      fail(where, fmt::format("{} = \"{}\" is not a number", key, value));
    }
  };
  if (key == "created_utc") {
    h.created_utc = value;
  } else if (key == "source") {
    h.source = value;
  } else if (key == "simulated") {
    h.simulated = parse_bool(value, where, key);
  } else if (key == "sample_rate_hz") {
    number(h.sample_rate_hz);
  } else if (key == "accel_range") {
    const auto range = parse_accel_range(value);
    if (!range) fail(where, fmt::format("accel_range \"{}\" is not 2g, 4g, 8g or 16g", value));
    h.accel_range = *range;
  } else if (key == "gyro_range") {
    const auto range = parse_gyro_range(value);
    if (!range) fail(where, fmt::format("gyro_range \"{}\" is not 250, 500, 1000 or 2000", value));
    h.gyro_range = *range;
  } else if (key == "filter_order") {
    number(h.filter_order);
  } else if (key == "filter_cutoff_hz") {
    number(h.filter_cutoff_hz);
  } else if (key == "estimator_kind") {
    if (!is_estimator_kind(value)) {
      fail(where,
           fmt::format("estimator_kind \"{}\" is not fused, centripetal or tangential", value));
    }
    h.estimator_kind = value;
  } else if (key == "baseline_m") {
    h.baseline_m = parse_vec3(value, where, key);
  } else if (key == "sign_axis") {
    h.sign_axis = parse_vec3(value, where, key);
  } else if (key == "accel_noise_bandwidth_hz") {
    number(h.accel_noise_bandwidth_hz);
  } else if (key == "accel_bias_sigma_mps2") {
    number(h.accel_bias_sigma_mps2);
  } else if (key == "accel_scale_sigma") {
    number(h.accel_scale_sigma);
  } else if (key == "accel_misalignment_sigma_rad") {
    number(h.accel_misalignment_sigma_rad);
  } else if (key == "max_gap_s") {
    number(h.max_gap_s);
  } else if (key == "hold_on_tag_mismatch") {
    h.hold_on_tag_mismatch = parse_bool(value, where, key);
  } else if (key == "sign_from_gyro") {
    h.sign_from_gyro = parse_bool(value, where, key);
  } else if (key == "gyro_bias_bound_radps") {
    number(h.gyro_bias_bound_radps);
  } else if (key == "calibration_applied") {
    h.calibration_applied = parse_bool(value, where, key);
  } else if (key == "calibration_file") {
    h.calibration_file = value;
  } else if (key == "calibration_method") {
    h.calibration_method = value;
  } else if (key == "calibration_created_utc") {
    h.calibration_created_utc = value;
  } else if (key == "calibration_identity") {
    h.calibration_identity = value;
  } else if (key == "calibration_digest") {
    h.calibration_digest = value;
  } else if (key == "calibration_accel_1") {
    h.calibration.accel[0] = parse_affine(value, where, key);
  } else if (key == "calibration_accel_2") {
    h.calibration.accel[1] = parse_affine(value, where, key);
  } else if (key == "calibration_gyro_1") {
    h.calibration.gyro[0] = parse_affine(value, where, key);
  } else if (key == "calibration_gyro_2") {
    h.calibration.gyro[1] = parse_affine(value, where, key);
  } else if (key == "reference") {
    if (value == "none") {
      h.reference = ReferenceSource::kNone;
    } else if (value == "truth") {
      h.reference = ReferenceSource::kTruth;
    } else if (value == "gyro1") {
      h.reference = ReferenceSource::kGyro1;
    } else {
      fail(where, fmt::format("reference \"{}\" is not none, truth or gyro1", value));
    }
  } else {
    h.extra[key] = std::string(value);
  }
}

bool parse_column_line(std::string_view line, const RecordingHeader& h, const std::string& where) {
  std::size_t index = 0;
  bool reference = false;
  while (true) {
    const std::size_t comma = line.find(',');
    const std::string_view name = trim(line.substr(0, comma));
    if (index < kColumnCount) {
      if (name != kColumns[index]) {
        fail(where, fmt::format("column {} is \"{}\", expected \"{}\": this is not a format {} "
                                "recording, or its column line was edited",
                                index + 1, name, kColumns[index], kFormatVersion));
      }
    } else if (index == kColumnCount && name == kReferenceColumn) {
      reference = true;
    } else {
      fail(where, fmt::format("unexpected column \"{}\" after the {} known ones", name,
                              kColumnCount + (reference ? 1 : 0)));
    }
    ++index;
    if (comma == std::string_view::npos) break;
    line.remove_prefix(comma + 1);
  }
  if (index < kColumnCount) {
    fail(where, fmt::format("only {} columns; a format {} recording has {}", index, kFormatVersion,
                            kColumnCount));
  }
  if (reference != (h.reference != ReferenceSource::kNone)) {
    fail(where, reference ? "a ref_omega column, but the header says reference = none"
                          : "no ref_omega column, but the header names a reference");
  }
  return reference;
}

RecordedPair parse_row(std::string_view line, bool with_reference, const std::string& where) {
  std::array<std::string_view, kColumnCount + 1> fields{};
  const std::size_t expected = kColumnCount + (with_reference ? 1 : 0);
  std::size_t n = 0;
  while (true) {
    const std::size_t comma = line.find(',');
    if (n >= expected) fail(where, fmt::format("more than {} fields", expected));
    fields[n++] = line.substr(0, comma);
    if (comma == std::string_view::npos) break;
    line.remove_prefix(comma + 1);
  }
  if (n != expected) fail(where, fmt::format("{} fields; a row has {}", n, expected));
  std::size_t i = 0;
  const auto next = [&](auto& out, std::string_view what) {
    if (!parse_number(fields[i], out)) {
      fail(where, fmt::format("column {} ({}): \"{}\" is not {}", i + 1,
                              i < kColumnCount ? kColumns[i] : kReferenceColumn, fields[i], what));
    }
    ++i;
  };
  RecordedPair row;
  SamplePair& p = row.pair;
  next(p.seq, "a sequence number");
  next(p.tick_ns, "a time in ns");
  next(p.read_done_ns[0], "a time in ns");
  next(p.read_done_ns[1], "a time in ns");
  for (auto& tag : p.fsync_tag) {
    int v = 0;
    next(v, "0 or 1");
    if (v != 0 && v != 1) fail(where, fmt::format("fsync tag {} is not 0 or 1", v));
    tag = static_cast<std::uint8_t>(v);
  }
  next(p.flags, "a flag word");
  for (RawImu& r : p.raw) {
    for (auto& c : r.accel) next(c, "a 16-bit count");
    next(r.temperature, "a 16-bit count");
    for (auto& c : r.gyro) next(c, "a 16-bit count");
  }
  for (ImuSample& s : p.imu) {
    next(s.accel_mps2.x(), "a number");
    next(s.accel_mps2.y(), "a number");
    next(s.accel_mps2.z(), "a number");
    next(s.gyro_radps.x(), "a number");
    next(s.gyro_radps.y(), "a number");
    next(s.gyro_radps.z(), "a number");
    next(s.temperature_c, "a number");
    int sat = 0;
    next(sat, "a saturation mask 0..3");
    if (!set_saturation(s, sat)) fail(where, fmt::format("saturation mask {} is not 0..3", sat));
  }
  if (with_reference) next(row.ref_omega, "a rate in rad/s (or nan)");
  return row;
}

}  // namespace omega::recording
