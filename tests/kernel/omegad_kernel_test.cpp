// omegad end to end on the kernel's interfaces: the shipped Raspberry Pi
// configuration pointed at i2c-stub and the gpio-sim chip, strobing FSYNC on
// a real GPIO line, with omega_stub_chip answering each strobe as the chips
// would; and in FIFO mode on omega-mpu9150-sim's chips and FSYNC line.
// Queried with omegactl.
#include <gtest/gtest.h>

#include <toml++/toml.h>
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "daemon_process.hpp"
#include "kernel_guest.hpp"

namespace omega {
namespace {

using json = nlohmann::json;
using test::DaemonProcess;
using test::TempDir;

using Table = toml::table;

/// config/omegad.toml, the file a Pi gets, with only what the guest differs
/// in: `edits` sets the bus, the trigger's line and the rates.
template <typename Edits>
std::string guest_config(Edits edits) {
  Table root = toml::parse_file(std::string(OMEGA_SOURCE_DIR) + "/config/omegad.toml");
  const auto set = [&root](const char* table, const char* key, auto value) {
    root[table].as_table()->insert_or_assign(key, value);
  };
  edits(set);
  set("calibration", "file", "");
  set("realtime", "sched_fifo", false);
  set("realtime", "lock_memory", false);
  root["realtime"].as_table()->erase("cpu");
  std::ostringstream text;
  text << root;
  return text.str();
}

/// On i2c-stub and the gpio-sim chip, strobe mode.
std::string strobe_mode_config() {
  return guest_config([](const auto& set) {
    set("sensors", "bus", kernel_test::i2c_bus());
    // 50 Hz chips and 25 Hz pairs: a strobe held for a 20 ms sample period,
    // ample for the helper, which polls the line, on an emulated machine.
    set("sensors", "sample_rate_hz", 50);
    set("trigger", "chip", kernel_test::gpio_chip());
    set("trigger", "line", "strobe");
    set("sampling", "rate_hz", 25);
    set("output", "max_rate_hz", 25);
  });
}

/// On omega-mpu9150-sim's chips with FIFOs and its FSYNC line, FIFO mode:
/// 200 pairs/s read every 10 ms, what an emulated machine keeps up with.
std::string fifo_mode_config() {
  return guest_config([](const auto& set) {
    set("sensors", "bus", kernel_test::fifo_bus());
    set("sensors", "sample_rate_hz", 200);
    set("trigger", "mode", "gpio-out");
    set("trigger", "chip", kernel_test::fifo_gpio_chip());
    set("trigger", "line", "FSYNC");
    set("sampling", "mode", "fifo");
    set("sampling", "rate_hz", 200);
    set("sampling", "read_period_ms", 10.0);
    set("output", "max_rate_hz", 200);
  });
}

bool has_flag(const json& omega, const char* name) {
  for (const json& flag : omega["flags"]) {
    if (flag == name) return true;
  }
  return false;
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
  DaemonProcess daemon(dir, strobe_mode_config());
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
  EXPECT_TRUE(has_flag(omega, "synced")) << omega.dump();
  EXPECT_FALSE(has_flag(omega, "misaligned")) << omega.dump();
  EXPECT_FALSE(has_flag(omega, "fault")) << omega.dump();
  EXPECT_FALSE(has_flag(omega, "simulated")) << omega.dump();

  const test::ExitStatus exit = daemon.terminate(20000);
  EXPECT_TRUE(exit.exited) << daemon.log();
  EXPECT_EQ(exit.code, 0) << daemon.log();
  // Stopped, the strobe is idle again.
  EXPECT_EQ(kernel_test::read_sysfs_level(kernel_test::gpio_line_sysfs(kernel_test::kStrobeOffset) +
                                          "/value"),
            0);
}

TEST(KernelOmegad, AlignsTwoFifosWhoseClocksDifferFromStrobesOnAGpioLine) {
  kernel_test::write_sysfs(kernel_test::fifo_module_parameter("plain_i2c"), "Y");
  TempDir dir;
  DaemonProcess daemon(dir, fifo_mode_config());
  ASSERT_TRUE(daemon.wait_ready(60000)) << daemon.log();
  std::this_thread::sleep_for(std::chrono::seconds(6));

  const json status = omegactl_json(dir, daemon.socket(), "status");
  ASSERT_TRUE(status.is_object()) << daemon.log();
  EXPECT_EQ(status["sampling"]["mode"], "fifo");
  EXPECT_NEAR(status["sampling"]["measured_rate_hz"].get<double>(), 200.0, 10.0);
  const json& a = status["acquisition"];
  EXPECT_GE(a["pairs"].get<double>(), 800.0) << status.dump(2);
  EXPECT_EQ(a["sensor_faults"], 0) << status.dump(2);
  const json& fifo = status["fifo"];
  EXPECT_TRUE(fifo["timing_established"].get<bool>()) << status.dump(2);
  // Chip 2's kernel clock runs 0.5 % fast: its period is 1/1.005 of chip 1's.
  EXPECT_NEAR(fifo["clock_ratio"].get<double>(), 1.0 / 1.005, 2e-4) << status.dump(2);
  EXPECT_NEAR(fifo["chips"][0]["period_us"].get<double>(), 5000.0, 1.0) << status.dump(2);
  // The strobes' times are the daemon's around its set calls, which take tens
  // of microseconds on an emulated machine. A sample period (5 000 us) would
  // be a fit gone wrong.
  EXPECT_GT(fifo["skew_estimate_us"].get<double>(), 0.0);
  EXPECT_LT(fifo["skew_estimate_us"].get<double>(), 500.0) << status.dump(2);
  std::printf(
      "omegad in FIFO mode on the kernel: clock ratio %.6f, period %.3f us, skew estimate "
      "%.1f us, %s pairs\n",
      fifo["clock_ratio"].get<double>(), fifo["chips"][0]["period_us"].get<double>(),
      fifo["skew_estimate_us"].get<double>(), a["pairs"].dump().c_str());
  for (const json& chip : fifo["chips"]) {
    EXPECT_EQ(chip["overflows"], 0) << chip.dump();
    EXPECT_EQ(chip["misaligned"], 0) << chip.dump();
    EXPECT_GT(chip["frames"].get<double>(), 800.0) << chip.dump();
  }
  for (const json& sensor : status["sensors"]) {
    EXPECT_EQ(sensor["healthy"], true) << sensor.dump();
    EXPECT_EQ(sensor["bad_transfers"], 0) << sensor.dump();
    EXPECT_EQ(sensor["bad_registers"], 0) << sensor.dump();
  }

  // The latest pair: aligned, at rest.
  const json omega = omegactl_json(dir, daemon.socket(), "get");
  ASSERT_TRUE(omega.is_object());
  EXPECT_LT(std::abs(omega["omega"].get<double>()), 0.05) << omega.dump();
  EXPECT_TRUE(has_flag(omega, "synced")) << omega.dump();
  EXPECT_FALSE(has_flag(omega, "timing_unsettled")) << omega.dump();
  EXPECT_FALSE(has_flag(omega, "fault")) << omega.dump();

  EXPECT_EQ(daemon.terminate(20000).code, 0) << daemon.log();
}

}  // namespace
}  // namespace omega
