#include "mpu9150/fake_ak8975.hpp"

#include <algorithm>
#include <cmath>

namespace omega {

namespace ak = ak8975;

FakeAk8975::FakeAk8975(Clock& clock, FakeAk8975Options options) noexcept
    : clock_(clock), options_(options) {
  power_on_reset();
}

void FakeAk8975::power_on_reset() noexcept {
  regs_.fill(0);
  regs_[ak::kRegWia] = options_.wia;
  regs_[ak::kRegInfo] = 0x00;
  measuring_ = false;
}

void FakeAk8975::advance(MonoNs t) noexcept {
  if (measuring_ && t >= measurement_done_ns_) complete_measurement();
}

void FakeAk8975::complete_measurement() noexcept {
  measuring_ = false;
  bool overflow = false;
  for (std::size_t i = 0; i < 3; ++i) {
    // The chip reports H / (0.3 uT * adjustment); the host multiplies back.
    const double scale = ak::kMicroteslaPerLsb * ak::sensitivity_adjustment(options_.asa[i]);
    const double counts = std::nearbyint(options_.field_ut[static_cast<Eigen::Index>(i)] / scale);
    if (counts > ak::kMeasurementMax || counts < ak::kMeasurementMin) overflow = true;
    const auto value =
        static_cast<std::int16_t>(std::clamp(counts, static_cast<double>(ak::kMeasurementMin),
                                             static_cast<double>(ak::kMeasurementMax)));
    const auto u = static_cast<std::uint16_t>(value);
    regs_[ak::kRegHxl + 2 * i] = static_cast<std::uint8_t>(u & 0xFF);  // little-endian
    regs_[ak::kRegHxl + 2 * i + 1] = static_cast<std::uint8_t>(u >> 8);
  }
  regs_[ak::kRegSt2] = static_cast<std::uint8_t>((regs_[ak::kRegSt2] & ak::kSt2Derr) |
                                                 (overflow ? ak::kSt2Hofl : 0));
  regs_[ak::kRegSt1] = ak::kSt1Drdy;
  regs_[ak::kRegCntl] = ak::kModePowerDown;
  ++measurements_;
}

bool FakeAk8975::write_at(MonoNs t, std::uint8_t reg, std::uint8_t value) noexcept {
  advance(t);
  if (reg == ak::kRegCntl) {
    if (measuring_) return true;  // mode changes during a measurement are not accepted
    const auto mode = static_cast<std::uint8_t>(value & ak::kModeMask);
    if (mode != ak::kModePowerDown && mode != ak::kModeSingle && mode != ak::kModeSelfTest &&
        mode != ak::kModeFuseRom) {
      return true;  // not a mode: ignored
    }
    regs_[ak::kRegCntl] = mode;
    if (mode == ak::kModeSingle || mode == ak::kModeSelfTest) {
      measuring_ = true;
      measurement_done_ns_ = t + options_.measurement_ns;
      regs_[ak::kRegSt2] = static_cast<std::uint8_t>(regs_[ak::kRegSt2] & ~ak::kSt2Hofl);
    }
    return true;
  }
  if (reg == ak::kRegAstc || reg == ak::kRegI2cDis) regs_[reg] = value;
  return true;  // read-only registers acknowledge and ignore the data (AK 7.2.2)
}

std::uint8_t FakeAk8975::read_one(std::uint8_t reg) noexcept {
  if (reg >= ak::kRegAsax && reg <= ak::kRegAsaz) {
    return regs_[ak::kRegCntl] == ak::kModeFuseRom ? options_.asa[reg - ak::kRegAsax] : 0x00;
  }
  if (reg >= ak::kRegisterCount) return 0x00;
  const std::uint8_t value = regs_[reg];
  if (reg >= ak::kRegHxl && reg <= ak::kRegHzh) {
    if (measuring_) regs_[ak::kRegSt2] |= ak::kSt2Derr;
    regs_[ak::kRegSt1] = static_cast<std::uint8_t>(regs_[ak::kRegSt1] & ~ak::kSt1Drdy);
  } else if (reg == ak::kRegSt2) {
    regs_[ak::kRegSt1] = static_cast<std::uint8_t>(regs_[ak::kRegSt1] & ~ak::kSt1Drdy);
    regs_[ak::kRegSt2] = static_cast<std::uint8_t>(regs_[ak::kRegSt2] & ~ak::kSt2Derr);
  }
  return value;
}

std::uint8_t FakeAk8975::read_at(MonoNs t, std::uint8_t reg) noexcept {
  advance(t);
  return read_one(reg);
}

void FakeAk8975::read_block_at(MonoNs t, std::uint8_t first, std::span<std::uint8_t> out) noexcept {
  advance(t);
  std::uint8_t reg = first;
  for (auto& byte : out) {
    byte = read_one(reg);
    if (reg == ak::kAutoIncrementWrapLow) {
      reg = ak::kRegWia;
    } else if (reg == ak::kRegAsaz) {
      reg = ak::kRegAsax;
    } else {
      ++reg;
    }
  }
}

bool FakeAk8975::write_register(std::uint8_t reg, std::uint8_t value) noexcept {
  return write_at(clock_.now(), reg, value);
}

std::uint8_t FakeAk8975::read_register(std::uint8_t reg) noexcept {
  return read_at(clock_.now(), reg);
}

void FakeAk8975::read_registers(std::uint8_t first, std::span<std::uint8_t> out) noexcept {
  read_block_at(clock_.now(), first, out);
}

std::uint8_t FakeAk8975::peek(std::uint8_t reg) const noexcept {
  if (reg >= ak::kRegAsax && reg <= ak::kRegAsaz) return options_.asa[reg - ak::kRegAsax];
  return reg < ak::kRegisterCount ? regs_[reg] : 0x00;
}

}  // namespace omega
