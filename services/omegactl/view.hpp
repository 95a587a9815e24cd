// How omegactl shows the daemon's messages to a person.
#pragma once

#include <string>

#include "protocol/messages.hpp"

namespace omega::ctl {

/// STATUS as a few aligned lines.
std::string format_status(const protocol::Status& status);

/// One OMEGA as a line: omega in deg/s and rad/s, sigma, the flags.
std::string format_omega(const protocol::Omega& omega);

/// A bar for omega within +-range_degps, centred on zero, `width` cells.
std::string omega_bar(double omega_degps, double range_degps, int width);

/// The flags a user should notice (faults), or "" when there are none.
std::string fault_flags(const protocol::Omega& omega);

}  // namespace omega::ctl
