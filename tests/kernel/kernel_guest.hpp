// What the guest set up for these tests (tests/kernel/guest/init), and the
// helper that plays the chips. These tests run only inside the virtual
// machine that tests/kernel/run-kernel-test.sh boots; each names what it is
// missing rather than passing without the kernel it needs.
#pragma once

#include <gtest/gtest.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <stdexcept>
#include <string>
#include <thread>
#include <vector>

extern char** environ;

namespace omega::kernel_test {

/// An environment variable the guest's init exports, or a test failure naming it.
inline std::string guest_setting(const char* name) {
  const char* value = std::getenv(name);
  if (value == nullptr || *value == '\0') {
    throw std::runtime_error(std::string(name) +
                             " is not set: these tests run inside the virtual machine that "
                             "tests/kernel/run-kernel-test.sh boots (see docs/testing.md)");
  }
  return value;
}

/// The i2c-stub adapter's node, e.g. /dev/i2c-0.
inline std::string i2c_bus() {
  return guest_setting("OMEGA_KT_I2C_BUS");
}
/// The gpio-sim chip, e.g. gpiochip0, with lines named "strobe" (offset 0) and "edge" (1).
inline std::string gpio_chip() {
  return guest_setting("OMEGA_KT_GPIO_CHIP");
}
/// gpio-sim's sysfs directory of one line: its `value` and `pull` attributes.
inline std::string gpio_line_sysfs(unsigned offset) {
  return guest_setting("OMEGA_KT_GPIO_SYSFS") + "/sim_gpio" + std::to_string(offset);
}
/// The adapter of tests/kernel/module's two MPU-9150s with FIFOs, e.g. /dev/i2c-1.
inline std::string fifo_bus() {
  return guest_setting("OMEGA_KT_FIFO_BUS");
}
/// That module's GPIO chip, whose one line "FSYNC" reaches both chips' FSYNC pins.
inline std::string fifo_gpio_chip() {
  return guest_setting("OMEGA_KT_FIFO_GPIO_CHIP");
}
/// One of that module's parameters in sysfs (plain_i2c, transfers, ...).
inline std::string fifo_module_parameter(const std::string& name) {
  return "/sys/module/omega_mpu9150_sim/parameters/" + name;
}
inline constexpr unsigned kStrobeOffset = 0;
inline constexpr unsigned kEdgeOffset = 1;

inline int read_sysfs_level(const std::string& path) {
  std::ifstream in(path);
  int level = -1;
  in >> level;
  return level;
}

inline void write_sysfs(const std::string& path, const std::string& text) {
  std::ofstream out(path);
  out << text;
  out.flush();
  if (!out) throw std::runtime_error("cannot write '" + text + "' to " + path);
}

/// omega_stub_chip as a child process (see stub_chip.cpp), stopped with SIGTERM.
class StubChip {
 public:
  explicit StubChip(const std::string& strobe_value_path = "") {
    const std::string ready =
        (std::filesystem::temp_directory_path() / ("stub-ready-" + std::to_string(getpid())))
            .string();
    std::filesystem::remove(ready);
    std::vector<std::string> argv = {OMEGA_STUB_CHIP_BINARY, "--bus", i2c_bus(), "--ready", ready};
    if (!strobe_value_path.empty()) {
      argv.push_back("--strobe");
      argv.push_back(strobe_value_path);
    }
    std::vector<char*> args;
    for (auto& a : argv) args.push_back(a.data());
    args.push_back(nullptr);
    if (posix_spawn(&pid_, args[0], nullptr, nullptr, args.data(), environ) != 0) {
      throw std::runtime_error("cannot start " + argv[0]);
    }
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
    while (!std::filesystem::exists(ready)) {
      if (std::chrono::steady_clock::now() > deadline || waitpid(pid_, nullptr, WNOHANG) == pid_) {
        throw std::runtime_error("omega_stub_chip did not become ready");
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    std::filesystem::remove(ready);
  }
  ~StubChip() {
    kill(pid_, SIGTERM);
    waitpid(pid_, nullptr, 0);
  }
  StubChip(const StubChip&) = delete;
  StubChip& operator=(const StubChip&) = delete;

 private:
  pid_t pid_ = -1;
};

}  // namespace omega::kernel_test
