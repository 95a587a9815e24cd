// The real omegad in a temporary directory: a configuration written from the
// shipped config/sim.toml with per-test overrides, the binary started with
// posix_spawn, its socket awaited, its log captured, and SIGTERM at the end.
#pragma once

#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <toml++/toml.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <map>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "line_client.hpp"
#include "omega/calibration_record.hpp"

extern char** environ;

namespace omega::test {

/// The first sanitizer report in a log, or "" if there is none.
inline std::string sanitizer_report(const std::string& log) {
  constexpr std::array<std::string_view, 4> kMarkers = {
      "WARNING: ThreadSanitizer", "ERROR: AddressSanitizer", "ERROR: LeakSanitizer",
      "runtime error:"};  // UndefinedBehaviorSanitizer
  std::size_t first = std::string::npos;
  for (const std::string_view marker : kMarkers) first = std::min(first, log.find(marker));
  return first == std::string::npos ? std::string() : log.substr(first, 4000);
}

/// A fresh directory under the system's temporary directory, removed at the end.
class TempDir {
 public:
  TempDir() {
    std::string pattern = (std::filesystem::temp_directory_path() / "omegad-test-XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    path_ = pattern;
  }
  ~TempDir() {
    std::error_code ignored;
    std::filesystem::remove_all(path_, ignored);
  }
  TempDir(const TempDir&) = delete;
  TempDir& operator=(const TempDir&) = delete;
  [[nodiscard]] const std::filesystem::path& path() const { return path_; }
  [[nodiscard]] std::string file(const std::string& name) const { return (path_ / name).string(); }

 private:
  std::filesystem::path path_;
};

inline void write_file(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out << text;
}

inline std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

/// config/sim.toml with "table.key" overrides, as TOML text.
class SimConfig {
 public:
  /// One of the shipped configurations in config/.
  explicit SimConfig(const std::string& file = "sim.toml")
      : root_(toml::parse_file(std::string(OMEGA_SOURCE_DIR) + "/config/" + file)) {}

  template <typename T>
  SimConfig& set(const std::string& table, const std::string& key, T value) {
    if (!root_.contains(table)) root_.insert(table, toml::table{});
    root_[table].as_table()->insert_or_assign(key, value);
    return *this;
  }

  [[nodiscard]] std::string text() const {
    std::ostringstream out;
    out << root_;
    return out.str();
  }

 private:
  toml::table root_;
};

struct ExitStatus {
  bool exited = false;
  int code = -1;
  int signal = 0;
};

/// "--allow-root" when the tests run as root (as on CI machines), else nothing:
/// omegad refuses root without it.
inline std::vector<std::string> with_root_flag(std::vector<std::string> argv) {
  if (geteuid() == 0) argv.emplace_back("--allow-root");
  return argv;
}

/// Runs a program to completion, capturing stdout and stderr into files (one
/// file, in order, when the paths are equal), with stdin from `stdin_path`
/// when one is given.
inline ExitStatus run_program(const std::vector<std::string>& argv, const std::string& out_path,
                              const std::string& err_path, int timeout_ms = 20000,
                              const std::string& stdin_path = "") {
  posix_spawn_file_actions_t actions;
  posix_spawn_file_actions_init(&actions);
  if (!stdin_path.empty()) {
    posix_spawn_file_actions_addopen(&actions, 0, stdin_path.c_str(), O_RDONLY, 0);
  }
  posix_spawn_file_actions_addopen(&actions, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                   0644);
  if (err_path == out_path) {
    posix_spawn_file_actions_adddup2(&actions, 1, 2);
  } else {
    posix_spawn_file_actions_addopen(&actions, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC,
                                     0644);
  }
  std::vector<char*> args;
  for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
  args.push_back(nullptr);
  pid_t pid = 0;
  ExitStatus status;
  const int spawned = posix_spawn(&pid, args[0], &actions, nullptr, args.data(), environ);
  posix_spawn_file_actions_destroy(&actions);
  if (spawned != 0) return status;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
  int raw = 0;
  while (waitpid(pid, &raw, WNOHANG) == 0) {
    if (std::chrono::steady_clock::now() > deadline) {
      kill(pid, SIGKILL);
      waitpid(pid, &raw, 0);
      return status;
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  status.exited = WIFEXITED(raw);
  status.code = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
  status.signal = WIFSIGNALED(raw) ? WTERMSIG(raw) : 0;
  return status;
}

/// A relative calibration record for config/sim.toml's rig (4g, 500 deg/s,
/// d = 0.533 m), sensor 2's accelerometer offset by `accel_offset` m/s^2 in X:
/// a valid file whose digest changes with the offset.
inline std::string calibration_text(double accel_offset, const std::string& identity) {
  CalibrationRecord record;
  record.method = CalibrationMethod::kRelative;
  record.created_utc =
      std::chrono::sys_days{std::chrono::year{2024} / 5 / 1} + std::chrono::hours{12};
  record.configuration.identity = identity;
  record.configuration.accel_range = AccelRange::k4g;
  record.configuration.gyro_range = GyroRange::k500dps;
  record.configuration.baseline_m = Vec3(0.533, 0.0, 0.0);
  record.set.accel[1].offset = Vec3(accel_offset, 0.0, 0.0);
  return write_calibration_toml(record);
}

class DaemonProcess {
 public:
  /// Starts omegad on `config_text` in `dir`, with extra environment entries.
  DaemonProcess(const TempDir& dir, const std::string& config_text,
                const std::map<std::string, std::string>& env = {})
      : socket_(dir.file("omegad.sock")), log_(dir.file("omegad.log")) {
    const std::string config = dir.file("omegad.toml");
    write_file(config, config_text);
    std::vector<std::string> environment;
    for (char** e = environ; *e != nullptr; ++e) {
      const std::string entry(*e);
      const std::string name = entry.substr(0, entry.find('='));
      if (env.count(name) == 0 && name != "NOTIFY_SOCKET" && name != "WATCHDOG_USEC" &&
          name != "LISTEN_FDS" && name != "JOURNAL_STREAM") {
        environment.push_back(entry);
      }
    }
    for (const auto& [name, value] : env) environment.push_back(name + "=" + value);
    std::vector<char*> envp;
    for (auto& e : environment) envp.push_back(e.data());
    envp.push_back(nullptr);
    std::vector<std::string> argv = {OMEGAD_BINARY, "--config", config,
                                     "--socket",    socket_,    "--foreground"};
    if (geteuid() == 0) argv.push_back("--allow-root");  // CI machines run tests as root
    std::vector<char*> args;
    for (const auto& a : argv) args.push_back(const_cast<char*>(a.c_str()));
    args.push_back(nullptr);
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_addopen(&actions, 1, log_.c_str(), O_WRONLY | O_CREAT | O_APPEND,
                                     0644);
    posix_spawn_file_actions_addopen(&actions, 2, log_.c_str(), O_WRONLY | O_CREAT | O_APPEND,
                                     0644);
    if (posix_spawn(&pid_, OMEGAD_BINARY, &actions, nullptr, args.data(), envp.data()) != 0)
      pid_ = -1;
    posix_spawn_file_actions_destroy(&actions);
  }

  ~DaemonProcess() {
    if (pid_ > 0 && !reaped_) {
      kill(pid_, SIGKILL);
      waitpid(pid_, nullptr, 0);
    }
    // In a sanitizer build a report in the daemon would not fail the test on
    // its own: ThreadSanitizer carries on after one, and a daemon ended here
    // by SIGKILL leaves no exit code to look at. Its log tells.
    if (pid_ > 0) {
      if (const std::string report = sanitizer_report(log()); !report.empty()) {
        ADD_FAILURE() << "a sanitizer reported in omegad (log " << log_ << "):\n" << report;
      }
    }
  }
  DaemonProcess(const DaemonProcess&) = delete;
  DaemonProcess& operator=(const DaemonProcess&) = delete;

  [[nodiscard]] pid_t pid() const { return pid_; }
  [[nodiscard]] const std::string& socket() const { return socket_; }
  [[nodiscard]] std::string log() const { return read_file(log_); }

  /// Waits until the socket answers with an estimate (`get` returns OMEGA).
  bool wait_ready(int timeout_ms = 30000) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (std::chrono::steady_clock::now() < deadline) {
      if (exited()) return false;
      LineClient client;
      if (client.connect(socket_)) {
        const auto reply = client.request(R"({"cmd":"get"})", "OMEGA", 1000);
        if (!reply.is_null()) return true;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
    }
    return false;
  }

  /// True once the process has exited (reaps it).
  bool exited() {
    if (reaped_) return true;
    int raw = 0;
    if (waitpid(pid_, &raw, WNOHANG) == pid_) {
      reaped_ = true;
      status_.exited = WIFEXITED(raw);
      status_.code = WIFEXITED(raw) ? WEXITSTATUS(raw) : -1;
      status_.signal = WIFSIGNALED(raw) ? WTERMSIG(raw) : 0;
    }
    return reaped_;
  }

  void signal(int sig) const { kill(pid_, sig); }

  /// Sends SIGTERM and waits for the exit.
  ExitStatus terminate(int timeout_ms = 10000) {
    if (!exited()) signal(SIGTERM);
    return wait_exit(timeout_ms);
  }

  ExitStatus wait_exit(int timeout_ms) {
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (!exited() && std::chrono::steady_clock::now() < deadline) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    return status_;
  }

 private:
  pid_t pid_ = -1;
  std::string socket_;
  std::string log_;
  bool reaped_ = false;
  ExitStatus status_;
};

}  // namespace omega::test
