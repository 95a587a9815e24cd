// omegactl: ask omegad for its status, the latest omega, or watch it live.
#include <fmt/format.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <deque>
#include <initializer_list>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "omega/names.hpp"
#include "omega/types.hpp"
#include "omegactl/calibrate.hpp"
#include "omegactl/connection.hpp"
#include "omegactl/plot.hpp"
#include "omegactl/record.hpp"
#include "omegactl/replay.hpp"
#include "omegactl/simulate.hpp"
#include "omegactl/view.hpp"

#ifndef OMEGA_RELEASE
#define OMEGA_RELEASE "unknown"
#endif

namespace {

namespace protocol = omega::protocol;
using omega::kRadToDeg;
using omega::ctl::Connection;
using omega::ctl::kReplyTimeoutMs;

volatile std::sig_atomic_t g_stop = 0;

void on_stop_signal(int) {
  g_stop = 1;
}

/// The next message of type T; with echo_raw its line is printed as it came.
template <typename T>
T next_reply(Connection& connection, bool echo_raw = false) {
  std::string line;
  T message = omega::ctl::await<T>(connection, kReplyTimeoutMs, &g_stop, &line);
  if (echo_raw) std::printf("%s\n", line.c_str());
  return message;
}

int command_status(const std::string& socket, bool raw) {
  Connection connection(socket);
  next_reply<protocol::Version>(connection);
  connection.send_line(R"({"cmd":"status"})");
  const protocol::Status status = next_reply<protocol::Status>(connection, raw);
  if (!raw) std::fputs(omega::ctl::format_status(status).c_str(), stdout);
  return 0;
}

int command_get(const std::string& socket, bool raw) {
  Connection connection(socket);
  next_reply<protocol::Version>(connection);
  connection.send_line(R"({"cmd":"get"})");
  const protocol::Omega omega = next_reply<protocol::Omega>(connection, raw);
  if (!raw) std::printf("%s\n", omega::ctl::format_omega(omega).c_str());
  return 0;
}

int command_version(const std::string& socket) {
  // Our own version first: it is what a bug report needs even with no daemon.
  std::printf("omegactl %s\n", OMEGA_RELEASE);
  std::fflush(stdout);
  Connection connection(socket);
  const protocol::Version version = next_reply<protocol::Version>(connection);
  std::printf("omegad %s (protocol %d) on %s\n", version.release.c_str(), version.proto,
              socket.c_str());
  return 0;
}

/// A first word that is no command ("omegactl gett"): say so and what it
/// was likely meant to be, where CLI11 would say only that one is required.
std::optional<std::string> unknown_command(const CLI::App& app, int argc, char** argv) {
  for (int i = 1; i < argc; ++i) {
    const std::string_view word = argv[i];
    if (word == "-s" || word == "--socket") {
      ++i;  // its value
      continue;
    }
    if (word.starts_with("-")) continue;
    std::vector<std::string_view> names;
    for (const CLI::App* command : app.get_subcommands({})) {
      if (command->get_name() == word) return std::nullopt;
      names.push_back(command->get_name());
    }
    std::string message = fmt::format("\"{}\" is not a command", word);
    if (const std::string_view closest = omega::closest_name(word, names); !closest.empty()) {
      message += fmt::format("; did you mean \"{}\"?", closest);
    }
    return message +
           fmt::format("\ncommands: {} (omegactl --help tells more)", fmt::join(names, ", "));
  }
  return std::nullopt;
}

/// A rate in messages per second: positive and finite, said plainly (CLI11's
/// PositiveNumber prints the range up to the largest double).
const CLI::Validator kMessageRate(
    [](const std::string& text) -> std::string {
      try {
        std::size_t used = 0;
        const double value = std::stod(text, &used);
        if (used == text.size() && value > 0.0 && std::isfinite(value)) return {};
      } catch (const std::exception&) {
      }
      return fmt::format("{} is not a rate: give messages per second, a number above 0 (e.g. 10)",
                         text);
    },
    "MSG/S");

int command_reload(const std::string& socket) {
  const protocol::Reload result = omega::ctl::request_reload(socket);
  if (result.ok) {
    std::printf("omegad reloaded: %s\n", result.message.c_str());
    return 0;
  }
  std::fprintf(stderr, "omegactl: omegad did not reload: %s\n", result.message.c_str());
  return 1;
}

struct WatchOptions {
  double rate_hz = 0.0;  ///< 0: every pair
  bool raw = false;
  bool json = false;
  long long count = 0;       ///< 0: until interrupted
  double range_degps = 0.0;  ///< 0: follow the largest |omega| seen
};

int command_watch(const std::string& socket, const WatchOptions& options) {
  Connection connection(socket);
  next_reply<protocol::Version>(connection);
  connection.send_line(protocol::watch_request(
      options.rate_hz > 0.0 ? std::optional(options.rate_hz) : std::nullopt, options.raw));

  const bool live = !options.json && isatty(STDOUT_FILENO) != 0;
  std::deque<std::chrono::steady_clock::time_point> arrivals;
  double pair_rate = 0.0;
  double range = options.range_degps;
  long long received = 0;
  std::string last_fault;
  auto last_status = std::chrono::steady_clock::now();
  while (g_stop == 0 && (options.count == 0 || received < options.count)) {
    const auto now = std::chrono::steady_clock::now();
    if (live && now - last_status > std::chrono::seconds(1)) {
      connection.send_line(R"({"cmd":"status"})");
      last_status = now;
    }
    const std::optional<omega::ctl::Reply> reply = omega::ctl::read_message(connection, 200);
    if (!reply) continue;
    if (options.json) {
      std::printf("%s\n", reply->line.c_str());
      std::fflush(stdout);
    }
    if (const auto* error = std::get_if<protocol::Error>(&reply->message)) {
      // The daemon refused the watch (a rate above output.max_rate_hz, say)
      // or the status poll: nothing more will come that this command can use.
      std::fprintf(stderr, "%somegad: %s\n", live ? "\n\n" : "", error->message.c_str());
      return 1;
    }
    if (const auto* status = std::get_if<protocol::Status>(&reply->message)) {
      pair_rate = status->sampling.measured_rate_hz;
      continue;
    }
    const auto* message = std::get_if<protocol::Omega>(&reply->message);
    if (message == nullptr) continue;
    ++received;
    if (options.json) continue;
    if (!live) {
      std::printf("%s\n", omega::ctl::format_omega(*message).c_str());
      std::fflush(stdout);
      continue;
    }
    arrivals.push_back(now);
    while (!arrivals.empty() && now - arrivals.front() > std::chrono::seconds(1))
      arrivals.pop_front();
    const double degps = message->omega.value_or(0.0) * kRadToDeg;
    if (options.range_degps <= 0.0) range = std::max({range, std::abs(degps) * 1.1, 10.0});
    const std::string faults = omega::ctl::fault_flags(*message);
    if (!faults.empty()) last_fault = faults;
    std::printf("\x1b[2K%s  %s\n\x1b[2K%zu msg/s, %.1f pairs/s%s%s\x1b[1A\r",
                omega::ctl::format_omega(*message).c_str(),
                omega::ctl::omega_bar(degps, range, 40).c_str(), arrivals.size(), pair_rate,
                faults.empty() ? "" : "  FAULT: ", faults.c_str());
    std::fflush(stdout);
  }
  if (live) std::printf("\n\n");
  if (!last_fault.empty() && live) std::printf("last fault seen: %s\n", last_fault.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"omegactl: talk to omegad, the angular-rate daemon"};
  app.require_subcommand(1);
  // --socket may come after the command too ("omegactl status -s SOCK"):
  // each command passes what it does not know to this one.
  app.fallthrough();
  std::string socket = omega::ctl::default_socket_path();
  app.add_option("-s,--socket", socket,
                 "omegad's socket (default: $OMEGAD_SOCKET or /run/omegad/omegad.sock)");
  app.set_version_flag("-V,--version", std::string("omegactl ") + OMEGA_RELEASE);

  bool raw_json = false;
  auto* status = app.add_subcommand("status", "Sensors, rates, faults, calibration and clients");
  status->add_flag("--json", raw_json, "Print the STATUS object as sent");
  auto* get = app.add_subcommand("get", "The latest omega");
  get->add_flag("--json", raw_json, "Print the OMEGA object as sent");
  WatchOptions watch_options;
  auto* watch = app.add_subcommand("watch", "A live view of omega; Ctrl-C stops");
  watch->add_option("-r,--rate", watch_options.rate_hz, "Messages per second (default: every pair)")
      ->check(kMessageRate);
  watch->add_flag("--raw", watch_options.raw, "Ask for the raw pair too (shown with --json)");
  watch->add_flag("--json", watch_options.json, "Pass the JSON lines through, for scripts");
  watch->add_option("-n,--count", watch_options.count, "Stop after this many OMEGA messages")
      ->check(CLI::NonNegativeNumber);
  watch->add_option("--range", watch_options.range_degps, "Bar full scale in deg/s (default: auto)")
      ->check(CLI::PositiveNumber);
  auto* version = app.add_subcommand("version", "omegactl's and omegad's versions");
  auto* reload = app.add_subcommand(
      "reload", "Have omegad load its calibration.file again (as systemctl reload omegad does)");
  omega::ctl::CalibrateCommand calibrate(app);
  omega::ctl::PlotCommand plot(app);
  omega::ctl::RecordCommand record(app);
  omega::ctl::ReplayCommand replay(app);
  omega::ctl::SimulateCommand simulate(app);
  if (const auto problem = unknown_command(app, argc, argv)) {
    std::fprintf(stderr, "omegactl: %s\n", problem->c_str());
    return 2;
  }
  CLI11_PARSE(app, argc, argv);

  std::signal(SIGINT, on_stop_signal);
  std::signal(SIGTERM, on_stop_signal);
  std::signal(SIGPIPE, SIG_IGN);
  try {
    if (*status) return command_status(socket, raw_json);
    if (*get) return command_get(socket, raw_json);
    if (*watch) return command_watch(socket, watch_options);
    if (*version) return command_version(socket);
    if (*reload) return command_reload(socket);
    for (omega::ctl::Subcommand* command : std::initializer_list<omega::ctl::Subcommand*>{
             &calibrate, &plot, &record, &replay, &simulate}) {
      if (command->selected()) return command->run(socket);
    }
  } catch (const std::exception& error) {
    std::fprintf(stderr, "omegactl: %s\n", error.what());
    return 1;
  }
  return 1;
}
