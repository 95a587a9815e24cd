// omegad's life with its service manager, without systemd: the sd_notify
// sequence on a datagram socket the test binds itself, the watchdog going
// quiet while the sampler makes no progress, and SIGHUP reloading the
// calibration without dropping clients.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include "daemon_process.hpp"
#include "line_client.hpp"
#include "omega/calibration_record.hpp"

namespace omega::test {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;
using Clock = std::chrono::steady_clock;

/// What the daemon sends to NOTIFY_SOCKET, with arrival times.
class NotifyListener {
 public:
  explicit NotifyListener(const std::string& path) : path_(path) {
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un address{};
    address.sun_family = AF_UNIX;
    std::strncpy(address.sun_path, path.c_str(), sizeof(address.sun_path) - 1);
    if (bind(fd_, reinterpret_cast<sockaddr*>(&address), sizeof address) != 0) {
      throw std::runtime_error("bind notify socket");
    }
  }
  ~NotifyListener() { close(fd_); }

  struct Message {
    Clock::time_point at;
    std::string text;
  };

  /// The next datagram, or nullopt after timeout_ms.
  std::optional<Message> next(int timeout_ms) {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, timeout_ms) <= 0) return std::nullopt;
    char buffer[4096];
    const ssize_t n = recv(fd_, buffer, sizeof buffer, 0);
    if (n <= 0) return std::nullopt;
    return Message{Clock::now(), std::string(buffer, static_cast<std::size_t>(n))};
  }

  /// Messages over the next duration_ms.
  std::vector<Message> gather(int duration_ms) {
    std::vector<Message> out;
    const auto end = Clock::now() + std::chrono::milliseconds(duration_ms);
    while (Clock::now() < end) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(end - Clock::now());
      if (auto m = next(static_cast<int>(std::max<long>(1, left.count())))) out.push_back(*m);
    }
    return out;
  }

  [[nodiscard]] const std::string& path() const { return path_; }

 private:
  std::string path_;
  int fd_ = -1;
};

bool has(const std::string& text, const std::string& field) {
  return text.find(field) != std::string::npos;
}

TEST(Notify, ReadyOnlyAfterTheFirstEstimateThenStatusAndWatchdog) {
  TempDir dir;
  NotifyListener notify(dir.file("notify.sock"));
  DaemonProcess daemon(dir, SimConfig().text(),
                       {{"NOTIFY_SOCKET", notify.path()}, {"WATCHDOG_USEC", "400000"}});
  std::optional<NotifyListener::Message> ready;
  for (auto m = notify.next(30000); m; m = notify.next(30000)) {
    if (has(m->text, "READY=1")) {
      ready = m;
      break;
    }
  }
  ASSERT_TRUE(ready.has_value()) << daemon.log();
  // READY means an estimate exists: a get right now must return one.
  LineClient client(daemon.socket());
  const json omega = client.request(R"({"cmd":"get"})", "OMEGA", 3000);
  EXPECT_EQ(omega.value("class", ""), "OMEGA") << "READY=1 came before the first estimate";
  EXPECT_THAT(ready->text, HasSubstr("STATUS="));

  // Over 2.5 s: WATCHDOG=1 about every 100 ms (a quarter of 400 ms), STATUS= once a second.
  const auto messages = notify.gather(2500);
  int watchdogs = 0;
  int statuses = 0;
  double longest_gap_s = 0.0;
  std::optional<Clock::time_point> last;
  for (const auto& m : messages) {
    if (has(m.text, "WATCHDOG=1")) {
      ++watchdogs;
      if (last)
        longest_gap_s =
            std::max(longest_gap_s, std::chrono::duration<double>(m.at - *last).count());
      last = m.at;
    }
    if (has(m.text, "STATUS=")) {
      ++statuses;
      EXPECT_THAT(m.text, HasSubstr(" pairs/s, "));
      EXPECT_THAT(m.text, HasSubstr(" clients, "));
    }
  }
  EXPECT_GE(watchdogs, 15) << "about 25 expected";
  EXPECT_LT(longest_gap_s, 0.4) << "never as long as the watchdog timeout";
  EXPECT_GE(statuses, 2);

  daemon.signal(SIGTERM);
  bool stopping = false;
  for (auto m = notify.next(5000); m; m = notify.next(2000)) {
    if (has(m->text, "STOPPING=1")) {
      stopping = true;
      break;
    }
  }
  EXPECT_TRUE(stopping);
  EXPECT_EQ(daemon.wait_exit(10000).code, 0) << daemon.log();
}

TEST(Notify, WatchdogStopsWhileTheSamplerMakesNoProgress) {
  TempDir dir;
  NotifyListener notify(dir.file("notify.sock"));
  // The simulated trigger stops ticking 2 s after start, for 1.5 s.
  const std::string config = SimConfig()
                                 .set("simulation", "stall_trigger_at_s", 2.0)
                                 .set("simulation", "stall_trigger_for_s", 1.5)
                                 .text();
  DaemonProcess daemon(dir, config,
                       {{"NOTIFY_SOCKET", notify.path()}, {"WATCHDOG_USEC", "400000"}});
  bool ready = false;
  for (auto m = notify.next(30000); m && !ready; m = notify.next(30000))
    ready = has(m->text, "READY=1");
  ASSERT_TRUE(ready) << daemon.log();
  std::vector<Clock::time_point> pings;
  for (const auto& m : notify.gather(4500)) {
    if (has(m.text, "WATCHDOG=1")) pings.push_back(m.at);
  }
  ASSERT_GE(pings.size(), 4u);
  double longest_gap_s = 0.0;
  std::size_t after_gap = 0;
  for (std::size_t i = 1; i < pings.size(); ++i) {
    const double gap = std::chrono::duration<double>(pings[i] - pings[i - 1]).count();
    if (gap > longest_gap_s) {
      longest_gap_s = gap;
      after_gap = pings.size() - i;
    }
  }
  EXPECT_GT(longest_gap_s, 1.0) << "no WATCHDOG=1 while no pair came (a 1.5 s stall)";
  EXPECT_LT(longest_gap_s, 2.0);
  EXPECT_GE(after_gap, 3u) << "pings resume when pairs do";
  LineClient client(daemon.socket());
  const json status = client.request(R"({"cmd":"status"})", "STATUS");
  EXPECT_GT(status["acquisition"]["timeouts"].get<int>(), 0);
  EXPECT_GT(status["acquisition"]["missed_ticks"].get<int>(), 200) << "1.5 s of 200 Hz ticks lost";
  EXPECT_THAT(daemon.log(), HasSubstr("no pair for"));
  EXPECT_EQ(daemon.terminate().code, 0) << daemon.log();
}

TEST(SocketActivation, ServesTheSocketSystemdPassesAndLeavesItInPlace) {
  // What systemd does for omegad.socket: bind and listen, then start the
  // service with the socket as fd 3, LISTEN_FDS=1 and LISTEN_PID = its pid.
  TempDir dir;
  const std::string path = dir.file("activated.sock");
  const int listener = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  sockaddr_un address{};
  address.sun_family = AF_UNIX;
  std::strncpy(address.sun_path, path.c_str(), sizeof(address.sun_path) - 1);
  ASSERT_EQ(bind(listener, reinterpret_cast<sockaddr*>(&address), sizeof address), 0);
  ASSERT_EQ(listen(listener, 16), 0);
  const std::string config = dir.file("omegad.toml");
  write_file(config, SimConfig().set("server", "socket", dir.file("not-used.sock")).text());
  const std::string log = dir.file("omegad.log");
  // sh -c: $$ is the pid that exec keeps, so LISTEN_PID names omegad itself.
  const std::string command = "LISTEN_FDS=1 LISTEN_PID=$$ exec " + std::string(OMEGAD_BINARY) +
                              " --config " + config + " --foreground" +
                              (geteuid() == 0 ? " --allow-root" : "");
  std::vector<char*> argv = {const_cast<char*>("/bin/sh"), const_cast<char*>("-c"),
                             const_cast<char*>(command.c_str()), nullptr};
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  posix_spawn_file_actions_adddup2(&actions, listener, 3);
  posix_spawn_file_actions_addopen(&actions, 1, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&actions, 1, 2);
  pid_t pid = 0;
  ASSERT_EQ(posix_spawn(&pid, "/bin/sh", &actions, nullptr, argv.data(), environ), 0);
  posix_spawn_file_actions_destroy(&actions);
  close(listener);

  LineClient client;
  json omega;
  for (int i = 0; i < 300 && omega.is_null(); ++i) {
    if (client.connect(path)) omega = client.request(R"({"cmd":"get"})", "OMEGA", 1000);
    if (omega.is_null()) std::this_thread::sleep_for(std::chrono::milliseconds(100));
  }
  EXPECT_EQ(omega.value("class", ""), "OMEGA") << read_file(log);
  EXPECT_THAT(read_file(log), HasSubstr("listening on " + path + " (passed by systemd)"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("not-used.sock")));
  client.close();
  kill(pid, SIGTERM);
  int raw = 0;
  ASSERT_EQ(waitpid(pid, &raw, 0), pid);
  EXPECT_TRUE(WIFEXITED(raw) && WEXITSTATUS(raw) == 0) << read_file(log);
  EXPECT_TRUE(std::filesystem::exists(path)) << "the socket is systemd's: omegad leaves it";
}

TEST(Reload, SighupReloadsTheCalibrationWithoutDroppingClients) {
  TempDir dir;
  const std::string file = dir.file("calibration.toml");
  write_file(file, calibration_text(0.0, "rig A"));
  DaemonProcess daemon(dir, SimConfig().set("calibration", "file", file).text());
  ASSERT_TRUE(daemon.wait_ready()) << daemon.log();
  LineClient control(daemon.socket());
  control.read_json();
  const json first = control.request(R"({"cmd":"status"})", "STATUS")["calibration"];
  EXPECT_EQ(first["applied"], true);
  EXPECT_EQ(first["method"], "relative");
  EXPECT_EQ(first["created_utc"], "2024-05-01T12:00:00Z");
  EXPECT_EQ(first["identity"], "rig A");
  LineClient watcher(daemon.socket());
  watcher.send("{\"cmd\":\"watch\",\"rate_hz\":20}\n");
  const json omega = watcher.read_class("OMEGA");
  EXPECT_THAT(omega["flags"].get<std::vector<std::string>>(), ::testing::Contains("calibrated"));

  write_file(file, calibration_text(0.002, "rig A, recalibrated"));
  daemon.signal(SIGHUP);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const json second = control.request(R"({"cmd":"status"})", "STATUS")["calibration"];
  EXPECT_EQ(second["identity"], "rig A, recalibrated");
  EXPECT_NE(second["digest"], first["digest"]);
  EXPECT_EQ(second["last_reload"]["ok"], true);

  // A broken file keeps the calibration in effect and says why.
  write_file(file, "format_version = 1\nmethod = \"relative\"\ncreated_utc = yesterday\n");
  daemon.signal(SIGHUP);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const json third = control.request(R"({"cmd":"status"})", "STATUS")["calibration"];
  EXPECT_EQ(third["digest"], second["digest"]) << "the previous calibration stays";
  EXPECT_EQ(third["last_reload"]["ok"], false);
  EXPECT_THAT(third["last_reload"]["message"].get<std::string>(), HasSubstr(file + ":3"));
  EXPECT_THAT(third["last_reload"]["message"].get<std::string>(),
              HasSubstr("keeping the previous calibration"));
  EXPECT_THAT(daemon.log(), HasSubstr("SIGHUP: " + file + ":3"));
  // A file cut short, as a full disk or a copy interrupted leaves it.
  const std::string whole = calibration_text(0.004, "rig A, cut short");
  write_file(file, whole.substr(0, whole.size() / 2));
  daemon.signal(SIGHUP);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const json truncated = control.request(R"({"cmd":"status"})", "STATUS")["calibration"];
  EXPECT_EQ(truncated["digest"], second["digest"]) << "the previous calibration stays";
  EXPECT_EQ(truncated["last_reload"]["ok"], false);
  EXPECT_THAT(truncated["last_reload"]["message"].get<std::string>(), HasSubstr(file));
  // A missing file too.
  std::filesystem::remove(file);
  daemon.signal(SIGHUP);
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  const json fourth = control.request(R"({"cmd":"status"})", "STATUS")["calibration"];
  EXPECT_EQ(fourth["digest"], second["digest"]);
  EXPECT_THAT(fourth["last_reload"]["message"].get<std::string>(), HasSubstr("No such file"));

  // The watcher was never dropped: it is still being served, calibrated.
  int received = 0;
  for (int i = 0; i < 10; ++i) {
    const json m = watcher.read_class("OMEGA");
    ASSERT_FALSE(m.is_null()) << "the watcher must still be served";
    EXPECT_THAT(m["flags"].get<std::vector<std::string>>(), ::testing::Contains("calibrated"));
    ++received;
  }
  EXPECT_EQ(received, 10);
  EXPECT_EQ(control.request(R"({"cmd":"status"})", "STATUS")["clients"]["connected"], 2);
  EXPECT_EQ(daemon.terminate().code, 0) << daemon.log();
}

TEST(Reload, AReloadRequestLoadsTheFileAndAnswersWithTheResult) {
  TempDir dir;
  const std::string file = dir.file("calibration.toml");
  write_file(file, calibration_text(0.0, "rig A"));
  DaemonProcess daemon(dir, SimConfig().set("calibration", "file", file).text());
  ASSERT_TRUE(daemon.wait_ready()) << daemon.log();
  LineClient control(daemon.socket());
  control.read_json();

  write_file(file, calibration_text(0.002, "rig A, recalibrated"));
  const json taken = control.request(R"({"cmd":"reload"})", "RELOAD");
  EXPECT_EQ(taken["ok"], true) << taken.dump();
  EXPECT_THAT(taken["message"].get<std::string>(), HasSubstr("loaded " + file));
  EXPECT_EQ(control.request(R"({"cmd":"status"})", "STATUS")["calibration"]["identity"],
            "rig A, recalibrated");
  EXPECT_THAT(daemon.log(), HasSubstr("asked for a reload"));

  // A second at once is refused: a client in a loop cannot keep omegad reading.
  const json again = control.request(R"({"cmd":"reload"})", "ERROR");
  EXPECT_THAT(again["message"].get<std::string>(), HasSubstr("at most one reload per second"));

  // omegactl reload, on a broken file: the old calibration stays, and it says so.
  std::this_thread::sleep_for(std::chrono::milliseconds(1100));
  write_file(file, "format_version = 1\nmethod = \"relative\"\ncreated_utc = yesterday\n");
  const std::string out = dir.file("ctl.out");
  const std::string err = dir.file("ctl.err");
  const ExitStatus s =
      run_program({OMEGACTL_BINARY, "reload", "--socket", daemon.socket()}, out, err);
  EXPECT_EQ(s.code, 1);
  EXPECT_THAT(read_file(err), HasSubstr("omegad did not reload: " + file + ":3"));
  EXPECT_THAT(read_file(err), HasSubstr("keeping the previous calibration"));
  EXPECT_EQ(control.request(R"({"cmd":"status"})", "STATUS")["calibration"]["identity"],
            "rig A, recalibrated");
  EXPECT_EQ(daemon.terminate().code, 0) << daemon.log();
}

TEST(Reload, CalibrationForAnotherRigIsRefusedAtStartup) {
  TempDir dir;
  const std::string file = dir.file("calibration.toml");
  CalibrationRecord record;
  record.method = CalibrationMethod::kRelative;
  record.created_utc = std::chrono::sys_days{std::chrono::year{2024} / 5 / 1};
  record.configuration.baseline_m = Vec3(0.833, 0.0, 0.0);  // D2, not the configured D1
  write_file(file, write_calibration_toml(record));
  DaemonProcess daemon(dir, SimConfig().set("calibration", "file", file).text());
  const ExitStatus status = daemon.wait_exit(20000);
  EXPECT_TRUE(status.exited);
  EXPECT_EQ(status.code, 78) << "EX_CONFIG: restarting would refuse it again";
  EXPECT_THAT(daemon.log(), HasSubstr(file + ": taken with another configuration"));
  EXPECT_THAT(daemon.log(), HasSubstr("0.833"));
}

}  // namespace
}  // namespace omega::test
