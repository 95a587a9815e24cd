// omegactl plot: omega over time from an estimates CSV, drawn by the bundled
// matplotlib script omega_plot.py (Debian's python3-matplotlib).
#pragma once

#include <string>
#include <vector>

#include "subcommand.hpp"

namespace omega::ctl {

/// Where omega_plot.py is looked for, first found wins: $OMEGA_PLOT_SCRIPT;
/// beside the executable (the build tree); ../share/omegad/ from it (an
/// installed omegactl in bin/).
std::vector<std::string> plot_script_candidates(const std::string& executable_dir);

/// The interpreter: $OMEGA_PYTHON, else /usr/bin/python3 when it exists
/// (python3-matplotlib installs for Debian's python), else python3 on PATH.
std::string plot_interpreter();

class PlotCommand final : public Subcommand {
 public:
  explicit PlotCommand(CLI::App& app);
  /// Exit status: 0 written; else the script's status (2 bad input, 3
  /// matplotlib missing) or 1.
  int run(const std::string& socket) override;

 private:
  std::string file_;
  std::string output_;
  std::string title_;
};

}  // namespace omega::ctl
