// The calibration record's writer: TOML text from a CalibrationRecord,
// refused when the reader (calibration_record.cpp) would refuse it.
#include <array>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <string>

#include "omega/calibration_record.hpp"
#include "record_rules.hpp"

namespace omega {

namespace {

using namespace calibration_detail;

// ---- Writer. The text is emitted directly rather than through toml++'s
// formatter, for a stable key order, comments, and floats in their shortest
// exact form (toml++ 3.3 prints 0.533 as 0.53300000000000003). The reader
// (toml++) is what checks it: every record written is parsed back in tests.

std::string toml_float(double v) {
  char buf[64];
  const auto res = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip form
  std::string out(buf, res.ptr);
  if (out.find_first_of(".e") == std::string::npos) out += ".0";  // TOML floats need one
  return out;
}

std::string toml_string(std::string_view text) {
  std::string out = "\"";
  for (const char c : text) {
    switch (c) {
      case '"': out += "\\\""; break;
      case '\\': out += "\\\\"; break;
      case '\n': out += "\\n"; break;
      case '\t': out += "\\t"; break;
      case '\r': out += "\\r"; break;
      default:
        if (static_cast<unsigned char>(c) < 0x20 || c == 0x7f) {
          char esc[8];
          std::snprintf(esc, sizeof esc, "\\u%04x", static_cast<unsigned>(c));
          out += esc;
        } else {
          out += c;
        }
    }
  }
  return out + "\"";
}

std::string toml_vec3(const Vec3& v) {
  return "[" + toml_float(v.x()) + ", " + toml_float(v.y()) + ", " + toml_float(v.z()) + "]";
}

void write_channel(std::string& out, const Channel& ch, const AffineMap& map,
                   const std::vector<FitReport>& fits) {
  const std::string unit(ch.unit);
  out += "\n[sensor." + std::string(ch.name) + "]\nmatrix = [\n";
  for (int r = 0; r < 3; ++r) out += "  " + toml_vec3(map.matrix.row(r).transpose()) + ",\n";
  out += "]\noffset_" + unit + " = " + toml_vec3(map.offset) + "\n";
  for (const FitReport& f : fits) {
    out += "\n[[sensor." + std::string(ch.name) + ".fit]]\n";
    out += "method = " + toml_string(to_string(f.method)) + "\n";
    out += "rms_residual_" + unit + " = " + toml_float(f.rms_residual) + "\n";
    out += "condition_number = " + toml_float(f.condition_number) + "\n";
    out += "pose_residuals_" + unit + " = [\n";
    for (const Vec3& r : f.pose_residuals) out += "  " + toml_vec3(r) + ",\n";
    out += "]\n";
  }
}

std::string toml_date_time(std::chrono::sys_seconds t) {
  const auto day = std::chrono::floor<std::chrono::days>(t);
  const std::chrono::year_month_day ymd{day};
  const std::chrono::hh_mm_ss<std::chrono::seconds> hms{t - day};
  char buf[64];
  std::snprintf(buf, sizeof buf, "%04d-%02u-%02uT%02d:%02d:%02dZ", static_cast<int>(ymd.year()),
                static_cast<unsigned>(ymd.month()), static_cast<unsigned>(ymd.day()),
                static_cast<int>(hms.hours().count()), static_cast<int>(hms.minutes().count()),
                static_cast<int>(hms.seconds().count()));
  return buf;
}

[[noreturn]] void refuse_write(const std::string& path, const std::string& problem) {
  throw CalibrationError("cannot write calibration record: " + path + " " + problem + ".");
}

void check_writable(const CalibrationRecord& rec) {
  const std::chrono::year year =
      std::chrono::year_month_day{std::chrono::floor<std::chrono::days>(rec.created_utc)}.year();
  if (year < std::chrono::year{1} || year > std::chrono::year{9999}) {
    refuse_write("created_utc", "must lie in the years 1 to 9999 (TOML dates have four digits)");
  }
  const CalibrationConfig& cfg = rec.configuration;
  if (cfg.sample_rate_hz && !(std::isfinite(*cfg.sample_rate_hz) && *cfg.sample_rate_hz > 0.0)) {
    refuse_write("configuration.sample_rate_hz", "must be a finite number > 0");
  }
  if (cfg.baseline_m && !cfg.baseline_m->allFinite()) {
    refuse_write("configuration.baseline_m", "must be finite");
  }
  if (rec.addresses[0] == rec.addresses[1]) {
    refuse_write("sensor[1].address",
                 "equals sensor 1's; the two sensors need different addresses");
  }
  for (std::size_t i = 0; i < 2; ++i) {
    const std::string at = sensor_path(i);
    if (const std::string p = address_problem(rec.addresses[i]); !p.empty()) {
      refuse_write(at + ".address", p);
    }
    for (const Channel* ch : {&kAccel, &kGyro}) {
      const bool accel = ch == &kAccel;
      const AffineMap& map = accel ? rec.set.accel[i] : rec.set.gyro[i];
      const std::vector<FitReport>& fits = accel ? rec.accel_fits[i] : rec.gyro_fits[i];
      const std::string path = at + "." + std::string(ch->name);
      if (const std::string p = matrix_problem(map.matrix, accel && includes_in_plane(fits));
          !p.empty()) {
        refuse_write(path + ".matrix", p);
      }
      if (!map.offset.allFinite()) refuse_write(path + ".offset", "must be finite");
      for (std::size_t k = 0; k < fits.size(); ++k) {
        if (const std::string p = fit_problem(fits[k]); !p.empty()) {
          refuse_write(path + ".fit[" + std::to_string(k) + "]", p);
        }
      }
    }
  }
}

// ---- Reader.

}  // namespace

std::string write_calibration_toml(const CalibrationRecord& record) {
  check_writable(record);
  std::string out =
      "# omegad calibration record: corrected = matrix * reading + offset, per sensor and\n"
      "# channel, in SI units (m/s^2, rad/s). Layout: include/omega/calibration_record.hpp.\n";
  out += "format_version = " + std::to_string(kCalibrationFormatVersion) + "\n";
  out += "method = " + toml_string(to_string(record.method)) + "\n";
  out += "created_utc = " + toml_date_time(record.created_utc) + "\n";

  const CalibrationConfig& cfg = record.configuration;
  out += "\n[configuration]\n";
  if (!cfg.identity.empty()) out += "identity = " + toml_string(cfg.identity) + "\n";
  if (cfg.accel_range) out += "accel_range = " + toml_string(to_string(*cfg.accel_range)) + "\n";
  if (cfg.gyro_range) {
    out += "gyro_range = " + toml_string(to_string(*cfg.gyro_range)) + "  # degrees/s\n";
  }
  if (cfg.sample_rate_hz) out += "sample_rate_hz = " + toml_float(*cfg.sample_rate_hz) + "\n";
  if (cfg.baseline_m) out += "baseline_m = " + toml_vec3(*cfg.baseline_m) + "  # p2 - p1\n";

  for (std::size_t i = 0; i < 2; ++i) {
    char address[8];
    std::snprintf(address, sizeof address, "0x%02x", static_cast<unsigned>(record.addresses[i]));
    out += "\n# Sensor " + std::to_string(i + 1) + "\n[[sensor]]\naddress = " + address + "\n";
    write_channel(out, kAccel, record.set.accel[i], record.accel_fits[i]);
    write_channel(out, kGyro, record.set.gyro[i], record.gyro_fits[i]);
  }
  // The last guard of "never write what cannot be read back" (for example an
  // identity that is not valid UTF-8).
  try {
    (void)parse_calibration_toml(out, "the record being written");
  } catch (const CalibrationError& e) {
    throw CalibrationError(
        std::string("cannot write calibration record: it would not read back: ") + e.what());
  }
  return out;
}

}  // namespace omega
