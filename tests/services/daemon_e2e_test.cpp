// omegad end to end: the real binary in a temporary directory, on the shipped
// simulated configuration (simulator -> fake chips -> fake bus -> real
// drivers -> acquisition -> pipeline -> publisher -> server), driven through
// its socket as a client would.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>

#include <spawn.h>
#include <sys/wait.h>
#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <ctime>
#include <regex>
#include <thread>

#include "daemon_process.hpp"
#include "line_client.hpp"

namespace omega::test {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

constexpr double kPairRateHz = 200.0;  // config/sim.toml
constexpr double kRadToDeg = 57.29577951308232;
constexpr double kPi = 3.14159265358979323846;

std::int64_t now_ns(clockid_t clock) {
  timespec ts{};
  clock_gettime(clock, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

/// The configuration every test of the shared daemon runs on: the shipped
/// sim.toml, with a short stall timeout so a stalled watcher is dropped quickly.
std::string shared_config() {
  return SimConfig().set("server", "stall_timeout_s", 1.0).set("server", "queue_kib", 32).text();
}

/// OMEGA messages a client collects over a span, by the daemon's clock.
struct Collected {
  std::vector<json> messages;
  [[nodiscard]] double rate_hz() const {
    if (messages.size() < 2) return 0.0;
    const double span = static_cast<double>(messages.back()["t_mono_ns"].get<std::int64_t>() -
                                            messages.front()["t_mono_ns"].get<std::int64_t>());
    return static_cast<double>(messages.size() - 1) / (span / 1e9);
  }
};

/// Reads every client round-robin for `duration_ms`, keeping OMEGA messages.
std::vector<Collected> collect(std::vector<LineClient>& clients, int duration_ms) {
  std::vector<Collected> out(clients.size());
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(duration_ms);
  while (std::chrono::steady_clock::now() < deadline) {
    for (std::size_t i = 0; i < clients.size(); ++i) {
      for (;;) {
        const json m = clients[i].read_json(0);
        if (m.is_null() || m.is_discarded()) break;
        if (m.value("class", "") == "OMEGA") out[i].messages.push_back(m);
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return out;
}

class SimDaemon : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new TempDir();
    daemon_ = new DaemonProcess(*dir_, shared_config());
    ASSERT_TRUE(daemon_->wait_ready()) << daemon_->log();
  }
  static void TearDownTestSuite() {
    const ExitStatus status = daemon_->terminate();
    EXPECT_TRUE(status.exited && status.code == 0) << daemon_->log();
    delete daemon_;
    delete dir_;
  }
  void TearDown() override {
    if (HasFailure()) std::fprintf(stderr, "omegad log:\n%s\n", daemon_->log().c_str());
  }

  static LineClient connect() {
    LineClient client(daemon_->socket());
    EXPECT_TRUE(client.connected());
    EXPECT_EQ(client.read_json().value("class", ""), "VERSION");
    return client;
  }
  static json status() { return connect().request(R"({"cmd":"status"})", "STATUS"); }

  static TempDir* dir_;
  static DaemonProcess* daemon_;
};

TempDir* SimDaemon::dir_ = nullptr;
DaemonProcess* SimDaemon::daemon_ = nullptr;

TEST_F(SimDaemon, GreetsWithVersion) {
  LineClient client(daemon_->socket());
  const json version = client.read_json();
  EXPECT_EQ(version["class"], "VERSION");
  EXPECT_EQ(version["release"], OMEGA_RELEASE);
  EXPECT_EQ(version["proto"], 1);
  EXPECT_EQ(client.request(R"({"cmd":"version"})", "VERSION"), version);
}

TEST_F(SimDaemon, StatusDescribesTheRig) {
  const json s0 = status();
  std::this_thread::sleep_for(std::chrono::milliseconds(1200));  // one report interval
  const json s = status();
  EXPECT_EQ(s["source"], "simulated");
  EXPECT_EQ(s["ready"], true);
  EXPECT_GT(s["uptime_s"].get<double>(), 0.5);
  EXPECT_EQ(s["sampling"]["rate_hz"], 200);
  EXPECT_EQ(s["sampling"]["chip_rate_hz"], 1000);
  // The simulated rig runs on an ordinary thread: a busy machine makes it
  // lose ticks, which it must count. Ticks delivered and ticks lost together
  // keep the configured cadence.
  EXPECT_GT(s["sampling"]["measured_rate_hz"].get<double>(), 0.8 * kPairRateHz);
  EXPECT_LT(s["sampling"]["measured_rate_hz"].get<double>(), 1.02 * kPairRateHz);
  EXPECT_EQ(s["trigger"]["mode"], "gpio-out");
  EXPECT_EQ(s["trigger"]["hardware_synchronous"], true);
  ASSERT_EQ(s["sensors"].size(), 2u);
  EXPECT_EQ(s["sensors"][0]["address"], "0x68");
  EXPECT_EQ(s["sensors"][1]["address"], "0x69");
  for (const auto& sensor : s["sensors"]) {
    EXPECT_EQ(sensor["healthy"], true);
    EXPECT_EQ(sensor["state"], "running");
    EXPECT_GT(sensor["reads"].get<std::uint64_t>(), 100u);
    EXPECT_EQ(sensor["read_failures"], 0);
  }
  const json& a = s["acquisition"];
  EXPECT_GT(a["pairs"].get<std::uint64_t>(), 100u);
  auto ticks = [](const json& status) {
    return status["acquisition"]["pairs"].get<double>() +
           status["acquisition"]["missed_ticks"].get<double>();
  };
  const double cadence =
      (ticks(s) - ticks(s0)) / (s["uptime_s"].get<double>() - s0["uptime_s"].get<double>());
  EXPECT_NEAR(cadence, kPairRateHz, 0.03 * kPairRateHz) << "every tick is a pair or counted lost";
  // Both chips latch every strobe; only a pair whose read a busy machine
  // delayed past the tag window may be flagged, and the daemon counts those.
  // (How many there are is the machine's load, not the daemon's doing.)
  EXPECT_LE(a["misaligned_pairs"].get<std::uint64_t>(), a["late_pairs"].get<std::uint64_t>())
      << "a pair misaligned although read in time: the simulated FSYNC wiring is broken";
  // Sensor 2 is read right after sensor 1: one 14-byte block read at 400 kHz,
  // 157 bit times = 392.5 us on the wire, plus the wake-up of the sleep.
  EXPECT_GE(s["skew_ns"]["median"].get<double>(), 380e3);
  EXPECT_LE(s["skew_ns"]["median"].get<double>(), 1500e3);
  EXPECT_EQ(s["calibration"]["applied"], false);
  EXPECT_EQ(s["estimator"]["kind"], "fused");
  // The pipeline's settings, as a client needs them to run it (sim.toml's).
  const json& p = s["pipeline"];
  EXPECT_EQ(p["sample_rate_hz"], 200.0);
  EXPECT_EQ(p["filter_order"], 4);
  EXPECT_EQ(p["filter_cutoff_hz"], 10.0);
  EXPECT_EQ(p["sign_axis"], json::array({0.0, 1.0, 0.0}));
  EXPECT_NEAR(p["accel_bias_sigma_mps2"].get<double>(), 5e-3 * 9.80665, 1e-12)
      << "estimator.residual_bias_mg's default, in SI";
  // DLPF_CFG 1's 184 Hz as a noise bandwidth (x pi/2), below the chips' 500 Hz Nyquist.
  EXPECT_NEAR(p["accel_noise_bandwidth_hz"].get<double>(), 184.0 * M_PI / 2.0, 1e-9);
  EXPECT_GE(s["clients"]["connected"].get<int>(), 1);
  EXPECT_EQ(s["clients"]["max"], 64);
  EXPECT_EQ(s["simulation"]["release_deg"], 30.0);
}

TEST_F(SimDaemon, GetReturnsTheLatestEstimate) {
  LineClient client = connect();
  const json first = client.request(R"({"cmd":"get"})", "OMEGA");
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  const json m = client.request(R"({"cmd":"get"})", "OMEGA");
  ASSERT_FALSE(m.is_null());
  EXPECT_GT(m["seq"].get<std::uint64_t>(), first["seq"].get<std::uint64_t>());
  const double age_s =
      static_cast<double>(now_ns(CLOCK_MONOTONIC) - m["t_mono_ns"].get<std::int64_t>()) / 1e9;
  EXPECT_GE(age_s, 0.0);
  EXPECT_LT(age_s, 0.5) << "the latest pair, not an old one";
  const std::string time = m["time"];
  EXPECT_TRUE(std::regex_match(time, std::regex(R"(\d{4}-\d\d-\d\dT\d\d:\d\d:\d\d\.\d{3}Z)")))
      << time;
  std::tm parsed{};
  strptime(time.c_str(), "%Y-%m-%dT%H:%M:%S", &parsed);
  EXPECT_NEAR(static_cast<double>(timegm(&parsed)),
              static_cast<double>(now_ns(CLOCK_REALTIME) / 1'000'000'000), 2.0);
  for (const char* key : {"omega", "sigma", "omega_t", "alpha"})
    EXPECT_TRUE(m.contains(key)) << key;
  ASSERT_EQ(m["gyro"].size(), 2u);
  EXPECT_EQ(m["gyro"][1].size(), 3u);
  const auto flags = m["flags"].get<std::vector<std::string>>();
  EXPECT_THAT(flags, ::testing::Contains("synced"));
  EXPECT_THAT(flags, ::testing::Contains("simulated"));
  EXPECT_THAT(flags, ::testing::Not(::testing::Contains("calibrated")));
  EXPECT_TRUE(m["truth"].contains("omega"));
  EXPECT_FALSE(m.contains("raw"));
}

TEST_F(SimDaemon, WatchRatesAreWhatWasAsked) {
  const std::vector<double> rates = {10.0, 25.0, 50.0, 0.0};  // 0: every pair
  std::vector<LineClient> clients;
  for (const double rate : rates) {
    clients.push_back(connect());
    const std::string request =
        rate > 0 ? fmt::format(R"({{"cmd":"watch","rate_hz":{}}})", rate) : R"({"cmd":"watch"})";
    const json ack = clients.back().request(request, "WATCH");
    EXPECT_EQ(ack["rate_hz"].get<double>(), rate > 0 ? rate : kPairRateHz);
  }
  const std::vector<Collected> got = collect(clients, 3000);
  for (std::size_t i = 0; i < rates.size(); ++i) {
    const double asked = rates[i] > 0 ? rates[i] : kPairRateHz;
    EXPECT_NEAR(got[i].rate_hz(), asked, 0.05 * asked) << "asked " << asked << " Hz";
    EXPECT_GE(got[i].messages.size(), static_cast<std::size_t>(asked * 2.5)) << "asked " << asked;
  }
  // Every pair means every pair: consecutive sequence numbers.
  std::size_t gaps = 0;
  const auto& all = got.back().messages;
  for (std::size_t i = 1; i < all.size(); ++i) {
    gaps +=
        all[i]["seq"].get<std::uint64_t>() != all[i - 1]["seq"].get<std::uint64_t>() + 1 ? 1 : 0;
  }
  EXPECT_EQ(gaps, 0u);
}

TEST_F(SimDaemon, RawWatchCarriesThePair) {
  LineClient client = connect();
  client.request(R"({"cmd":"watch","rate_hz":20,"raw":true})", "WATCH");
  // Each raw pair carries both chips' FSYNC tags, and the flags say whether
  // they agree: a host slow enough to read a chip after its next sample (a
  // sanitizer build, a loaded machine) gives a misaligned pair, as a real
  // one would. The checks below are made on the first pair both latched.
  json m;
  for (int i = 0; i < 20; ++i) {
    const json candidate = client.read_class("OMEGA");
    ASSERT_TRUE(candidate.contains("raw")) << candidate.dump();
    const json& fsync = candidate["raw"]["fsync"];
    const auto flags = candidate.value("flags", json::array());
    const bool misaligned = std::find(flags.begin(), flags.end(), "misaligned") != flags.end();
    if (misaligned) {
      EXPECT_NE(fsync, json::array({1, 1})) << "flagged misaligned, yet both chips latched";
      continue;
    }
    EXPECT_EQ(fsync, json::array({1, 1})) << "not flagged misaligned: both chips latched";
    m = candidate;
    break;
  }
  ASSERT_FALSE(m.is_null()) << "20 pairs in a row misaligned";
  const json& raw = m["raw"];
  // Sensor 1 hangs below the pivot: X points up the arm and reads about +1 g
  // (centripetal acceleration adds to it), Y (the axis) about 0.
  const double ax = raw["accel"][0][0].get<double>();
  EXPECT_GT(ax, 0.8 * 9.80665 * std::cos(30.0 * kPi / 180.0));
  EXPECT_LT(ax, 1.6 * 9.80665);
  EXPECT_NEAR(raw["accel"][0][1].get<double>(), 0.0, 0.3);
  EXPECT_EQ(raw["counts"][0].size(), 7u);
  EXPECT_GT(raw["read_done_ns"][1].get<std::int64_t>(), raw["read_done_ns"][0].get<std::int64_t>());
  EXPECT_NEAR(raw["temperature_c"][0].get<double>(), 25.0, 5.0);
  client.request(R"({"cmd":"unwatch"})", "WATCH");
}

struct TruthComparison {
  std::size_t used = 0;  ///< converged estimates with a sigma and a truth
  std::size_t within_2_sigma = 0;
  std::size_t sign_errors = 0;  ///< converged, |truth| > 3 sigma, and the sign differs
  double rms_degps = 0.0;       ///< of the converged estimates
  std::size_t centripetal_used = 0;
  double centripetal_rms_degps = 0.0;  ///< |omega_c| against |truth|, where not gated
  double gyro_rms_degps = 0.0;         ///< sensor 1's gyro about Y against the truth
  /// The gyro error fitted as bias + scale * omega + offset * alpha: the
  /// offset is how far apart in time the gyro reading and the truth are (a
  /// misplaced filter delay or truth instant shows here), the residual what
  /// the fit leaves.
  double gyro_offset_ms = 0.0;
  double gyro_residual_rms_degps = 0.0;
};

TruthComparison compare_with_truth(const std::vector<json>& messages) {
  TruthComparison c;
  double sum_sq = 0.0;
  double centripetal_sum_sq = 0.0;
  double gyro_sum_sq = 0.0;
  std::size_t gyro_used = 0;
  Eigen::Matrix3d normal = Eigen::Matrix3d::Zero();
  Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
  for (const json& m : messages) {
    if (!m.contains("truth") || !m.contains("omega")) continue;
    const double truth = m["truth"]["omega"].get<double>();
    const double gyro_error = m["gyro"][0][1].get<double>() - truth;
    gyro_sum_sq += gyro_error * gyro_error;
    ++gyro_used;
    const Eigen::Vector3d regressors(1.0, truth, m["truth"]["alpha"].get<double>());
    normal += regressors * regressors.transpose();
    rhs += regressors * gyro_error;
    if (m.contains("omega_c")) {
      const double e = std::abs(m["omega_c"].get<double>()) - std::abs(truth);
      centripetal_sum_sq += e * e;
      ++c.centripetal_used;
    }
    const auto flags = m["flags"].get<std::vector<std::string>>();
    if (std::find(flags.begin(), flags.end(), "converged") == flags.end()) continue;
    const double sigma = m["sigma"].get<double>();
    const double error = m["omega"].get<double>() - truth;
    ++c.used;
    c.within_2_sigma += std::abs(error) <= 2.0 * sigma ? 1 : 0;
    if (std::abs(truth) > 3.0 * sigma && (m["omega"].get<double>() > 0) != (truth > 0))
      ++c.sign_errors;
    sum_sq += error * error;
  }
  auto rms = [](double sum, std::size_t n) {
    return n > 0 ? std::sqrt(sum / static_cast<double>(n)) * kRadToDeg : 0.0;
  };
  c.rms_degps = rms(sum_sq, c.used);
  c.centripetal_rms_degps = rms(centripetal_sum_sq, c.centripetal_used);
  c.gyro_rms_degps = rms(gyro_sum_sq, gyro_used);
  if (gyro_used > 3) {
    const Eigen::Vector3d fit = normal.ldlt().solve(rhs);
    c.gyro_offset_ms = fit[2] * 1e3;
    // sum (e - x.r)^2 = sum e^2 - fit.rhs for the least-squares fit.
    c.gyro_residual_rms_degps = rms(std::max(0.0, gyro_sum_sq - fit.dot(rhs)), gyro_used);
  }
  std::printf(
      "estimates vs truth: fused %zu converged, RMS %.3f deg/s, %.1f %% within 2 sigma, %zu "
      "sign errors; centripetal RMS %.3f deg/s over %zu; gyro RMS %.3f deg/s, %.2f ms from "
      "the truth, %.3f deg/s beside that\n",
      c.used, c.rms_degps,
      c.used > 0 ? 100.0 * static_cast<double>(c.within_2_sigma) / static_cast<double>(c.used)
                 : 0.0,
      c.sign_errors, c.centripetal_rms_degps, c.centripetal_used, c.gyro_rms_degps,
      c.gyro_offset_ms, c.gyro_residual_rms_degps);
  return c;
}

/// Waits until the daemon has run `seconds` (the fused estimator settles after the release).
void wait_for_uptime(LineClient& client, double seconds) {
  for (;;) {
    const double uptime = client.request(R"({"cmd":"status"})", "STATUS")["uptime_s"].get<double>();
    if (uptime >= seconds) return;
    std::this_thread::sleep_for(
        std::chrono::milliseconds(static_cast<int>((seconds - uptime) * 1000) + 10));
  }
}

/// Every pair for `duration_ms`, once the daemon has run `after_s`.
std::vector<json> watch_every_pair(const DaemonProcess& daemon, double after_s, int duration_ms) {
  std::vector<LineClient> clients;
  clients.emplace_back(daemon.socket());
  clients[0].read_json();
  wait_for_uptime(clients[0], after_s);
  clients[0].request(R"({"cmd":"watch"})", "WATCH");
  return collect(clients, duration_ms)[0].messages;
}

/// How many of `messages` carry `flag`.
std::size_t count_flagged(const std::vector<json>& messages, const std::string& flag) {
  std::size_t n = 0;
  for (const json& m : messages) {
    const auto flags = m["flags"].get<std::vector<std::string>>();
    if (std::find(flags.begin(), flags.end(), flag) != flags.end()) ++n;
  }
  return n;
}

TEST_F(SimDaemon, FusedEstimatesAgreeWithTheTruthWithinTheirSigma) {
  // The shipped simulation: residual calibration errors and noise on both
  // chips, 5 to 9 s after start-up (the arm swings in phase with the wall
  // clock, so the daemon met it wherever it was). The fused
  // estimator aims at 90-99 % of its errors within 2 sigma on its own
  // benches; through the live chain on a busy machine (ticks lost, pairs
  // held) it has been seen between 70 % and 100 %, so the bound here is set
  // to catch a broken chain (a wrong axis, baseline or delay is far outside
  // it), not to grade the estimator. No sign error is ever acceptable.
  std::vector<LineClient> clients;
  clients.push_back(connect());
  wait_for_uptime(clients[0], 5.0);
  clients[0].request(R"({"cmd":"watch"})", "WATCH");
  const TruthComparison c = compare_with_truth(collect(clients, 4000)[0].messages);
  ASSERT_GT(c.used, 600u);
  EXPECT_EQ(c.sign_errors, 0u);
  EXPECT_LT(c.rms_degps, 2.0);
  EXPECT_GE(static_cast<double>(c.within_2_sigma) / static_cast<double>(c.used), 0.60);
  // The gyros (filtered alike) and the truth describe the same instant, to
  // within when the sample was taken: each chip returns its newest sample,
  // taken up to one 1 ms chip period before the read, and a read a busy host
  // makes late still counts as the strobe's while it ends within the tag
  // window (the strobe, 1.04 ms, and one sample), so a loaded run comes out
  // about 1 ms off (0.9 ms seen). A misplaced filter delay (50 ms) would show in full.
  EXPECT_LT(std::abs(c.gyro_offset_ms), 2.0);
  EXPECT_LT(c.gyro_residual_rms_degps, 0.6) << "0.5 % residual gyro scale is 0.26 deg/s RMS";
}

TEST(SimTruth, WithIdealChipsTheChainAddsNoError) {
  // Ideal chips: whatever the estimators do, the chain itself (fake chips,
  // drivers, acquisition, calibration, filter, publisher, truth alignment)
  // must not add error beyond what strobe mode's timing leaves. The
  // centripetal magnitude sqrt(-delta_a . d / |d|^2) is a direct function of
  // the two accelerometers and the baseline, so a wrong baseline, axis or
  // timing anywhere shows in it (a baseline 5 % off: about 2 deg/s RMS).
  // What remains with a sound chain is the skew between the two chips'
  // samples: each returns its newest, taken on its own 1 kHz clock anchored
  // when it was brought up, so the two can be up to a period apart, and the
  // common specific force (gravity turning with the swing) changes between
  // them. Over runs it reads as 0.07-0.56 deg/s RMS, as the chips' phases
  // fall at start-up (only aligning the chips' samples in time removes it).
  TempDir dir;
  DaemonProcess daemon(dir, SimConfig().set("simulation", "sensor_errors", "none").text());
  ASSERT_TRUE(daemon.wait_ready()) << daemon.log();
  std::vector<LineClient> clients;
  clients.emplace_back(daemon.socket());
  clients[0].read_json();
  // The arm moves in phase with the wall clock, so the daemon may meet it
  // mid-swing: its Bessel filter then starts on a moving signal, and its
  // start transient (a few filter time constants, 40 ms group delay) is not
  // the chain's error. Compared from the second second on.
  wait_for_uptime(clients[0], 1.0);
  clients[0].request(R"({"cmd":"watch"})", "WATCH");
  const TruthComparison c = compare_with_truth(collect(clients, 3000)[0].messages);
  ASSERT_GT(c.centripetal_used, 300u);
  EXPECT_LT(c.centripetal_rms_degps, 0.8);
  // Within the tag window: see FusedEstimatesAgreeWithTheTruthWithinTheirSigma.
  EXPECT_LT(std::abs(c.gyro_offset_ms), 2.0) << "ideal gyros see the truth at the same instant";
  EXPECT_LT(c.gyro_residual_rms_degps, 0.3);
  EXPECT_EQ(daemon.terminate().code, 0);
}

TEST(SimTruth, TheFifoModeAtOneKilohertzAlignsTheChipsAndAddsNoError) {
  // config/sim-1khz.toml with ideal chips: 1 000 pairs/s through both
  // FIFOs, sensor 2's clock 1 % fast. Aligned on sensor 1's samples, the
  // pair's two values describe one instant, so the centripetal magnitude
  // loses the strobe mode's skew error (0.07-0.56 deg/s RMS: see
  // WithIdealChipsTheChainAddsNoError). 0.10 deg/s has been seen: the
  // quantisation and the magnitude's square root near the turning points.
  // Half a sample period of skew (gravity turning at 1.2 rad/s, 0.5 ms)
  // adds about 0.3 deg/s at the swing's peak rate.
  TempDir dir;
  DaemonProcess daemon(
      dir, SimConfig("sim-1khz.toml").set("simulation", "sensor_errors", "none").text());
  ASSERT_TRUE(daemon.wait_ready()) << daemon.log();
  const std::vector<json> messages = watch_every_pair(daemon, 1.5, 3000);
  ASSERT_GT(messages.size(), 2'000u);
  EXPECT_EQ(count_flagged(messages, "timing_unsettled"), 0u)
      << "the clocks are fitted well within a second";
  const TruthComparison c = compare_with_truth(messages);
  ASSERT_GT(c.centripetal_used, 1'000u);
  EXPECT_LT(c.centripetal_rms_degps, 0.2);
  EXPECT_LT(std::abs(c.gyro_offset_ms), 0.3) << "a pair's time is its samples' instant";

  LineClient probe(daemon.socket());
  probe.read_json();
  const json status = probe.request(R"({"cmd":"status"})", "STATUS");
  EXPECT_EQ(status["sampling"]["mode"], "fifo");
  EXPECT_NEAR(status["sampling"]["measured_rate_hz"].get<double>(), 1000.0, 50.0);
  const json& fifo = status["fifo"];
  EXPECT_TRUE(fifo["timing_established"].get<bool>()) << status.dump();
  EXPECT_NEAR(fifo["clock_ratio"].get<double>(), 1.0 / 1.01, 1e-4);
  // The estimate is the clock fits' worst-case bounds over sqrt(3), not the
  // skew itself (which the centripetal error above bounds): the bounds widen
  // with the time the strobe's set call takes, 9 us here and 29 us under
  // ThreadSanitizer. A sample period (1 000 us) would be a fit gone wrong.
  EXPECT_GT(fifo["skew_estimate_us"].get<double>(), 0.0);
  EXPECT_LT(fifo["skew_estimate_us"].get<double>(), 100.0);
  EXPECT_EQ(fifo["chips"][0]["overflows"].get<std::uint64_t>(), 0u);
  EXPECT_EQ(fifo["chips"][1]["overflows"].get<std::uint64_t>(), 0u);
  // One read every 5 ms, each strobing: a fifth of a wake-up per pair.
  const double reads = fifo["wakeups"].get<double>();
  const double pairs = status["acquisition"]["pairs"].get<double>();
  EXPECT_LT(reads / pairs, 0.25);
  EXPECT_EQ(daemon.terminate().code, 0) << daemon.log();
}

TEST(SimTruth, AHardwarePwmStrobesTheFifoModeOnItsOwnClock) {
  // trigger.mode = "pwm" on the simulated rig: a simulated PWM drives both
  // chips' FSYNC pins about 50 times a second, and its looped-back input
  // gives the edges with a kernel stamp up to 20 us late. No thread strobes:
  // the tags must still place both chips' samples on one instant.
  TempDir dir;
  DaemonProcess daemon(dir, SimConfig("sim-1khz.toml")
                                .set("simulation", "sensor_errors", "none")
                                .set("trigger", "mode", "pwm")
                                .text());
  ASSERT_TRUE(daemon.wait_ready()) << daemon.log();
  LineClient probe(daemon.socket());
  probe.read_json();
  wait_for_uptime(probe, 2.0);
  const json before = probe.request(R"({"cmd":"status"})", "STATUS");
  const std::vector<json> messages = watch_every_pair(daemon, 2.0, 3000);
  ASSERT_GT(messages.size(), 2'000u);
  EXPECT_EQ(count_flagged(messages, "synced"), messages.size())
      << "every pair's timing is proven by the PWM's tags";
  const TruthComparison c = compare_with_truth(messages);
  ASSERT_GT(c.centripetal_used, 1'000u);
  EXPECT_LT(c.centripetal_rms_degps, 0.2);
  EXPECT_LT(std::abs(c.gyro_offset_ms), 0.3) << "a pair's time is its samples' instant";

  const json status = probe.request(R"({"cmd":"status"})", "STATUS");
  EXPECT_EQ(status["trigger"]["mode"], "pwm");
  EXPECT_EQ(status["trigger"]["hardware_synchronous"], true);
  const json& fifo = status["fifo"];
  EXPECT_TRUE(fifo["timing_established"].get<bool>()) << status.dump();
  EXPECT_NEAR(fifo["clock_ratio"].get<double>(), 1.0 / 1.01, 1e-4);
  EXPECT_GT(fifo["skew_estimate_us"].get<double>(), 0.0);
  EXPECT_LT(fifo["skew_estimate_us"].get<double>(), 100.0);
  // The PWM's period is 20 sample periods and 0.382 of one: 49 strobes a
  // second, whatever the reads do.
  const double strobes_per_s =
      (fifo["strobes"].get<double>() - before["fifo"]["strobes"].get<double>()) /
      (status["uptime_s"].get<double>() - before["uptime_s"].get<double>());
  EXPECT_NEAR(strobes_per_s, 1e3 / 20.382, 3.0);
  EXPECT_EQ(daemon.terminate().code, 0) << daemon.log();
}

TEST(SimTruth, AHardwarePwmStrobesEachPairInTheStrobeMode) {
  // The strobe-per-pair mode on the simulated PWM: each rising edge is a
  // tick (its kernel stamp the pair's time), and both chips' tags prove the
  // pair was taken after it.
  TempDir dir;
  DaemonProcess daemon(dir, SimConfig("sim.toml")
                                .set("simulation", "sensor_errors", "none")
                                .set("trigger", "mode", "pwm")
                                .text());
  ASSERT_TRUE(daemon.wait_ready()) << daemon.log();
  const std::vector<json> messages = watch_every_pair(daemon, 1.5, 3000);
  ASSERT_GT(messages.size(), 400u);
  // A desktop without real-time scheduling wakes late now and then: such a
  // pair is read after its tag window and is not flagged synced.
  EXPECT_GT(static_cast<double>(count_flagged(messages, "synced")),
            0.95 * static_cast<double>(messages.size()));
  LineClient probe(daemon.socket());
  probe.read_json();
  const json status = probe.request(R"({"cmd":"status"})", "STATUS");
  EXPECT_EQ(status["trigger"]["mode"], "pwm");
  EXPECT_EQ(status["trigger"]["hardware_synchronous"], true);
  EXPECT_NEAR(status["sampling"]["measured_rate_hz"].get<double>(), 200.0, 10.0);
  EXPECT_EQ(daemon.terminate().code, 0) << daemon.log();
}

TEST(SimTruth, ChipsOnOneClkinReferenceAreFittedWithOnePeriod) {
  // Both simulated boards on one CLKIN reference (clock_source
  // "external-19m2"): the alignment fits one period for both and only the
  // phases apart, so the ratio is exactly 1, and the pairs are as good as
  // with two clocks fitted apart.
  TempDir dir;
  DaemonProcess daemon(dir, SimConfig("sim-1khz.toml")
                                .set("simulation", "sensor_errors", "none")
                                .set("sensors", "clock_source", "external-19m2")
                                .text());
  ASSERT_TRUE(daemon.wait_ready()) << daemon.log();
  const std::vector<json> messages = watch_every_pair(daemon, 1.5, 3000);
  ASSERT_GT(messages.size(), 2'000u);
  const TruthComparison c = compare_with_truth(messages);
  ASSERT_GT(c.centripetal_used, 1'000u);
  EXPECT_LT(c.centripetal_rms_degps, 0.2);

  LineClient probe(daemon.socket());
  probe.read_json();
  const json status = probe.request(R"({"cmd":"status"})", "STATUS");
  const json& fifo = status["fifo"];
  EXPECT_TRUE(fifo["timing_established"].get<bool>()) << status.dump();
  EXPECT_TRUE(fifo["shared_clock"].get<bool>());
  EXPECT_EQ(fifo["shared_misses"].get<std::uint64_t>(), 0u);
  EXPECT_EQ(fifo["clock_ratio"].get<double>(), 1.0);
  EXPECT_EQ(fifo["chips"][0]["period_us"].get<double>(),
            fifo["chips"][1]["period_us"].get<double>());
  // 15 ppm off nominal, which the fit against a loaded host's strobe times
  // resolves only to some 10 ppm: a fit gone wrong is off by far more.
  EXPECT_NEAR(fifo["chips"][0]["period_us"].get<double>(), 1000.0, 0.1);
  EXPECT_LT(fifo["skew_estimate_us"].get<double>(), 100.0);
  EXPECT_EQ(daemon.terminate().code, 0) << daemon.log();
}

TEST(SimTruth, ARestartMeetsTheArmMidSwingAndIsNeverConfidentlyWrong) {
  // config/sim.toml takes the swing's phase from the wall clock, as a real
  // arm keeps swinging whatever the daemon does. Killed (as the watchdog
  // does) and started again, the daemon meets the arm in motion; nothing it
  // publishes is flagged converged while confidently wrong, and it converges.
  TempDir dir;
  const std::string config = SimConfig().text();
  ASSERT_TRUE(std::regex_search(config, std::regex(R"(motion_clock = ["']wall["'])")))
      << "config/sim.toml";
  {
    DaemonProcess first(dir, config);
    ASSERT_TRUE(first.wait_ready()) << first.log();
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    first.signal(SIGKILL);
  }
  DaemonProcess second(dir, config);
  ASSERT_TRUE(second.wait_ready()) << second.log();
  std::vector<LineClient> clients;
  clients.emplace_back(second.socket());
  clients[0].read_json();
  clients[0].request(R"({"cmd":"watch"})", "WATCH");
  const std::vector<json> messages = collect(clients, 6000)[0].messages;
  ASSERT_GT(messages.size(), 800u);
  double fastest_early = 0.0;
  std::size_t converged = 0;
  std::size_t confidently_wrong = 0;
  std::size_t sign_unknown_and_converged = 0;
  const auto first_ns = messages.front()["t_mono_ns"].get<std::int64_t>();
  for (const json& m : messages) {
    if (!m.contains("truth")) continue;
    const double truth = m["truth"]["omega"].get<double>();
    if (m["t_mono_ns"].get<std::int64_t>() - first_ns < 1'000'000'000) {
      fastest_early = std::max(fastest_early, std::abs(truth));
    }
    const auto flags = m["flags"].get<std::vector<std::string>>();
    const auto has = [&flags](const char* f) {
      return std::find(flags.begin(), flags.end(), f) != flags.end();
    };
    if (!has("converged") || !m.contains("omega")) continue;
    ++converged;
    if (has("sign_unknown")) ++sign_unknown_and_converged;
    const double error = std::abs(m["omega"].get<double>() - truth);
    if (error > 5.0 * m["sigma"].get<double>() && error > 2.0 * kDegToRad) ++confidently_wrong;
  }
  // A 30-degree swing at 73 deg/s peak: over any second the arm passes 40.
  EXPECT_GT(fastest_early * kRadToDeg, 20.0) << "the restarted daemon met an arm at rest";
  EXPECT_GT(converged, messages.size() / 3) << "it converged within a few seconds";
  EXPECT_EQ(confidently_wrong, 0u);
  EXPECT_EQ(sign_unknown_and_converged, 0u);
  EXPECT_EQ(second.terminate().code, 0) << second.log();
}

TEST_F(SimDaemon, SixtyFourClientsAtOnce) {
  std::vector<LineClient> clients;
  for (int i = 0; i < 64; ++i) {
    clients.emplace_back(daemon_->socket());
    ASSERT_TRUE(clients.back().connected()) << i;
  }
  for (auto& client : clients) ASSERT_EQ(client.read_json().value("class", ""), "VERSION");
  LineClient extra(daemon_->socket());
  const json refusal = extra.read_json();
  EXPECT_EQ(refusal["class"], "ERROR");
  EXPECT_THAT(refusal["message"].get<std::string>(), HasSubstr("too many clients: 64 connected"));
  for (auto& client : clients) client.send("{\"cmd\":\"watch\",\"rate_hz\":20}\n");
  const std::vector<Collected> got = collect(clients, 2500);
  for (std::size_t i = 0; i < got.size(); ++i) {
    EXPECT_NEAR(got[i].rate_hz(), 20.0, 1.0) << "client " << i;
    EXPECT_GE(got[i].messages.size(), 40u) << "client " << i;
  }
}

TEST_F(SimDaemon, BadRequestsAreAnsweredAndTheConnectionStaysUsable) {
  LineClient client = connect();
  EXPECT_THAT(client.request("{\"cmd\":", "ERROR")["message"].get<std::string>(),
              HasSubstr("malformed request"));
  EXPECT_THAT(client.request(R"({"cmd":"launch"})", "ERROR")["message"].get<std::string>(),
              HasSubstr("unknown cmd \"launch\""));
  EXPECT_THAT(
      client.request(R"({"cmd":"watch","rate_hz":5000})", "ERROR")["message"].get<std::string>(),
      HasSubstr("allowed: a number > 0 and <= 200"));
  EXPECT_THAT(client.request(std::string(200'000, '{'), "ERROR")["message"].get<std::string>(),
              HasSubstr("longer than 4096 bytes"));
  EXPECT_EQ(client.request(std::string("\x01\xff\x00garbage", 10), "ERROR")["class"], "ERROR");
  EXPECT_EQ(client.request(R"({"cmd":"status"})", "STATUS")["class"], "STATUS");
}

TEST_F(SimDaemon, StalledWatcherNeitherSlowsSamplingNorOtherClients) {
  // Ticks (pairs and the ones counted lost) and pairs over the daemon's uptime.
  struct Counts {
    double ticks, pairs, uptime;
  };
  auto counts = [] {
    const json s = status();
    const double pairs = s["acquisition"]["pairs"].get<double>();
    return Counts{pairs + s["acquisition"]["missed_ticks"].get<double>(), pairs,
                  s["uptime_s"].get<double>()};
  };
  const json before = status();
  const Counts c0 = counts();
  // A client that asks for everything, raw, and never reads; a small receive
  // buffer so its queue fills within the test.
  LineClient stalled(daemon_->socket());
  const int small = 4096;
  setsockopt(stalled.fd(), SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
  stalled.send("{\"cmd\":\"watch\",\"raw\":true}\n");
  std::vector<LineClient> watchers;
  for (int i = 0; i < 3; ++i) {
    watchers.push_back(connect());
    watchers.back().request(R"({"cmd":"watch","rate_hz":50})", "WATCH");
  }
  const std::vector<Collected> got = collect(watchers, 3000);
  const Counts c1 = counts();
  EXPECT_NEAR((c1.ticks - c0.ticks) / (c1.uptime - c0.uptime), kPairRateHz, 0.02 * kPairRateHz)
      << "the sampling cadence is unchanged";
  EXPECT_GT((c1.pairs - c0.pairs) / (c1.uptime - c0.uptime), 0.95 * kPairRateHz)
      << "and hardly a tick is lost, even on a busy machine";
  for (const auto& c : got) {
    EXPECT_NEAR(c.rate_hz(), 50.0, 2.5);
    for (const auto& m : c.messages)
      EXPECT_FALSE(m.contains("dropped")) << "well-behaved clients lose nothing";
  }
  // The stalled client is dropped once its queue has stayed full for
  // stall_timeout_s (1 s here); reading it now would un-stall it, so ask STATUS.
  json after = status();
  for (int i = 0;
       i < 60 && after["clients"]["dropped_stalled"] == before["clients"]["dropped_stalled"]; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    after = status();
  }
  EXPECT_EQ(after["clients"]["dropped_stalled"].get<int>(),
            before["clients"]["dropped_stalled"].get<int>() + 1);
  EXPECT_GT(after["clients"]["messages_dropped"].get<int>(),
            before["clients"]["messages_dropped"].get<int>());
  EXPECT_TRUE(stalled.closed_by_peer(3000));
}

TEST_F(SimDaemon, OmegactlStatusGetAndWatch) {
  const std::string out = dir_->file("ctl.out");
  const std::string err = dir_->file("ctl.err");
  ExitStatus s = run_program({OMEGACTL_BINARY, "--socket", daemon_->socket(), "status"}, out, err);
  EXPECT_EQ(s.code, 0) << read_file(err);
  EXPECT_THAT(read_file(out), HasSubstr("200 pairs/s configured"));
  EXPECT_THAT(read_file(out), HasSubstr("sensor 2    0x69 running"));
  // One pair may be faulted (a misaligned pair on a loaded machine, shown as
  // "(none)" with its flags): a few gets must show a value.
  const std::regex value(R"(omega +[-+]\d+\.\d\d deg/s +[-+]\d\.\d{4} rad/s)");
  bool shown = false;
  for (int attempt = 0; attempt < 5 && !shown; ++attempt) {
    s = run_program({OMEGACTL_BINARY, "--socket", daemon_->socket(), "get"}, out, err);
    EXPECT_EQ(s.code, 0) << read_file(err);
    shown = std::regex_search(read_file(out), value);
  }
  EXPECT_TRUE(shown) << read_file(out);
  s = run_program({OMEGACTL_BINARY, "--socket", daemon_->socket(), "watch", "--json", "--rate",
                   "50", "--count", "10"},
                  out, err);
  EXPECT_EQ(s.code, 0) << read_file(err);
  std::istringstream lines(read_file(out));
  int omegas = 0;
  for (std::string line; std::getline(lines, line);) {
    const json m = json::parse(line, nullptr, false);
    ASSERT_FALSE(m.is_discarded()) << line;
    omegas += m["class"] == "OMEGA" ? 1 : 0;
  }
  EXPECT_EQ(omegas, 10);
  // A rate above output.max_rate_hz (200 here) is refused by the daemon:
  // the command says why and ends, rather than waiting for what will not come.
  s = run_program({OMEGACTL_BINARY, "watch", "--json", "--rate", "500", "-s", daemon_->socket()},
                  out, err);
  EXPECT_EQ(s.code, 1);
  EXPECT_THAT(read_file(err), HasSubstr("omegad: "));
  EXPECT_THAT(read_file(err), HasSubstr("200"));
}

/// Each of these runs its own daemon.
class OwnDaemon : public ::testing::Test {
 protected:
  TempDir dir_;
};

TEST_F(OwnDaemon, RootIsRefusedUnlessAllowed) {
  TempDir dir;
  write_file(dir.file("c.toml"), SimConfig().text());
  const std::vector<std::string> plain = {OMEGAD_BINARY, "--config",         dir.file("c.toml"),
                                          "--socket",    dir.file("s.sock"), "--foreground"};
  if (geteuid() == 0) {
    const ExitStatus s = run_program(plain, dir.file("out"), dir.file("err"));
    EXPECT_EQ(s.code, 77) << "EX_NOPERM";
    EXPECT_THAT(read_file(dir.file("err")), HasSubstr("refusing to run as root"));
    EXPECT_THAT(read_file(dir.file("err")), HasSubstr("--allow-root"));
    EXPECT_FALSE(std::filesystem::exists(dir.file("s.sock"))) << "nothing was served";
  } else {
    // Not root: the same command starts, as every other test here shows;
    // this one shows it for the command without --allow-root.
    DaemonProcess daemon(dir, SimConfig().text());
    EXPECT_TRUE(daemon.wait_ready()) << daemon.log();
  }
}

TEST_F(OwnDaemon, SigtermStopsCleanly) {
  DaemonProcess daemon(dir_, SimConfig().text());
  ASSERT_TRUE(daemon.wait_ready()) << daemon.log();
  LineClient watcher(daemon.socket());
  watcher.send("{\"cmd\":\"watch\",\"rate_hz\":10}\n");
  const ExitStatus status = daemon.terminate();
  EXPECT_TRUE(status.exited);
  EXPECT_EQ(status.code, 0) << daemon.log();
  struct stat st {};
  EXPECT_NE(lstat(daemon.socket().c_str(), &st), 0) << "the socket is removed";
  EXPECT_THAT(daemon.log(), HasSubstr("sensors asleep, socket removed"));
  EXPECT_TRUE(watcher.closed_by_peer());
}

TEST_F(OwnDaemon, StaleSocketIsReplacedAndALiveOneIsRefused) {
  // A socket file nobody listens on, as a crashed daemon leaves it.
  const std::string path = dir_.file("omegad.sock");
  {
    const int fd = socket(AF_UNIX, SOCK_STREAM, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::strncpy(address.sun_path, path.c_str(), sizeof(address.sun_path) - 1);
    ASSERT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
    close(fd);
  }
  DaemonProcess first(dir_, SimConfig().text());
  ASSERT_TRUE(first.wait_ready()) << first.log();
  EXPECT_THAT(first.log(), HasSubstr("after removing a stale socket"));
  struct stat st {};
  ASSERT_EQ(stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0600u) << "server.socket_mode of sim.toml";

  TempDir other;
  const std::string out = other.file("out");
  const std::string err = other.file("err");
  write_file(other.file("c.toml"), SimConfig().text());
  const ExitStatus second =
      run_program(with_root_flag({OMEGAD_BINARY, "--config", other.file("c.toml"), "--socket", path,
                                  "--foreground"}),
                  out, err);
  EXPECT_TRUE(second.exited);
  EXPECT_EQ(second.code, 1);
  EXPECT_THAT(read_file(err), HasSubstr(path + " is live: another process (pid " +
                                        std::to_string(first.pid()) + ") is serving it"));
  EXPECT_TRUE(first.wait_ready(2000)) << "the first daemon is untouched";
}

TEST_F(OwnDaemon, ConfigErrorsNameFileLineKeyAndValue) {
  const std::string bad = dir_.file("bad.toml");
  write_file(bad, "[sampling]\nrate_hz = 5000\n[server]\nmax_clinets = 3\n");
  const std::string out = dir_.file("out");
  const std::string err = dir_.file("err");
  ExitStatus s = run_program({OMEGAD_BINARY, "--check-config", bad}, out, err);
  EXPECT_EQ(s.code, 1);
  const std::string text = read_file(err);
  EXPECT_THAT(text, HasSubstr(bad + ":2:11: sampling.rate_hz: 5000 given (an integer); allowed: an "
                                    "integer 1..1000"));
  EXPECT_THAT(text, HasSubstr(bad + ":4:1: server.max_clinets: unknown key (value 3)"));
  EXPECT_THAT(text, HasSubstr("did you mean \"max_clients\"?"));
  s = run_program(with_root_flag({OMEGAD_BINARY, "--config", bad, "--foreground"}), out, err);
  EXPECT_EQ(s.code, 78) << "EX_CONFIG: a restart would not help";
  EXPECT_THAT(read_file(err), HasSubstr("sampling.rate_hz: 5000 given"));
  for (const char* shipped : {"/config/omegad.toml", "/config/sim.toml", "/config/sim-1khz.toml"}) {
    s = run_program({OMEGAD_BINARY, "--check-config", std::string(OMEGA_SOURCE_DIR) + shipped}, out,
                    err);
    EXPECT_EQ(s.code, 0) << shipped << ": " << read_file(err);
    EXPECT_THAT(read_file(out), HasSubstr(": OK ("));
  }
  // A directory is not a configuration file, and not "all defaults".
  s = run_program({OMEGAD_BINARY, "--check-config", dir_.path().string()}, out, err);
  EXPECT_EQ(s.code, 1);
  EXPECT_THAT(read_file(err), HasSubstr("is a directory, not a configuration file"));
  // A rate the bus cannot carry is refused before anything is touched.
  write_file(
      bad, SimConfig().set("sampling", "rate_hz", 1000).set("output", "max_rate_hz", 1000).text());
  s = run_program({OMEGAD_BINARY, "--check-config", bad}, out, err);
  EXPECT_EQ(s.code, 1);
  EXPECT_THAT(read_file(err), HasSubstr("sampling.rate_hz = 1000 does not fit"));
}

TEST_F(OwnDaemon, StartPwmProgramsTheStrobeTheConfigurationNeedsAndStopPwmStopsIt) {
  // A PWM class laid out as the kernel's, channel 0 already exported.
  const std::filesystem::path pwm = dir_.path() / "pwm";
  std::filesystem::create_directories(pwm / "pwmchip0" / "pwm0");
  for (const char* file : {"pwmchip0/export", "pwmchip0/unexport", "pwmchip0/pwm0/period",
                           "pwmchip0/pwm0/duty_cycle", "pwmchip0/pwm0/enable"}) {
    write_file((pwm / file).string(), "0\n");
  }
  write_file((pwm / "pwmchip0/npwm").string(), "2\n");
  const std::string config = dir_.file("pwm.toml");
  write_file(config, SimConfig("sim-1khz.toml")
                         .set("sensors", "source", "hardware")
                         .set("trigger", "mode", "pwm")
                         .set("trigger", "pwm_sysfs", pwm.string())
                         .text());
  const std::string out = dir_.file("out");
  const std::string err = dir_.file("err");
  ExitStatus s = run_program({OMEGAD_BINARY, "--config", config, "--start-pwm"}, out, err);
  ASSERT_EQ(s.code, 0) << read_file(err);
  // FIFO mode at 1 kHz: 20 sample periods and 0.382 of one, high for 100 us.
  EXPECT_EQ(read_file((pwm / "pwmchip0/pwm0/period").string()), "20382000");
  EXPECT_EQ(read_file((pwm / "pwmchip0/pwm0/duty_cycle").string()), "100000");
  EXPECT_EQ(read_file((pwm / "pwmchip0/pwm0/enable").string()), "1");
  EXPECT_THAT(read_file(out), HasSubstr("running, period 20382000 ns, high 100000 ns"));
  s = run_program({OMEGAD_BINARY, "--config", config, "--stop-pwm"}, out, err);
  ASSERT_EQ(s.code, 0) << read_file(err);
  EXPECT_EQ(read_file((pwm / "pwmchip0/pwm0/enable").string()), "0");
  // Another trigger mode: nothing to do, and nothing touched.
  s = run_program({OMEGAD_BINARY, "--config", std::string(OMEGA_SOURCE_DIR) + "/config/sim.toml",
                   "--start-pwm"},
                  out, err);
  EXPECT_EQ(s.code, 0);
  EXPECT_THAT(read_file(out), HasSubstr("trigger.mode = \"gpio-out\": no PWM to start"));
  // A chip the kernel does not have: the fix in the message.
  write_file(config, SimConfig()
                         .set("sensors", "source", "hardware")
                         .set("trigger", "mode", "pwm")
                         .set("trigger", "pwm_sysfs", (dir_.path() / "none").string())
                         .text());
  s = run_program({OMEGAD_BINARY, "--config", config, "--start-pwm"}, out, err);
  EXPECT_EQ(s.code, 1);
  EXPECT_THAT(read_file(err), HasSubstr("dtoverlay=pwm,pin=18,func=2"));
}

TEST_F(OwnDaemon, OmegactlExplainsAMissingDaemon) {
  const std::string out = dir_.file("out");
  const std::string err = dir_.file("err");
  const std::string missing = dir_.file("nobody.sock");
  const ExitStatus s = run_program({OMEGACTL_BINARY, "--socket", missing, "status"}, out, err);
  EXPECT_EQ(s.code, 1);
  EXPECT_THAT(read_file(err),
              HasSubstr("cannot connect to " + missing +
                        ": no such file; is omegad running? systemctl status omegad"));
}

TEST_F(OwnDaemon, OmegactlNamesAnEverydayMistake) {
  const std::string out = dir_.file("out");
  const std::string err = dir_.file("err");
  const std::string missing = dir_.file("nobody.sock");
  // --socket after the command, as after it in docs/recording.md.
  ExitStatus s = run_program({OMEGACTL_BINARY, "status", "-s", missing}, out, err);
  EXPECT_EQ(s.code, 1);
  EXPECT_THAT(read_file(err), HasSubstr("cannot connect to " + missing + ": no such file"));
  // Its own version, even with no daemon to ask.
  s = run_program({OMEGACTL_BINARY, "version", "--socket", missing}, out, err);
  EXPECT_EQ(s.code, 1);
  EXPECT_THAT(read_file(out), ::testing::StartsWith("omegactl "));
  // A plain file given as the socket is not a socket left over by a daemon.
  const std::string plain = dir_.file("plain.txt");
  write_file(plain, "not a socket\n");
  s = run_program({OMEGACTL_BINARY, "--socket", plain, "get"}, out, err);
  EXPECT_EQ(s.code, 1);
  EXPECT_THAT(read_file(err), HasSubstr(plain + ": it is a file, not a socket; check --socket"));
  // A misspelt command, and a rate below zero.
  s = run_program({OMEGACTL_BINARY, "gett"}, out, err);
  EXPECT_EQ(s.code, 2);
  EXPECT_THAT(read_file(err), HasSubstr("\"gett\" is not a command; did you mean \"get\"?"));
  s = run_program({OMEGACTL_BINARY, "watch", "--rate", "-3", "-s", missing}, out, err);
  EXPECT_NE(s.code, 0);
  EXPECT_THAT(read_file(err), HasSubstr("-3 is not a rate: give messages per second"));
  EXPECT_THAT(read_file(err), ::testing::Not(HasSubstr("e+308")));
}

TEST_F(OwnDaemon, RunSimScriptShowsTheSwingAndCtrlCStopsBoth) {
  // The README's main command, as a terminal's Ctrl-C would stop it: SIGINT
  // to the whole foreground process group.
  const std::string build_dir = std::filesystem::path(OMEGAD_BINARY).parent_path().parent_path();
  const std::string out = dir_.file("run-sim.out");
  std::vector<std::string> environment;
  for (char** e = environ; *e != nullptr; ++e) environment.emplace_back(*e);
  environment.push_back("XDG_RUNTIME_DIR=" + dir_.path().string());
  std::vector<char*> envp;
  for (auto& e : environment) envp.push_back(e.data());
  envp.push_back(nullptr);
  const std::string script = std::string(OMEGA_SOURCE_DIR) + "/packaging/scripts/run-sim.sh";
  std::vector<char*> argv = {const_cast<char*>(script.c_str()),
                             const_cast<char*>(build_dir.c_str()), nullptr};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_addopen(&actions, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&actions, 2, out.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
  posix_spawnattr_t attributes;
  posix_spawnattr_init(&attributes);
  posix_spawnattr_setflags(&attributes, POSIX_SPAWN_SETPGROUP);
  posix_spawnattr_setpgroup(&attributes, 0);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, script.c_str(), &actions, &attributes, argv.data(), envp.data()), 0);
  posix_spawn_file_actions_destroy(&actions);
  posix_spawnattr_destroy(&attributes);

  auto omega_lines = [&] {
    std::istringstream lines(read_file(out));
    int n = 0;
    for (std::string line; std::getline(lines, line);) n += line.rfind("omega ", 0) == 0 ? 1 : 0;
    return n;
  };
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (omega_lines() < 10 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_GE(omega_lines(), 10) << read_file(out);
  bool socket_seen = false;
  for (const auto& entry : std::filesystem::directory_iterator(dir_.path())) {
    socket_seen = socket_seen || entry.path().filename().string().rfind("omegad-sim.", 0) == 0;
  }
  EXPECT_TRUE(socket_seen) << "the socket lives in $XDG_RUNTIME_DIR";

  kill(-pid, SIGINT);
  int raw = 0;
  const auto stop_deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  pid_t reaped = 0;
  while ((reaped = waitpid(pid, &raw, WNOHANG)) == 0 &&
         std::chrono::steady_clock::now() < stop_deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  if (reaped == 0) kill(-pid, SIGKILL);
  ASSERT_EQ(reaped, pid) << "run-sim.sh did not stop on Ctrl-C: " << read_file(out);
  EXPECT_TRUE(WIFEXITED(raw));
  EXPECT_EQ(WEXITSTATUS(raw), 130) << read_file(out);
  for (const auto& entry : std::filesystem::directory_iterator(dir_.path())) {
    EXPECT_NE(entry.path().filename().string().rfind("omegad-sim.", 0), 0u)
        << entry.path() << " left behind";
  }
  EXPECT_NE(kill(-pid, 0), 0) << "nothing of the process group is left running";
  EXPECT_THAT(read_file(build_dir + "/omegad-sim.log"),
              HasSubstr("sensors asleep, socket removed"));
}

}  // namespace
}  // namespace omega::test
