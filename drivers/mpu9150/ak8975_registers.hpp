// AK8975 3-axis magnetometer register map, as found inside the MPU-9150 on
// its auxiliary I2C bus.
//
// A separate header from mpu9150_registers.hpp because it is a separate die
// from another maker with its own address space: its register numbers
// (0x00-0x12) overlap the MPU-9150's and must never be mixed up with them.
//
// Sources, cited per entry:
//   AK = Asahi Kasei AK8975/AK8975C datasheet MS1187-E-02 (2010/05).
//   PS = InvenSense PS-MPU-9150A-00 rev 4.3 (6.3 magnetometer specification,
//        7.12/7.15 auxiliary bus and direct access).
#pragma once

#include <cstdint>

#include "omega/types.hpp"

namespace omega::ak8975 {

inline constexpr std::uint8_t kAddress = 0x0C;  ///< on the auxiliary bus (PS 7.15)

// ---- Registers (AK 8.1 table 8.1) ----
inline constexpr std::uint8_t kRegWia = 0x00;   ///< AK 8.3.1, read-only
inline constexpr std::uint8_t kRegInfo = 0x01;  ///< AK 8.3.2
inline constexpr std::uint8_t kRegSt1 = 0x02;   ///< AK 8.3.3
inline constexpr std::uint8_t kRegHxl = 0x03;   ///< AK 8.3.4: HXL..HZH 0x03-0x08
inline constexpr std::uint8_t kRegHzh = 0x08;
inline constexpr std::uint8_t kRegSt2 = 0x09;   ///< AK 8.3.5
inline constexpr std::uint8_t kRegCntl = 0x0A;  ///< AK 8.3.6
inline constexpr std::uint8_t kRegAstc = 0x0C;  ///< AK 8.3.8 self-test control
inline constexpr std::uint8_t kRegI2cDis = 0x0F;
inline constexpr std::uint8_t kRegAsax = 0x10;  ///< AK 8.3.11: ASAX/Y/Z 0x10-0x12, fuse ROM
inline constexpr std::uint8_t kRegAsaz = 0x12;
inline constexpr std::uint8_t kRegisterCount = 0x13;
/// Auto-increment wraps within 0x00-0x0C and within 0x10-0x12 (AK 7.2.2, 7.2.3).
inline constexpr std::uint8_t kAutoIncrementWrapLow = 0x0C;

inline constexpr std::uint8_t kWiaValue = 0x48;  ///< AK 8.3.1 device ID of AKM

// ---- ST1 / ST2 bits (AK 8.3.3, 8.3.5) ----
inline constexpr std::uint8_t kSt1Drdy =
    0x01;  ///< set at end of a measurement; cleared by reading data or ST2
inline constexpr std::uint8_t kSt2Derr = 0x04;  ///< data read outside the readable period
inline constexpr std::uint8_t kSt2Hofl = 0x08;  ///< magnetic sensor overflow: data invalid

// ---- CNTL modes (AK 8.3.6, 6.3) ----
inline constexpr std::uint8_t kModeMask = 0x0F;
inline constexpr std::uint8_t kModePowerDown = 0x00;
inline constexpr std::uint8_t kModeSingle = 0x01;  ///< one measurement, then power-down
inline constexpr std::uint8_t kModeSelfTest = 0x08;
inline constexpr std::uint8_t kModeFuseRom = 0x0F;

// ---- Data format (AK 8.3.4; PS 6.3) ----
inline constexpr std::size_t kDataBlockBytes = 8;      ///< ST1, HXL..HZH, ST2 (0x02-0x09)
inline constexpr std::int16_t kMeasurementMax = 4095;  ///< 13-bit two's complement, little-endian
inline constexpr std::int16_t kMeasurementMin = -4096;
inline constexpr double kMicroteslaPerLsb = 0.3;

/// Sensitivity adjustment (AK 8.3.11): Hadj = H * ((ASA - 128) * 0.5 / 128 + 1).
constexpr double sensitivity_adjustment(std::uint8_t asa) noexcept {
  return (static_cast<double>(asa) - 128.0) / 256.0 + 1.0;
}

// ---- Timings (AK 5 "electrical characteristics"; AK 6.3 operation modes) ----
inline constexpr MonoNs kMeasurementTypicalNs = 7'300'000;  ///< single measurement, typ.
inline constexpr MonoNs kMeasurementMaxNs = 9'000'000;      ///< single measurement, max.
/// After entering power-down, wait at least 100 us before another mode (AK 6.3).
inline constexpr MonoNs kModeChangeDelayNs = 100'000;

}  // namespace omega::ak8975
