// Loading the calibration file named by calibration.file, at start-up and at
// SIGHUP, on the server thread (file I/O and parsing never touch the
// sampling thread). A file that cannot be used is refused whole, with the
// reason; the caller keeps whatever calibration it had.
#pragma once

#include <optional>
#include <string>

#include "omega/affine.hpp"
#include "omegad/config.hpp"

namespace omega::service {

/// What identifies the calibration in effect, for STATUS and the log.
struct CalibrationIdentity {
  std::string file;         ///< as configured; empty when none is configured
  bool applied = false;     ///< a file's calibration is in effect (else the identity map)
  std::string method;       ///< the record's method
  std::string created_utc;  ///< the record's creation time, ISO 8601
  std::string identity;     ///< the record's free-form configuration.identity
  std::string digest;       ///< FNV-1a 64 of the file's bytes, hex: tells two files apart
  std::string loaded_utc;   ///< when this daemon loaded it
};

struct CalibrationLoad {
  std::optional<CalibrationSet> set;  ///< empty when the file was refused or is missing
  CalibrationIdentity identity;
  bool missing = false;  ///< the file does not exist
  std::string error;     ///< why the file was refused: names the file, the line and the fix
};

/// Reads, parses and checks a record against the running configuration
/// (addresses, ranges, baseline) and for finite values.
CalibrationLoad load_calibration_file(const std::string& path, const Config& config);

}  // namespace omega::service
