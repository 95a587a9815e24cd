// omega_stub_chip: plays the two MPU-9150s on the kernel's i2c-stub.
//
// i2c-stub (drivers/i2c/i2c-stub.c) is only a register file: what is written
// reads back, and every register starts at 0. A real chip does three things
// on its own that the driver relies on, and this helper does them, nothing more:
//  - its reset values: WHO_AM_I 0x68 and PWR_MGMT_1 0x40 (RM 3), at start and
//    again after every DEVICE_RESET the driver writes (RM 4.28), which the
//    chip then clears;
//  - with --strobe PATH (gpio-sim's sysfs `value` of the FSYNC line), a fresh
//    sample in ACCEL_XOUT_H..GYRO_ZOUT_L after each rising edge, with the
//    FSYNC latch in bit 0 of the register CONFIG's EXT_SYNC_SET names (RM 4.3);
//  - every sample differs from the last, as sensor noise makes real ones do
//    (the gyro X word alternates between +1 and -1 count).
// The samples are a body at rest with sensor Z up: 1 g on Z at the configured
// accelerometer range, no rotation. It deliberately uses libi2c
// directly, not the project's LinuxI2cBus, which is what the test is testing.
//
// Usage: omega_stub_chip --bus /dev/i2c-0 [--strobe PATH] [--ready FILE]
// Runs until SIGTERM. --ready FILE is created once the reset values are in.
#include <fcntl.h>
#include <linux/i2c-dev.h>
#include <sys/ioctl.h>
#include <unistd.h>

#include <array>
#include <atomic>
#include <csignal>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <string>
#include <thread>

#include "mpu9150/mpu9150_registers.hpp"

extern "C" {
#include <i2c/smbus.h>
}

namespace {

namespace reg = omega::mpu9150;

std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop = true;
}

constexpr std::array<std::uint8_t, 2> kAddresses = {reg::kAddressAd0Low, reg::kAddressAd0High};

class StubChips {
 public:
  explicit StubChips(const std::string& bus) {
    for (std::size_t i = 0; i < kAddresses.size(); ++i) {
      fd_[i] = ::open(bus.c_str(), O_RDWR | O_CLOEXEC);
      if (fd_[i] < 0 || ::ioctl(fd_[i], I2C_SLAVE, kAddresses[i]) < 0) {
        std::fprintf(stderr, "omega_stub_chip: cannot open %s at 0x%02X: %s\n", bus.c_str(),
                     kAddresses[i], std::strerror(errno));
        std::exit(2);
      }
    }
  }

  void reset(std::size_t chip) const {
    for (unsigned r = 0; r < reg::kRegisterCount; ++r) {
      std::uint8_t value = 0;
      if (r == reg::kRegWhoAmI) value = reg::kWhoAmIValue;
      if (r == reg::kRegPwrMgmt1) value = reg::kPwrMgmt1Reset;
      write(chip, static_cast<std::uint8_t>(r), value);
    }
  }

  /// A DEVICE_RESET was written: the chip resets its registers and clears the bit.
  void serve_resets() const {
    for (std::size_t chip = 0; chip < kAddresses.size(); ++chip) {
      const int value = i2c_smbus_read_byte_data(fd_[chip], reg::kRegPwrMgmt1);
      if (value >= 0 && (value & reg::kPwrMgmt1DeviceReset) != 0) reset(chip);
    }
  }

  /// A new sample on both chips, tagged with the FSYNC latch where CONFIG says.
  void new_sample() {
    ++count_;
    for (std::size_t chip = 0; chip < kAddresses.size(); ++chip) {
      const int config = i2c_smbus_read_byte_data(fd_[chip], reg::kRegConfig);
      const int accel_config = i2c_smbus_read_byte_data(fd_[chip], reg::kRegAccelConfig);
      if (config < 0 || accel_config < 0) continue;
      const int afs_sel = (accel_config & reg::kFullScaleMask) >> reg::kFullScaleShift;
      const auto one_g = static_cast<std::int16_t>(16384 >> afs_sel);  // LSB/g (PS 6.2)
      const std::array<std::int16_t, 7> words = {
          0, 0, one_g, 0, static_cast<std::int16_t>((count_ & 1) != 0 ? 1 : -1), 0, 0};
      std::array<std::uint8_t, reg::kSampleBlockBytes> block{};
      for (std::size_t w = 0; w < words.size(); ++w) {
        block[2 * w] = static_cast<std::uint8_t>(static_cast<std::uint16_t>(words[w]) >> 8);
        block[2 * w + 1] = static_cast<std::uint8_t>(words[w] & 0xFF);
      }
      const int ext_sync = (config & reg::kConfigExtSyncMask) >> reg::kConfigExtSyncShift;
      if (ext_sync != reg::kExtSyncDisabled) {
        // EXT_SYNC_SET 1..7 name TEMP_OUT_L, GYRO_{X,Y,Z}OUT_L, ACCEL_{X,Y,Z}OUT_L.
        static constexpr std::array<std::uint8_t, 8> kLowByte = {
            0, reg::kRegTempOutL, 0x44, 0x46, reg::kRegGyroZoutL, 0x3C, 0x3E, 0x40};
        block[kLowByte[static_cast<std::size_t>(ext_sync)] - reg::kSampleBlockFirst] |= 1;
      }
      i2c_smbus_write_i2c_block_data(fd_[chip], reg::kSampleBlockFirst, block.size(), block.data());
    }
  }

 private:
  void write(std::size_t chip, std::uint8_t r, std::uint8_t value) const {
    if (i2c_smbus_write_byte_data(fd_[chip], r, value) < 0) {
      std::fprintf(stderr, "omega_stub_chip: write 0x%02X to 0x%02X failed: %s\n", r,
                   kAddresses[chip], std::strerror(errno));
    }
  }

  std::array<int, 2> fd_{-1, -1};
  std::uint32_t count_ = 0;
};

int read_level(const std::string& path) {
  std::ifstream in(path);
  int level = -1;
  in >> level;
  return level;
}

}  // namespace

int main(int argc, char** argv) {
  std::string bus;
  std::string strobe;
  std::string ready;
  for (int i = 1; i + 1 < argc; i += 2) {
    const std::string option = argv[i];
    if (option == "--bus")
      bus = argv[i + 1];
    else if (option == "--strobe")
      strobe = argv[i + 1];
    else if (option == "--ready")
      ready = argv[i + 1];
  }
  if (bus.empty()) {
    std::fprintf(stderr,
                 "usage: omega_stub_chip --bus /dev/i2c-N [--strobe PATH] [--ready FILE]\n");
    return 2;
  }
  std::signal(SIGTERM, on_signal);
  std::signal(SIGINT, on_signal);

  StubChips chips(bus);
  chips.reset(0);
  chips.reset(1);
  if (!ready.empty()) std::ofstream(ready) << "ready\n";

  int last_level = 0;
  while (!g_stop) {
    chips.serve_resets();
    if (!strobe.empty()) {
      const int level = read_level(strobe);
      if (level == 1 && last_level == 0) chips.new_sample();
      if (level >= 0) last_level = level;
    }
    // 200 us: far inside the strobe's hold (one chip sample period, 20 ms in
    // the tests) and the driver's 100 ms reset wait.
    std::this_thread::sleep_for(std::chrono::microseconds(200));
  }
  return 0;
}
