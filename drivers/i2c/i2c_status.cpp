#include "i2c/i2c_bus.hpp"

namespace omega {

std::string_view to_string(I2cStatus status) noexcept {
  switch (status) {
    case I2cStatus::kOk: return "ok";
    case I2cStatus::kNack: return "NACK";
    case I2cStatus::kTimeout: return "timeout";
    case I2cStatus::kBusError: return "bus error";
    case I2cStatus::kUnsupported: return "unsupported by the adapter";
    case I2cStatus::kInvalidArgument: return "invalid argument";
  }
  return "unknown I2C status";
}

}  // namespace omega
