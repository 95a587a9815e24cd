// The I2C operations the MPU-9150 needs, and nothing more.
//
// Every call returns a typed status and never throws: these sit on the
// sampling path, where an exception would be a latency spike at best.
#pragma once

#include <cstdint>
#include <span>
#include <string>
#include <string_view>

namespace omega {

enum class I2cStatus : std::uint8_t {
  kOk,
  kNack,             ///< no acknowledge (ENXIO, EREMOTEIO): address or register not acknowledged
  kTimeout,          ///< the adapter timed out or the bus is stuck (ETIMEDOUT, EAGAIN)
  kBusError,         ///< arbitration lost, I/O error, or any other adapter failure (EIO, EPROTO...)
  kUnsupported,      ///< the adapter lacks this kind of transfer
  kInvalidArgument,  ///< a length or address outside what the call allows
};

std::string_view to_string(I2cStatus status) noexcept;

/// Largest block one read_block may transfer (SMBus I2C block read limit).
inline constexpr std::size_t kI2cMaxBlock = 32;

class I2cBus {
 public:
  virtual ~I2cBus() = default;
  virtual I2cStatus write_byte(std::uint8_t address, std::uint8_t reg,
                               std::uint8_t value) noexcept = 0;
  virtual I2cStatus read_byte(std::uint8_t address, std::uint8_t reg,
                              std::uint8_t& value) noexcept = 0;
  /// Reads out.size() (1..kI2cMaxBlock) consecutive registers starting at reg.
  virtual I2cStatus read_block(std::uint8_t address, std::uint8_t reg,
                               std::span<std::uint8_t> out) noexcept = 0;
  /// Human-readable name for messages, e.g. "/dev/i2c-1" or "fake bus".
  [[nodiscard]] virtual std::string name() const = 0;
};

}  // namespace omega
