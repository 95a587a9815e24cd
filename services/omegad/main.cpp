// omegad: angular velocity from two MPU-9150 accelerometers, served over a
// Unix socket. See docs/configuration.md and docs/protocol.md.
#include <fmt/format.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "omegad/config.hpp"
#include "omegad/daemon.hpp"
#include "omegad/logging.hpp"
#include "omegad/protocol.hpp"
#include "omegad/sensor_rig.hpp"

#ifndef OMEGA_RELEASE
#define OMEGA_RELEASE "unknown"
#endif

namespace {

constexpr const char* kDefaultConfig = "/etc/omegad/omegad.toml";

void print_errors(const omega::service::ConfigResult& result) {
  for (const auto& error : result.errors) std::fprintf(stderr, "%s\n", error.to_string().c_str());
  std::fprintf(stderr, "%zu error%s; see docs/configuration.md for every key\n",
               result.errors.size(), result.errors.size() == 1 ? "" : "s");
}

/// --check-config: the file and what it implies for the drivers, nothing touched.
int check_config(const std::string& file) {
  const omega::service::ConfigResult result = omega::service::load_config(file);
  if (!result.config) {
    print_errors(result);
    return 1;
  }
  try {
    const omega::service::RigPlan plan = omega::service::plan_rig(*result.config);
    std::printf("%s: OK (%s sensors, %s)\n", file.c_str(),
                std::string(omega::service::to_string(result.config->sensors.source)).c_str(),
                omega::service::describe_plan(*result.config, plan).c_str());
  } catch (const omega::service::RigError& error) {
    std::fprintf(stderr, "%s: %s\n", file.c_str(), error.what());
    return 1;
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // Before any thread exists, so that only the daemon's signalfd sees them.
  omega::service::block_daemon_signals();

  CLI::App app{
      "omegad: angular velocity of a rigid body from the difference of two MPU-9150 "
      "accelerometers, served as JSON lines on a Unix socket"};
  std::string config_file = kDefaultConfig;
  std::string socket;
  std::string check_file;
  bool foreground = false;
  bool version = false;
  bool allow_root = false;
  app.add_option("-c,--config", config_file, "Configuration file (docs/configuration.md)")
      ->capture_default_str();
  app.add_option("-s,--socket", socket, "Socket path, overriding server.socket");
  app.add_flag("-f,--foreground", foreground,
               "Log to stderr even when started by systemd (it never forks either way)");
  app.add_option("--check-config", check_file,
                 "Validate FILE, print what is wrong (file:line:column: key: problem), exit "
                 "0 if it is usable, 1 if not");
  app.add_flag("-V,--version", version, "Print the release and protocol version");
  app.add_flag("--allow-root", allow_root,
               "Run even as root (not recommended: it needs only the i2c and gpio groups)");
  CLI11_PARSE(app, argc, argv);

  if (version) {
    std::printf("omegad %s (protocol %d)\n", OMEGA_RELEASE, omega::service::kProtocolVersion);
    return 0;
  }
  if (!check_file.empty()) return check_config(check_file);
  if (const std::string refusal = omega::service::refuse_root(geteuid(), allow_root);
      !refusal.empty()) {
    std::fprintf(stderr, "omegad: %s\n", refusal.c_str());
    return omega::service::kExitNoPermission;
  }

  const omega::service::ConfigResult result = omega::service::load_config(config_file);
  if (!result.config) {
    print_errors(result);
    return omega::service::kExitConfig;
  }
  auto log = omega::service::make_logger(omega::service::choose_log_target(foreground),
                                         result.config->log.level);
  omega::service::DaemonOptions options;
  options.release = OMEGA_RELEASE;
  if (!socket.empty()) options.socket_override = socket;
  return omega::service::run_daemon(*result.config, options, log);
}
