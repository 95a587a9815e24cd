// omegad through the faults a rig on a vibrating structure meets: the real
// daemon on its simulated sensors, with [[simulation.faults]] switching each
// fault on and off on the fake bus and chips between pairs. For each: the
// daemon keeps serving, every affected pair is published flagged (none
// silently wrong, none lost), STATUS accounts for exactly what was injected,
// and the estimate recovers on its own within a stated time once the fault
// clears. The figures are in docs/reliability.md.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "daemon_process.hpp"
#include "line_client.hpp"

namespace omega::test {
namespace {

using nlohmann::json;

bool has_flag(const json& message, const char* flag) {
  const auto& flags = message["flags"];
  return std::find(flags.begin(), flags.end(), flag) != flags.end();
}

std::int64_t t_of(const json& message) {
  return message["t_mono_ns"].get<std::int64_t>();
}

json status_of(const DaemonProcess& daemon) {
  LineClient client(daemon.socket());
  client.read_json();  // VERSION
  return client.request(R"({"cmd":"status"})", "STATUS");
}

/// One daemon run with one fault: every OMEGA message of one watcher that
/// asked for every pair, STATUS once the fault has cleared and `settle_s`
/// has passed, and the exit.
struct FaultRun {
  std::vector<json> messages;
  json status;
  json fault;  ///< status.simulation.faults[0]
  ExitStatus exit;
  std::string log;

  [[nodiscard]] const json& sensor(int n) const { return status["sensors"][n - 1]; }
  [[nodiscard]] std::uint64_t unusable(int n) const {
    return sensor(n)["read_failures"].get<std::uint64_t>() +
           sensor(n)["not_ready"].get<std::uint64_t>() +
           sensor(n)["stale_reads"].get<std::uint64_t>();
  }
  [[nodiscard]] std::size_t count(const char* flag, const char* unless = nullptr) const {
    return static_cast<std::size_t>(
        std::count_if(messages.begin(), messages.end(), [flag, unless](const json& m) {
          return has_flag(m, flag) && (unless == nullptr || !has_flag(m, unless));
        }));
  }
  /// Seconds from the fault's end to the first pair after it without `flag`.
  [[nodiscard]] double recovery_s(const char* flag) const {
    const std::int64_t cleared = fault["cleared_mono_ns"].get<std::int64_t>();
    for (const json& m : messages) {
      if (t_of(m) >= cleared && !has_flag(m, flag))
        return static_cast<double>(t_of(m) - cleared) / 1e9;
    }
    return 1e9;
  }
};

/// `extra`: more keys of the fault's table, one "key = value" line each.
FaultRun run_fault(const std::string& kind, int sensor, double at_s, double for_s, double settle_s,
                   const std::string& extra = "", const std::string& config = "sim.toml") {
  TempDir dir;
  const std::string text = SimConfig(config).text() + "\n[[simulation.faults]]\nkind = \"" + kind +
                           "\"\nsensor = " + std::to_string(sensor) +
                           "\nat_s = " + std::to_string(at_s) +
                           "\nfor_s = " + std::to_string(for_s) + "\n" + extra;
  DaemonProcess daemon(dir, text);
  FaultRun run;
  if (!daemon.wait_ready()) {
    ADD_FAILURE() << daemon.log();
    return run;
  }
  LineClient watcher(daemon.socket());
  watcher.read_json();  // VERSION
  EXPECT_FALSE(watcher.request(R"({"cmd":"watch"})", "WATCH").is_null());
  std::atomic<bool> stop{false};
  std::thread reader([&] {
    while (!stop.load()) {
      const json m = watcher.read_json(50);
      if (m.is_object() && m.value("class", "") == "OMEGA") run.messages.push_back(m);
    }
  });
  const auto deadline = std::chrono::steady_clock::now() +
                        std::chrono::milliseconds(static_cast<int>((at_s + for_s + 20) * 1000));
  while (std::chrono::steady_clock::now() < deadline) {
    const json s = status_of(daemon);
    if (s["simulation"]["faults"][0]["phase"] == "cleared") break;
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(static_cast<int>(settle_s * 1000)));
  run.status = status_of(daemon);
  run.fault = run.status["simulation"]["faults"][0];
  // The pairs STATUS counted have all been sent by now.
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  stop = true;
  reader.join();
  run.exit = daemon.terminate();
  run.log = daemon.log();
  return run;
}

/// What holds whatever the fault: the daemon served throughout and stopped
/// cleanly, the watcher got every pair, and both sensors are well again.
void expect_served_throughout(const FaultRun& run) {
  EXPECT_TRUE(run.exit.exited && run.exit.code == 0) << run.log;
  EXPECT_EQ(run.fault["phase"], "cleared") << run.status.dump(2);
  EXPECT_GT(run.fault["ticks"].get<std::uint64_t>(), 0u);
  ASSERT_GT(run.messages.size(), 100u) << run.log;
  for (std::size_t i = 1; i < run.messages.size(); ++i) {
    ASSERT_EQ(run.messages[i]["seq"].get<std::uint64_t>(),
              run.messages[i - 1]["seq"].get<std::uint64_t>() + 1)
        << "a pair was not published";
    ASSERT_FALSE(run.messages[i].contains("dropped")) << "the watcher lost messages";
  }
  for (int n = 1; n <= 2; ++n) {
    EXPECT_EQ(run.sensor(n)["healthy"], true) << run.status.dump(2);
    EXPECT_EQ(run.sensor(n)["state"], "running") << run.status.dump(2);
  }
  // The pairs the watcher saw span the whole fault.
  EXPECT_LT(t_of(run.messages.front()), run.fault["applied_mono_ns"].get<std::int64_t>());
  EXPECT_GT(t_of(run.messages.back()), run.fault["cleared_mono_ns"].get<std::int64_t>());
}

/// Every pair with sensor `n` unusable is published flagged "fault" with no
/// omega, and STATUS says why for each: the counts agree exactly. (A pair
/// whose tags disagree is held and flagged "fault" too, with "misaligned":
/// a busy machine makes the odd one, and a reset chip's tags are off until
/// it is configured again.)
void expect_faults_accounted(const FaultRun& run, int n) {
  const std::uint64_t faults = run.status["acquisition"]["sensor_faults"].get<std::uint64_t>();
  EXPECT_EQ(faults, run.unusable(n)) << run.status.dump(2);
  EXPECT_EQ(run.unusable(3 - n), 0u) << "the other sensor was not touched";
  EXPECT_EQ(run.count("fault", "misaligned"), faults)
      << "every unusable pair is published, flagged";
  for (const json& m : run.messages) {
    if (has_flag(m, "fault")) {
      ASSERT_TRUE(!m.contains("omega") || m["omega"].is_null()) << m.dump();
    }
  }
}

void report_figure(const char* what, double seconds) {
  std::printf("[ figure   ] %s: %.3f s\n", what, seconds);
  ::testing::Test::RecordProperty(what, std::to_string(seconds));
}

// A recovering driver backs off 10 ms, 20 ms, ... up to 1 s between attempts,
// then resets (100 ms) and waits for the gyro start-up (60 ms): the bound.
constexpr double kRecoveryBoundS = 1.3;

/// A fault that makes one sensor unusable while it lasts (its transfers
/// fail): every pair of it flagged and accounted for, one recovery, and the
/// recovery time within the bound. Returns the run for what else to check.
FaultRun expect_recovers_from(const std::string& kind, int sensor, double for_s,
                              const char* figure) {
  FaultRun run = run_fault(kind, sensor, 2.0, for_s, 2.0);
  expect_served_throughout(run);
  expect_faults_accounted(run, sensor);
  EXPECT_GE(run.unusable(sensor), run.fault["ticks"].get<std::uint64_t>())
      << "every pair of the fault is unusable";
  EXPECT_EQ(run.sensor(sensor)["recoveries"], 1);
  const double recovery = run.recovery_s("fault");
  report_figure(figure, recovery);
  EXPECT_LT(recovery, kRecoveryBoundS);
  return run;
}

TEST(Faults, NackStormOnOneAddress) {
  const FaultRun run = expect_recovers_from("nack", 2, 1.0, "nack storm, recovery after it ends");
  EXPECT_GT(run.sensor(2)["bad_transfers"].get<std::uint64_t>(), 8u);
  EXPECT_EQ(run.status["acquisition"]["recoveries"], 1);
  EXPECT_THAT(run.log, ::testing::HasSubstr("sensor recovery"));
}

TEST(Faults, BusTimeouts) {
  expect_recovers_from("timeout", 1, 1.0, "bus timeouts, recovery after they end");
}

TEST(Faults, SensorGoneForFiveSecondsAndBackPowerCycled) {
  expect_recovers_from("vanish", 2, 5.0, "sensor back after 5 s away, recovery");
}

TEST(Faults, SensorResetMidRunLosesItsConfiguration) {
  const FaultRun run = run_fault("reset", 2, 2.0, 0.0, 2.0);
  expect_served_throughout(run);
  expect_faults_accounted(run, 2);
  EXPECT_EQ(run.fault["ticks"], 1);
  EXPECT_EQ(run.sensor(2)["resets"], 2) << "bring-up, then the recovery";
  EXPECT_GE(run.sensor(2)["bad_registers"].get<int>(), 1);
  EXPECT_EQ(run.sensor(2)["recoveries"], 1);
  // A reset chip sleeps: its data freeze and read as stale from the third
  // repeat, until a register check finds the lost configuration.
  const std::int64_t at = run.fault["applied_mono_ns"].get<std::int64_t>();
  std::size_t unflagged = 0;
  double detected_s = 1e9;
  for (const json& m : run.messages) {
    if (t_of(m) + 2'000'000 < at) continue;
    if (has_flag(m, "fault")) {
      detected_s = static_cast<double>(t_of(m) - at) / 1e9;
      break;
    }
    ++unflagged;
  }
  report_figure("reset, first flagged pair after it", detected_s);
  EXPECT_LE(unflagged, 3u) << "pairs after the reset published before it was noticed";
  EXPECT_GT(run.unusable(2), 0u);
  // The last pair it made unusable (held misaligned pairs aside: see above).
  const std::int64_t last_faulted =
      t_of(*std::find_if(run.messages.rbegin(), run.messages.rend(), [](const json& m) {
        return has_flag(m, "fault") && !has_flag(m, "misaligned");
      }));
  const double recovery = static_cast<double>(last_faulted - at) / 1e9;
  report_figure("reset, recovered after", recovery);
  EXPECT_LT(recovery, 0.5);
}

TEST(Faults, StuckSensorRepeatingOneSample) {
  const FaultRun run = run_fault("stuck", 2, 2.0, 1.0, 1.0);
  expect_served_throughout(run);
  expect_faults_accounted(run, 2);
  const auto ticks = run.fault["ticks"].get<std::uint64_t>();
  const auto stale = run.sensor(2)["stale_reads"].get<std::uint64_t>();
  // From the third repeat of one sample (Mpu9150Config::repeats_before_stale).
  EXPECT_GE(stale + 3, ticks);
  EXPECT_LE(stale, ticks);
  EXPECT_EQ(run.sensor(2)["resets"], 1) << "a stuck output is flagged, not reset";
  const double recovery = run.recovery_s("fault");
  report_figure("stuck output, recovery after it moves again", recovery);
  EXPECT_LT(recovery, 0.05);
}

TEST(Faults, SaturatedAccelerometer) {
  const FaultRun run = run_fault("saturate", 2, 2.0, 1.0, 1.0);
  expect_served_throughout(run);
  EXPECT_EQ(run.status["acquisition"]["sensor_faults"], 0) << "the data is there, clipped";
  const std::int64_t on = run.fault["applied_mono_ns"].get<std::int64_t>();
  const std::int64_t off = run.fault["cleared_mono_ns"].get<std::int64_t>();
  std::size_t inside = 0;
  for (const json& m : run.messages) {
    if (t_of(m) > on + 10'000'000 && t_of(m) < off - 10'000'000) {
      ++inside;
      EXPECT_TRUE(has_flag(m, "saturated")) << m.dump();
    }
    if (t_of(m) < on - 10'000'000) {
      EXPECT_FALSE(has_flag(m, "saturated")) << m.dump();
    }
  }
  EXPECT_GT(inside, 150u);
  // Flagged until the filter has forgotten the clipped samples: its settling
  // time, 0.19 s for sim.toml's 4th-order 10 Hz Bessel filter.
  const double recovery = run.recovery_s("saturated");
  report_figure("saturation, unflagged again after it ends", recovery);
  EXPECT_LT(recovery, 0.3);
}

TEST(Faults, BrokenFsyncWireInFifoMode) {
  // config/sim-1khz.toml: the pairs come from both FIFOs, aligned by the
  // clocks the FSYNC tags fit. Sensor 2's wire broken for 3 s: after a
  // second without tags its clock is only extrapolated, and the pairs say so.
  const FaultRun run = run_fault("fsync", 2, 2.0, 3.0, 1.5, "", "sim-1khz.toml");
  expect_served_throughout(run);
  const std::int64_t on = run.fault["applied_mono_ns"].get<std::int64_t>();
  const std::int64_t off = run.fault["cleared_mono_ns"].get<std::int64_t>();
  std::size_t before = 0;
  std::size_t unsettled_before = 0;
  std::size_t lost = 0;
  std::size_t after = 0;
  std::size_t unsettled_after = 0;
  for (const json& m : run.messages) {
    const std::int64_t t = t_of(m);
    if (t > on - 1'000'000'000 && t < on) {
      ++before;
      if (has_flag(m, "timing_unsettled")) ++unsettled_before;
    }
    if (t > on + 1'200'000'000 && t < off) {
      ++lost;
      EXPECT_TRUE(has_flag(m, "timing_unsettled")) << "no tag proves the timing";
      EXPECT_FALSE(has_flag(m, "synced"));
    }
    if (t > off + 500'000'000) {
      ++after;
      if (has_flag(m, "timing_unsettled")) ++unsettled_after;
    }
  }
  EXPECT_GT(before, 500u);
  EXPECT_EQ(unsettled_before, 0u);
  EXPECT_GT(lost, 1'000u);
  EXPECT_GT(after, 500u);
  EXPECT_EQ(unsettled_after, 0u) << "the tags are back and prove the timing again";
  const json& chip = run.status["fifo"]["chips"][1];
  EXPECT_EQ(chip["tag_losses"], 1);
  EXPECT_EQ(chip["tags_lost"], false);
  EXPECT_EQ(run.status["fifo"]["chips"][0]["tag_losses"], 0);
  EXPECT_THAT(run.log, ::testing::HasSubstr("sensor 2: no FSYNC tag for over a second"));
  EXPECT_THAT(run.log, ::testing::HasSubstr("sensor 2: FSYNC tags again"));
}

TEST(Faults, BrokenFsyncWire) {
  const FaultRun run = run_fault("fsync", 2, 2.0, 1.0, 1.0);
  expect_served_throughout(run);
  const std::int64_t on = run.fault["applied_mono_ns"].get<std::int64_t>();
  const std::int64_t off = run.fault["cleared_mono_ns"].get<std::int64_t>();
  std::size_t inside = 0;
  std::size_t before = 0;
  std::size_t misaligned_before = 0;
  std::size_t after = 0;
  std::size_t misaligned_after = 0;
  for (const json& m : run.messages) {
    if (t_of(m) < on - 10'000'000) {
      ++before;
      if (has_flag(m, "misaligned")) ++misaligned_before;
    }
    if (t_of(m) > on + 10'000'000 && t_of(m) < off - 10'000'000) {
      ++inside;
      EXPECT_TRUE(has_flag(m, "misaligned")) << "a pair not proven simultaneous is flagged";
    }
    if (t_of(m) > off + 50'000'000) {
      ++after;
      if (has_flag(m, "misaligned")) ++misaligned_after;
    }
  }
  EXPECT_GT(inside, 150u);
  EXPECT_GE(run.status["acquisition"]["misaligned_pairs"].get<std::uint64_t>(),
            run.fault["ticks"].get<std::uint64_t>() - 1);
  // Afterwards as before: a busy machine makes the odd read late, wire or no
  // wire, so the allowance is 5 % plus twice the rate this run saw before the
  // fault. A wire whose tags did not come back would misalign nearly all.
  ASSERT_GT(before, 50u);
  ASSERT_GT(after, 50u);
  const std::size_t allowed = after / 20 + 2 * misaligned_before * after / before;
  EXPECT_LE(misaligned_after, allowed) << "the tags come back with the wire (" << misaligned_before
                                       << " of " << before << " misaligned before the fault)";
}

TEST(Faults, TriggerThatJitters) {
  // Each tick up to 2.4 ms late at 200 pairs/s (5 ms): spacings from 2.6 to
  // 7.4 ms, under the trigger's lateness bound (half a period): none is lost.
  constexpr std::int64_t kPeriodNs = 5'000'000;
  const FaultRun run = run_fault("jitter", 2, 2.0, 1.0, 1.0, "jitter_us = 2400\n");
  expect_served_throughout(run);
  EXPECT_EQ(run.status["acquisition"]["sensor_faults"], 0) << "the sensors are not touched";
  const std::int64_t on = run.fault["applied_mono_ns"].get<std::int64_t>();
  const std::int64_t off = run.fault["cleared_mono_ns"].get<std::int64_t>();
  const auto pairs_counted = run.status["acquisition"]["pairs"].get<std::uint64_t>();
  std::size_t inside = 0;
  std::size_t irregular_inside = 0;
  std::size_t with_omega_inside = 0;
  std::size_t aligned_inside = 0;
  std::size_t before = 0;
  std::size_t irregular_before = 0;
  std::uint64_t irregular_seen = 0;  ///< of the pairs STATUS counted
  for (const json& m : run.messages) {
    const bool irregular = has_flag(m, "irregular_tick");
    if (irregular && m["seq"].get<std::uint64_t>() < pairs_counted) ++irregular_seen;
    if (t_of(m) > on + kPeriodNs && t_of(m) <= off) {
      ++inside;
      if (irregular) ++irregular_inside;
      // Uneven steps, not bad data: the estimate is still made, for every
      // pair whose tags held (a late read on a loaded host loses its tags
      // and is held, with or without jitter).
      if (!has_flag(m, "misaligned")) {
        ++aligned_inside;
        if (m.contains("omega") && m["omega"].is_number()) ++with_omega_inside;
      }
    }
    if (t_of(m) < on) {
      ++before;
      if (irregular) ++irregular_before;
    }
  }
  std::printf("[ figure   ] irregular ticks: %zu of %zu pairs in the fault, %zu of %zu before it\n",
              irregular_inside, inside, irregular_before, before);
  ASSERT_GT(inside, 150u);
  ASSERT_GT(before, 150u);
  // About (1 - 1.25 / 2.4)^2 = 23 % of the spacings are off by over 1.25 ms.
  // A loaded machine makes some of its own (the flag shows any trigger's
  // jitter, the wake-up latency included): the fault's must stand out.
  EXPECT_GT(irregular_inside, inside / 8) << "a jittering trigger shows in the flags";
  EXPECT_GT(irregular_inside * before, 2 * irregular_before * inside);
  EXPECT_GE(with_omega_inside, aligned_inside * 95 / 100);
  // STATUS counts every flagged pair: those the watcher saw, and at most
  // every pair before its first.
  const auto counted = run.status["acquisition"]["irregular_ticks"].get<std::uint64_t>();
  const auto first_seen = run.messages.front()["seq"].get<std::uint64_t>();
  EXPECT_GE(counted, irregular_seen);
  EXPECT_LE(counted, irregular_seen + first_seen + 1);  // + 1: one snapshot is not one instant
  const json& spacing = run.status["tick_interval_error_ns"];
  EXPECT_GT(spacing["max"].get<std::int64_t>(), 1'500'000) << spacing.dump();
  const double recovery = run.recovery_s("irregular_tick");
  report_figure("trigger jitter, even spacing again after it ends", recovery);
  EXPECT_LT(recovery, 0.05);
}

}  // namespace
}  // namespace omega::test
