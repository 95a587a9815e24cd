#include "omegad/calibration_file.hpp"

#include <fmt/chrono.h>
#include <fmt/format.h>

#include <cerrno>
#include <chrono>
#include <cstring>
#include <fstream>
#include <sstream>

#include "omega/calibration.hpp"
#include "omega/calibration_record.hpp"
#include "omega/pipeline.hpp"

namespace omega::service {

CalibrationLoad load_calibration_file(const std::string& path, const Config& config) {
  CalibrationLoad load;
  load.identity.file = path;
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    const int err = errno;
    load.missing = err == ENOENT;
    load.error = fmt::format("cannot read calibration file {}: {}{}", path, std::strerror(err),
                             load.missing ? "; write one with the calibration procedure "
                                            "(docs/configuration.md, [calibration])"
                                          : "");
    return load;
  }
  std::ostringstream text;
  text << in.rdbuf();
  const std::string bytes = text.str();

  CalibrationRecord record;
  try {
    record = parse_calibration_toml(bytes, path);
  } catch (const CalibrationError& error) {
    load.error = error.what();
    return load;
  }
  if (record.addresses != config.sensors.addresses) {
    load.error = fmt::format(
        "{}: the calibration is for sensors at 0x{:02x}/0x{:02x}, the configuration has "
        "0x{:02x}/0x{:02x}; calibrate this rig or fix sensors.address_1/address_2",
        path, record.addresses[0], record.addresses[1], config.sensors.addresses[0],
        config.sensors.addresses[1]);
    return load;
  }
  omega::CalibrationConfig running;
  running.accel_range = config.sensors.accel_range;
  running.gyro_range = config.sensors.gyro_range;
  running.baseline_m = config.estimator.baseline_m;
  if (const auto mismatch = configuration_mismatch(record.configuration, running)) {
    load.error = fmt::format(
        "{}: taken with another configuration: {}; calibrate again with this "
        "configuration",
        path, *mismatch);
    return load;
  }
  if (const std::string problem = validate_calibration(record.set); !problem.empty()) {
    load.error = fmt::format("{}: {}", path, problem);
    return load;
  }
  load.set = record.set;
  load.identity.applied = true;
  load.identity.method = std::string(to_string(record.method));
  load.identity.created_utc = fmt::format("{:%Y-%m-%dT%H:%M:%SZ}", record.created_utc);
  load.identity.identity = record.configuration.identity;
  load.identity.digest = fnv1a64_hex(bytes);
  load.identity.loaded_utc =
      fmt::format("{:%Y-%m-%dT%H:%M:%SZ}",
                  std::chrono::floor<std::chrono::seconds>(std::chrono::system_clock::now()));
  return load;
}

}  // namespace omega::service
