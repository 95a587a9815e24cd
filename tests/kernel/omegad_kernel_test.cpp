// omegad end to end on the kernel's interfaces: the shipped Raspberry Pi
// configuration pointed at i2c-stub and the gpio-sim chip, strobing FSYNC on
// a real GPIO line, with omega_stub_chip answering each strobe as the chips
// would, and queried with omegactl.
#include <gtest/gtest.h>

#include <toml++/toml.h>
#include <cmath>
#include <nlohmann/json.hpp>

#include "daemon_process.hpp"
#include "kernel_guest.hpp"

namespace omega {
namespace {

using json = nlohmann::json;
using test::DaemonProcess;
using test::TempDir;

/// config/omegad.toml, the file a Pi gets, with only what the guest differs in.
std::string guest_config() {
  toml::table root = toml::parse_file(std::string(OMEGA_SOURCE_DIR) + "/config/omegad.toml");
  auto set = [&root](const char* table, const char* key, auto value) {
    root[table].as_table()->insert_or_assign(key, value);
  };
  set("sensors", "bus", kernel_test::i2c_bus());
  // 50 Hz chips and 25 Hz pairs: a strobe held for a 20 ms sample period,
  // ample for the helper, which polls the line, on an emulated machine.
  set("sensors", "sample_rate_hz", 50);
  set("trigger", "chip", kernel_test::gpio_chip());
  set("trigger", "line", "strobe");
  set("sampling", "rate_hz", 25);
  set("output", "max_rate_hz", 25);
  set("calibration", "file", "");
  set("realtime", "sched_fifo", false);
  set("realtime", "lock_memory", false);
  root["realtime"].as_table()->erase("cpu");
  std::ostringstream text;
  text << root;
  return text.str();
}

json omegactl_json(const TempDir& dir, const std::string& socket, const std::string& command) {
  const std::string out = dir.file(command + ".json");
  const test::ExitStatus status = test::run_program(
      {OMEGACTL_BINARY, "--socket", socket, command, "--json"}, out, dir.file(command + ".err"));
  EXPECT_TRUE(status.exited && status.code == 0)
      << "omegactl " << command << ": " << test::read_file(dir.file(command + ".err"));
  return json::parse(test::read_file(out), nullptr, false);
}

TEST(KernelOmegad, ServesPairsStrobedOnAGpioLineAndReadOverI2cDev) {
  kernel_test::StubChip chips(kernel_test::gpio_line_sysfs(kernel_test::kStrobeOffset) + "/value");
  TempDir dir;
  DaemonProcess daemon(dir, guest_config());
  ASSERT_TRUE(daemon.wait_ready(60000)) << daemon.log();
  std::this_thread::sleep_for(std::chrono::seconds(4));

  const json status = omegactl_json(dir, daemon.socket(), "status");
  ASSERT_TRUE(status.is_object()) << daemon.log();
  EXPECT_EQ(status["source"], "hardware");
  EXPECT_EQ(status["trigger"]["mode"], "gpio-out");
  EXPECT_EQ(status["trigger"]["hardware_synchronous"], true);
  const json& a = status["acquisition"];
  EXPECT_GE(a["pairs"].get<std::uint64_t>(), 75u) << status.dump(2);
  // Every pair carried both chips' FSYNC tags: the strobe reached the helper
  // through the kernel's GPIO line, and its samples came back over i2c-dev.
  EXPECT_EQ(a["misaligned_pairs"], 0) << status.dump(2);
  EXPECT_EQ(a["sensor_faults"], 0) << status.dump(2);
  EXPECT_EQ(a["trigger_errors"], 0) << status.dump(2);
  // An emulated machine on a busy host wakes late now and then.
  EXPECT_LE(a["missed_ticks"].get<double>(), 0.1 * a["ticks"].get<double>()) << status.dump(2);
  EXPECT_NEAR(status["sampling"]["measured_rate_hz"].get<double>(), 25.0, 2.5);
  ASSERT_EQ(status["sensors"].size(), 2u);
  for (const json& sensor : status["sensors"]) {
    EXPECT_EQ(sensor["healthy"], true) << sensor.dump();
    EXPECT_EQ(sensor["state"], "running") << sensor.dump();
    EXPECT_EQ(sensor["read_failures"], 0) << sensor.dump();
    EXPECT_EQ(sensor["bad_transfers"], 0) << sensor.dump();
    EXPECT_EQ(sensor["bad_registers"], 0) << sensor.dump();
    // A repeat only where the helper, polling the line, was run too late to
    // see a strobe; never three in a row (no stale read).
    EXPECT_LE(sensor["data_ready_misses"].get<double>(), 0.1 * sensor["reads"].get<double>())
        << sensor.dump();
    EXPECT_EQ(sensor["stale_reads"], 0) << sensor.dump();
    EXPECT_EQ(sensor["resets"], 1) << sensor.dump();
    // One read per pair; the sensors' counters are a snapshot at the last
    // published pair, which may trail the acquisition's by a pair or two.
    EXPECT_NEAR(sensor["reads"].get<double>(), a["pairs"].get<double>(), 2.0);
  }

  // A body at rest: both chips read 1 g and no rotation.
  const json omega = omegactl_json(dir, daemon.socket(), "get");
  ASSERT_TRUE(omega.is_object());
  EXPECT_EQ(omega["class"], "OMEGA");
  EXPECT_LT(std::abs(omega["omega"].get<double>()), 0.05) << omega.dump();
  const auto has_flag = [&omega](const char* name) {
    for (const json& flag : omega["flags"]) {
      if (flag == name) return true;
    }
    return false;
  };
  EXPECT_TRUE(has_flag("synced")) << omega.dump();
  EXPECT_FALSE(has_flag("misaligned")) << omega.dump();
  EXPECT_FALSE(has_flag("fault")) << omega.dump();
  EXPECT_FALSE(has_flag("simulated")) << omega.dump();

  const test::ExitStatus exit = daemon.terminate(20000);
  EXPECT_TRUE(exit.exited) << daemon.log();
  EXPECT_EQ(exit.code, 0) << daemon.log();
  // Stopped, the strobe is idle again.
  EXPECT_EQ(kernel_test::read_sysfs_level(kernel_test::gpio_line_sysfs(kernel_test::kStrobeOffset) +
                                          "/value"),
            0);
}

}  // namespace
}  // namespace omega
