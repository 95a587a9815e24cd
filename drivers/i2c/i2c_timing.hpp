// How many SCL bit times each I2cBus operation occupies on the wire.
//
// Counted from the I2C-bus specification (NXP UM10204 rev. 6, section 3.1:
// START/STOP 3.1.4, byte format and acknowledge 3.1.5-3.1.6, repeated START
// and combined format 3.1.10) for the register transactions the MPU-9150 uses
// (PS-MPU-9150A-00 rev 4.3 section 9.3, "I2C communications protocol":
// single-byte write, single-byte read and burst read).
//
// Each byte is 8 data bits plus one acknowledge bit. START, repeated START and
// STOP are each counted as one bit time: their set-up and hold times
// (tSU;STA + tHD;STA, tSU;STO) are 4.0-4.7 us at 100 kHz and 0.6 us at 400 kHz,
// close to one SCL period. The bus-free time between a STOP and the next START
// (tBUF: 4.7 us at 100 kHz, 1.3 us at 400 kHz, UM10204 table 10) is one more.
// Clock stretching is not counted: the MPU-9150 does not stretch.
#pragma once

#include <cstddef>
#include <cstdint>

namespace omega::i2c_timing {

inline constexpr std::uint32_t kBitsPerByte = 9;  ///< 8 data bits + ACK/NACK
inline constexpr std::uint32_t kStartBits = 1;
inline constexpr std::uint32_t kRepeatedStartBits = 1;
inline constexpr std::uint32_t kStopBits = 1;
inline constexpr std::uint32_t kBusFreeBits = 1;

/// Bits before any data byte of a register read: START, address+W, register,
/// repeated START, address+R.
inline constexpr std::uint32_t read_header_bits() noexcept {
  return kStartBits + 2 * kBitsPerByte + kRepeatedStartBits + kBitsPerByte;
}

/// Bits before the data byte of a register write: START, address+W, register.
inline constexpr std::uint32_t write_header_bits() noexcept {
  return kStartBits + 2 * kBitsPerByte;
}

/// Bits after the last data byte: STOP and bus-free time.
inline constexpr std::uint32_t trailer_bits() noexcept {
  return kStopBits + kBusFreeBits;
}

/// S, addr+W, reg, data, P, tBUF.
inline constexpr std::uint32_t write_byte_bits() noexcept {
  return write_header_bits() + kBitsPerByte + trailer_bits();
}

/// S, addr+W, reg, Sr, addr+R, n data bytes (ACK by the master, NACK on the last), P, tBUF.
inline constexpr std::uint32_t read_block_bits(std::size_t bytes) noexcept {
  return read_header_bits() + kBitsPerByte * static_cast<std::uint32_t>(bytes) + trailer_bits();
}

inline constexpr std::uint32_t read_byte_bits() noexcept {
  return read_block_bits(1);
}

static_assert(write_byte_bits() == 30);
static_assert(read_byte_bits() == 40);
static_assert(read_block_bits(14) == 157);

}  // namespace omega::i2c_timing
