// libFuzzer target: a calibration record file. parse_calibration_toml either
// returns a validated record or throws CalibrationError naming the problem;
// any other exception escapes and is reported as a crash.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "omega/calibration.hpp"
#include "omega/calibration_record.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view text(reinterpret_cast<const char*>(data), size);
  try {
    const omega::CalibrationRecord record = omega::parse_calibration_toml(text, "fuzz.toml");
    // What was accepted must write back out (the daemon and omegactl do).
    (void)omega::write_calibration_toml(record);
  } catch (const omega::CalibrationError&) {
  }
  return 0;
}
