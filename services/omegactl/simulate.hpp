// omegactl simulate FILE: a recording of the simulated article pendulum, in
// the format omegactl record writes, with the truth as ref_omega.
#pragma once

#include <string>

#include "recording/simulate.hpp"
#include "subcommand.hpp"

namespace omega::ctl {

class SimulateCommand final : public Subcommand {
 public:
  explicit SimulateCommand(CLI::App& app);
  int run(const std::string& socket) override;

 private:
  std::string file_;
  recording::SimulateOptions options_;
  bool no_errors_ = false;
  bool force_ = false;
};

}  // namespace omega::ctl
