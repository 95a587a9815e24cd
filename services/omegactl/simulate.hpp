// omegactl simulate FILE: a recording of the simulated article pendulum, in
// the format omegactl record writes, with the truth as ref_omega.
#pragma once

#include <string>

#include "recording/simulate.hpp"

namespace CLI {
class App;
}

namespace omega::ctl {

class SimulateCommand {
 public:
  explicit SimulateCommand(CLI::App& app);
  [[nodiscard]] bool selected() const;
  int run();

 private:
  CLI::App* command_;
  std::string file_;
  recording::SimulateOptions options_;
  bool no_errors_ = false;
  bool force_ = false;
};

}  // namespace omega::ctl
