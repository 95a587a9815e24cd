// A model of the AK8975 magnetometer: register file, single-measurement timing,
// DRDY/ST2 semantics and the fuse ROM. It sits on the FakeMpu9150's auxiliary
// bus and is reached either by that chip's I2C master or, with I2C bypass on,
// from the main bus (it is a FakeI2cDevice for that case).
//
// Single measurement (AK 6.3, 8.3.3-8.3.6): writing CNTL = 1 starts a
// measurement that ends measurement_ns later with DRDY set in ST1, the data
// registers updated and CNTL back to power-down. Reading any data register or
// ST2 clears DRDY; reading data while a measurement runs sets DERR in ST2,
// which clears when ST2 is read. A field beyond the 13-bit range sets HOFL
// (cleared when the next measurement starts) and the data saturate.
// Mode writes during a measurement are ignored. ASA reads are only correct in
// fuse-ROM mode (AK 8.1); other modes read 0x00 there.
// Not thread-safe: its owner (FakeMpu9150) serialises access.
#pragma once

#include <array>
#include <cstdint>

#include "clock/clock.hpp"
#include "i2c/fake_i2c_bus.hpp"
#include "mpu9150/ak8975_registers.hpp"
#include "omega/types.hpp"

namespace omega {

struct FakeAk8975Options {
  std::uint8_t wia = ak8975::kWiaValue;
  std::array<std::uint8_t, 3> asa{0xB1, 0xB3,
                                  0xA8};  ///< fuse ROM, typical parts are near 0xA0-0xB8
  MonoNs measurement_ns = ak8975::kMeasurementTypicalNs;
  Vec3 field_ut{23.0, -4.0, -41.0};  ///< true field in the AK8975's axes
};

class FakeAk8975 final : public FakeI2cDevice {
 public:
  FakeAk8975(Clock& clock, FakeAk8975Options options) noexcept;

  bool write_register(std::uint8_t reg, std::uint8_t value) noexcept override;
  std::uint8_t read_register(std::uint8_t reg) noexcept override;
  void read_registers(std::uint8_t first, std::span<std::uint8_t> out) noexcept override;
  void power_on_reset() noexcept override;

  /// The same operations at an explicit instant, for the MPU-9150's master,
  /// whose transactions happen at its own sample instants.
  bool write_at(MonoNs t, std::uint8_t reg, std::uint8_t value) noexcept;
  std::uint8_t read_at(MonoNs t, std::uint8_t reg) noexcept;
  /// A burst read with the AK8975's auto-increment (wrapping 0x0C->0x00, 0x12->0x10).
  void read_block_at(MonoNs t, std::uint8_t first, std::span<std::uint8_t> out) noexcept;

  void set_field(const Vec3& field_ut) noexcept { options_.field_ut = field_ut; }
  [[nodiscard]] std::uint64_t measurements() const noexcept { return measurements_; }
  [[nodiscard]] std::uint8_t mode() const noexcept { return regs_[ak8975::kRegCntl]; }
  /// Register contents without side effects (for tests).
  [[nodiscard]] std::uint8_t peek(std::uint8_t reg) const noexcept;

 private:
  void advance(MonoNs t) noexcept;
  void complete_measurement() noexcept;
  std::uint8_t read_one(std::uint8_t reg) noexcept;

  Clock& clock_;
  FakeAk8975Options options_;
  std::array<std::uint8_t, ak8975::kRegisterCount> regs_{};
  bool measuring_ = false;
  MonoNs measurement_done_ns_ = 0;
  std::uint64_t measurements_ = 0;
};

}  // namespace omega
