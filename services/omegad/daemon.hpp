// omegad put together: configuration in, socket, rig, sampler and server up,
// signals and the service manager served from the server's loop, and an
// orderly shutdown (sensors asleep, GPIO released, socket removed).
#pragma once

#include <spdlog/logger.h>

#include <memory>
#include <optional>
#include <string>

#include "omegad/calibration_file.hpp"
#include "omegad/config.hpp"
#include "omegad/notifier.hpp"
#include "omegad/realtime.hpp"

namespace omega::service {

/// Exit statuses: 0 after SIGTERM/SIGINT; kExitConfig for a configuration
/// that cannot work (a restart would not help); kExitFailure otherwise.
inline constexpr int kExitFailure = 1;
inline constexpr int kExitConfig = 78;  // EX_CONFIG, sysexits.h
/// Started as root without --allow-root.
inline constexpr int kExitNoPermission = 77;  // EX_NOPERM, sysexits.h

/// Why omegad will not run as root, and what to do instead ("" when `euid`
/// is not root or root is allowed). The daemon needs only the i2c and gpio
/// groups, and RLIMIT_RTPRIO for real-time scheduling (the unit's
/// LimitRTPRIO=): root would give a socket-facing process the whole machine.
std::string refuse_root(unsigned euid, bool allowed);

struct DaemonOptions {
  std::string release;
  std::optional<std::string> socket_override;  ///< --socket
};

/// Blocks the signals the daemon handles (SIGTERM, SIGINT, SIGHUP) and
/// ignores SIGPIPE. Call first in main(), before any thread exists, so every
/// thread inherits the mask and only the signalfd sees them.
void block_daemon_signals();

/// Runs until SIGTERM or SIGINT; returns the exit status.
int run_daemon(Config config, const DaemonOptions& options, std::shared_ptr<spdlog::logger> log);

}  // namespace omega::service
