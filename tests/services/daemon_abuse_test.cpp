// omegad against careless and hostile clients: the real daemon on its
// simulated sensors (config/sim.toml, 200 pairs/s, max_clients 64), one
// well-behaved watcher throughout, and around it connection churn, a crowd
// past the maximum, clients that never read, garbage, a 1 MB line, requests
// cut into single bytes and clients that vanish mid-request. The daemon must
// keep its cadence, lose the good watcher nothing, refuse cleanly and leak
// no descriptor. docs/reliability.md has the figures.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <mutex>
#include <nlohmann/json.hpp>
#include <random>
#include <string>
#include <thread>
#include <vector>

#include "daemon_process.hpp"
#include "line_client.hpp"

namespace omega::test {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

constexpr double kPeriodNs = 1e9 / 200.0;  // config/sim.toml

long open_fds(pid_t pid) {
  long n = 0;
  for ([[maybe_unused]] const auto& entry :
       std::filesystem::directory_iterator("/proc/" + std::to_string(pid) + "/fd")) {
    ++n;
  }
  return n;
}

/// The daemon's open descriptors once they stop changing (a client just
/// closed is closed on the daemon's side at its next event), within 2 s.
long settled_fds(pid_t pid, long expected) {
  long n = open_fds(pid);
  for (int i = 0; i < 40 && n != expected; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    n = open_fds(pid);
  }
  return n;
}

/// A watcher of every pair, read on its own thread: what it got, and the
/// tick-to-tick intervals, the sampling thread's period as clients see it.
class GoodWatcher {
 public:
  explicit GoodWatcher(const std::string& socket) : client_(socket) {
    client_.read_json();  // VERSION
    EXPECT_FALSE(client_.request(R"({"cmd":"watch"})", "WATCH").is_null());
    thread_ = std::thread([this] {
      while (!stop_.load()) {
        const json m = client_.read_json(50);
        if (!m.is_object() || m.value("class", "") != "OMEGA") continue;
        const auto seq = m["seq"].get<std::uint64_t>();
        const auto t = m["t_mono_ns"].get<std::int64_t>();
        if (m.contains("dropped")) dropped_ += m["dropped"].get<std::uint64_t>();
        if (last_seq_ != 0 && seq != last_seq_ + 1) gaps_ += seq - last_seq_ - 1;
        if (last_seq_ != 0 && seq == last_seq_ + 1 && marking_.load()) {
          const std::lock_guard lock(mutex_);
          deviation_ns_.push_back(std::abs(static_cast<double>(t - last_t_) - kPeriodNs));
        }
        last_seq_ = seq;
        last_t_ = t;
        ++received_;
      }
    });
  }
  ~GoodWatcher() { stop(); }
  GoodWatcher(const GoodWatcher&) = delete;
  GoodWatcher& operator=(const GoodWatcher&) = delete;

  /// The period deviations seen while `fn` runs: |interval - period|, at
  /// the 90th and 99th percentiles.
  struct Deviation {
    double p90_ns = 1e12;
    double p99_ns = 1e12;
  };
  /// Measured over `fn` and for at least 2 s from its start.
  template <typename Fn>
  Deviation deviation_during(Fn&& fn) {
    {
      const std::lock_guard lock(mutex_);
      deviation_ns_.clear();
    }
    const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(2);
    marking_ = true;
    fn();
    std::this_thread::sleep_until(until);
    marking_ = false;
    std::vector<double> d;
    {
      const std::lock_guard lock(mutex_);
      d = deviation_ns_;
    }
    if (d.empty()) return {};
    std::sort(d.begin(), d.end());
    const auto at = [&d](double q) {
      return d[static_cast<std::size_t>(q * static_cast<double>(d.size() - 1))];
    };
    return {at(0.90), at(0.99)};
  }
  void stop() {
    if (!thread_.joinable()) return;
    stop_ = true;
    thread_.join();
  }
  [[nodiscard]] std::uint64_t received() const { return received_; }
  [[nodiscard]] std::uint64_t gaps() const { return gaps_; }
  [[nodiscard]] std::uint64_t dropped() const { return dropped_; }

 private:
  LineClient client_;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  std::atomic<bool> marking_{false};
  std::uint64_t last_seq_ = 0;
  std::int64_t last_t_ = 0;
  std::uint64_t received_ = 0;
  std::uint64_t gaps_ = 0;
  std::uint64_t dropped_ = 0;
  std::mutex mutex_;
  std::vector<double> deviation_ns_;
};

class AbusedDaemon : public ::testing::Test {
 protected:
  void SetUp() override {
    // The sampling thread as on a Pi: SCHED_FIFO keeps it ahead of the
    // server thread, which these clients keep busy (unprivileged, the daemon
    // runs without it and says so in STATUS.realtime.problems).
    daemon_ = std::make_unique<DaemonProcess>(dir_, SimConfig()
                                                        .set("server", "stall_timeout_s", 1.0)
                                                        .set("server", "queue_kib", 32)
                                                        .set("realtime", "sched_fifo", true)
                                                        .text());
    ASSERT_TRUE(daemon_->wait_ready()) << daemon_->log();
    watcher_ = std::make_unique<GoodWatcher>(daemon_->socket());
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    quiet_ =
        watcher_->deviation_during([] { std::this_thread::sleep_for(std::chrono::seconds(2)); });
    fds_before_ = open_fds(daemon_->pid());
  }
  void TearDown() override {
    watcher_->stop();
    EXPECT_EQ(watcher_->gaps(), 0u) << "the good watcher missed pairs";
    EXPECT_EQ(watcher_->dropped(), 0u) << "the good watcher was dropped messages";
    EXPECT_GT(watcher_->received(), 400u);
    const ExitStatus exit = daemon_->terminate();
    EXPECT_TRUE(exit.exited && exit.code == 0) << daemon_->log();
    if (HasFailure()) std::fprintf(stderr, "omegad log:\n%s\n", daemon_->log().c_str());
  }

  [[nodiscard]] json status() const {
    LineClient c(daemon_->socket());
    c.read_json();
    return c.request(R"({"cmd":"status"})", "STATUS");
  }

  /// Runs one round of abuse (`round` does it and checks what it must, each
  /// time) and holds the cadence under it against the quiet figure measured
  /// just before: the 90th percentile of |interval - period| may grow by at
  /// most 10 % of the period (0.5 ms at 200 Hz). The quiet figure itself is
  /// tens of microseconds of machine noise, so 10 % of it would measure the
  /// machine, not the daemon; and a shared virtual machine stalls now and then
  /// for milliseconds, which moves the 99th percentile with or without
  /// clients (printed, not held). Such a machine also has slow spells of
  /// seconds, as when the suite's other half runs something heavy beside this
  /// test: one can fall on a round of abuse and not on the quiet second before
  /// it. So a round over the bound is run again, up to three rounds, each
  /// against a quiet figure of its own. A daemon whose cadence suffers from
  /// its clients fails every round; a slow spell does not last three.
  /// Returns how many rounds ran, for the tests whose counters add up.
  template <typename Round>
  int expect_cadence_kept(Round&& round) {
    constexpr int kRounds = 3;
    GoodWatcher::Deviation quiet = quiet_;
    for (int n = 1;; ++n) {
      const GoodWatcher::Deviation abused = watcher_->deviation_during(round);
      if (::testing::Test::HasFatalFailure()) return n;
      const bool kept = abused.p90_ns < quiet.p90_ns + 0.1 * kPeriodNs;
      std::printf(
          "[ figure   ] round %d, period deviation p90/p99: quiet %.0f/%.0f us, abused "
          "%.0f/%.0f us%s\n",
          n, quiet.p90_ns / 1e3, quiet.p99_ns / 1e3, abused.p90_ns / 1e3, abused.p99_ns / 1e3,
          kept ? "" : " (over the bound)");
      if (kept || n == kRounds) {
        EXPECT_LT(abused.p90_ns, quiet.p90_ns + 0.1 * kPeriodNs)
            << "the cadence suffered from the clients in all " << n << " rounds";
        return n;
      }
      quiet =
          watcher_->deviation_during([] { std::this_thread::sleep_for(std::chrono::seconds(2)); });
    }
  }

  TempDir dir_;
  std::unique_ptr<DaemonProcess> daemon_;
  std::unique_ptr<GoodWatcher> watcher_;
  GoodWatcher::Deviation quiet_;
  long fds_before_ = 0;
};

TEST_F(AbusedDaemon, AThousandConnectDisconnectCycles) {
  const json before = status();
  const int rounds = expect_cadence_kept([this] {
    for (int i = 0; i < 1000; ++i) {
      LineClient c(daemon_->socket());
      ASSERT_TRUE(c.connected()) << "cycle " << i;
      if (i % 2 == 0) c.read_json();  // half of them wait for the greeting
    }
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const json after = status();
  EXPECT_GE(after["clients"]["accepted"].get<int>() - before["clients"]["accepted"].get<int>(),
            1000 * rounds);
  EXPECT_EQ(after["clients"]["refused"], before["clients"]["refused"]) << "none refused";
  EXPECT_EQ(after["clients"]["connected"], 2) << "the watcher and this status client";
  EXPECT_EQ(settled_fds(daemon_->pid(), fds_before_), fds_before_) << "no descriptor leaked";
}

TEST_F(AbusedDaemon, TwoHundredFiftySixClientsPastTheMaximumAreRefusedCleanly) {
  const int rounds = expect_cadence_kept([this] {
    std::vector<std::unique_ptr<LineClient>> crowd;
    std::size_t accepted = 0;
    std::size_t refused = 0;
    for (int i = 0; i < 256; ++i) {
      crowd.push_back(std::make_unique<LineClient>(daemon_->socket()));
      ASSERT_TRUE(crowd.back()->connected()) << i;
      const json first = crowd.back()->read_json(2000);
      if (first.value("class", "") == "VERSION") {
        ++accepted;
      } else {
        ASSERT_EQ(first.value("class", ""), "ERROR") << first.dump();
        EXPECT_THAT(first.value("message", ""), HasSubstr("server.max_clients = 64"));
        EXPECT_TRUE(crowd.back()->closed_by_peer(2000)) << "a refused client is closed";
        ++refused;
      }
    }
    EXPECT_EQ(accepted, 63u) << "64 with the watcher";
    EXPECT_EQ(refused, 256u - 63u);
    crowd.clear();
    // The daemon sees them gone at its next event; the next round needs room.
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
  });
  const json after = status();  // there is room again
  EXPECT_GE(after["clients"]["refused"].get<int>(), 193 * rounds);
  EXPECT_EQ(after["clients"]["connected"], 2);
  EXPECT_EQ(settled_fds(daemon_->pid(), fds_before_), fds_before_);
}

TEST_F(AbusedDaemon, WatchersThatNeverReadAreDroppedAndCostTheOthersNothing) {
  const int rounds = expect_cadence_kept([this] {
    std::vector<std::unique_ptr<LineClient>> stalled;
    for (int i = 0; i < 16; ++i) {
      stalled.push_back(std::make_unique<LineClient>(daemon_->socket()));
      const int small = 4096;
      setsockopt(stalled.back()->fd(), SOL_SOCKET, SO_RCVBUF, &small, sizeof small);
      stalled.back()->send("{\"cmd\":\"watch\",\"raw\":true}\n");
    }
    // Their queues fill (32 KiB) and stay full past stall_timeout_s (1 s).
    std::this_thread::sleep_for(std::chrono::seconds(3));
    for (auto& c : stalled) EXPECT_TRUE(c->closed_by_peer(3000));
  });
  const json after = status();
  EXPECT_EQ(after["clients"]["dropped_stalled"], 16 * rounds);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  EXPECT_EQ(settled_fds(daemon_->pid(), fds_before_), fds_before_);
}

TEST_F(AbusedDaemon, GarbageHugeLinesSplitRequestsAndVanishingClients) {
  expect_cadence_kept([this] {
    // Binary garbage, NUL bytes included: an ERROR per line, still connected.
    {
      LineClient c(daemon_->socket());
      c.read_json();
      std::mt19937 random(7);
      std::string garbage(2000, '\0');
      for (char& ch : garbage) ch = static_cast<char>(random() & 0xFF);
      std::replace(garbage.begin(), garbage.end(), '\n', ' ');
      ASSERT_TRUE(c.send(garbage + "\n"));
      EXPECT_EQ(c.read_json().value("class", ""), "ERROR");
      EXPECT_EQ(c.request(R"({"cmd":"version"})", "VERSION").value("proto", 0), 1)
          << "the connection stays usable";
    }
    // A 1 MB line: refused once, the rest of it discarded, then served again.
    {
      LineClient c(daemon_->socket());
      c.read_json();
      const std::string huge(1 << 20, 'x');
      ASSERT_TRUE(c.send(huge + "\n"));
      const json error = c.read_json(5000);
      EXPECT_EQ(error.value("class", ""), "ERROR");
      EXPECT_THAT(error.value("message", ""), HasSubstr("longer than 4096 bytes"));
      EXPECT_EQ(c.request(R"({"cmd":"version"})", "VERSION").value("proto", 0), 1);
    }
    // One request, one byte per write.
    {
      LineClient c(daemon_->socket());
      c.read_json();
      for (const char ch : std::string(R"({"cmd":"status"})"
                                       "\n")) {
        ASSERT_TRUE(c.send(std::string(1, ch)));
        std::this_thread::sleep_for(std::chrono::milliseconds(2));
      }
      EXPECT_EQ(c.read_json(2000).value("class", ""), "STATUS");
    }
    // Half a request, then gone; and a request, then half-closed.
    for (int i = 0; i < 50; ++i) {
      LineClient c(daemon_->socket());
      c.send(R"({"cmd":"wat)");
    }
    {
      LineClient c(daemon_->socket());
      c.read_json();
      c.send(R"({"cmd":"status"})"
             "\n");
      shutdown(c.fd(), SHUT_WR);
      EXPECT_EQ(c.read_json(2000).value("class", ""), "STATUS") << "answered, then closed";
      EXPECT_TRUE(c.closed_by_peer(2000));
    }
  });
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const json after = status();
  EXPECT_GE(after["clients"]["bad_requests"].get<int>(), 2);
  EXPECT_EQ(after["clients"]["connected"], 2);
  EXPECT_EQ(settled_fds(daemon_->pid(), fds_before_), fds_before_);
}

}  // namespace
}  // namespace omega::test
