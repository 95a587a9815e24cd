// omegad: angular velocity from two MPU-9150 accelerometers, served over a
// Unix socket. See docs/configuration.md and docs/protocol.md.
#include <fmt/format.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <iostream>

#include "gpio/sysfs_pwm.hpp"
#include "gpio/trigger.hpp"
#include "logging/logging.hpp"
#include "omegad/config.hpp"
#include "omegad/daemon.hpp"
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

/// --start-pwm / --stop-pwm: the PWM strobe of trigger.mode = "pwm", set
/// going or stopped by a process that may write /sys (root: the packaged
/// unit runs these before and after omegad, whose sandbox keeps /sys
/// read-only). Without trigger.mode = "pwm" there is nothing to do.
int pwm_command(const std::string& file, bool start) {
  const omega::service::ConfigResult result = omega::service::load_config(file);
  if (!result.config) {
    print_errors(result);
    return omega::service::kExitConfig;
  }
  const omega::service::Config& config = *result.config;
  if (config.trigger.mode != omega::TriggerMode::kPwm) {
    std::printf("%s: trigger.mode = \"%s\": no PWM to %s\n", file.c_str(),
                std::string(omega::to_string(config.trigger.mode)).c_str(),
                start ? "start" : "stop");
    return 0;
  }
  if (config.sensors.source == omega::service::SensorSource::kSimulated) {
    // The simulated rig has its own PWM, which runs with the daemon.
    std::printf("%s: sensors.source = \"simulated\": the PWM is simulated, nothing to %s\n",
                file.c_str(), start ? "start" : "stop");
    return 0;
  }
  try {
    const omega::PwmSpec spec = omega::service::pwm_spec(config, omega::service::plan_rig(config));
    if (start) {
      const omega::SysfsPwm pwm(spec, omega::PwmAccess::kStart);
      std::printf("%s: running, period %lld ns, high %lld ns\n", pwm.channel_path().c_str(),
                  static_cast<long long>(pwm.period_ns()), static_cast<long long>(pwm.duty_ns()));
    } else {
      omega::stop_pwm(spec);
      std::printf("%s/%s/pwm%u: stopped\n", spec.root.c_str(), spec.chip.c_str(), spec.channel);
    }
  } catch (const omega::service::RigError& error) {
    std::fprintf(stderr, "%s: %s\n", file.c_str(), error.what());
    return omega::service::kExitConfig;
  } catch (const omega::PwmError& error) {
    std::fprintf(stderr, "omegad: %s\n", error.what());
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
  bool start_pwm = false;
  bool stop_pwm = false;
  app.add_flag("--start-pwm", start_pwm,
               "With trigger.mode = \"pwm\": program the PWM strobe and leave it running, then "
               "exit (as root, before omegad starts: the packaged unit does this)");
  app.add_flag("--stop-pwm", stop_pwm, "Stop the PWM strobe that --start-pwm started, then exit")
      ->excludes("--start-pwm");
  app.add_flag("-V,--version", version, "Print the release and protocol version");
  app.add_flag("--allow-root", allow_root,
               "Run even as root (not recommended: it needs only the i2c and gpio groups)");
  CLI11_PARSE(app, argc, argv);

  if (version) {
    std::printf("omegad %s (protocol %d)\n", OMEGA_RELEASE, omega::service::kProtocolVersion);
    return 0;
  }
  if (!check_file.empty()) return check_config(check_file);
  if (start_pwm || stop_pwm) return pwm_command(config_file, start_pwm);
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
