// omegactl record FILE: the raw pairs a running omegad streams (watch with
// "raw":true) written as a recording (docs/recording.md), with a header built
// from the daemon's configuration file and the calibration it has in effect,
// so that `omegactl replay` runs the same pipeline on the same pairs.
#pragma once

#include <string>

#include "subcommand.hpp"

namespace omega::ctl {

class RecordCommand final : public Subcommand {
 public:
  explicit RecordCommand(CLI::App& app);
  int run(const std::string& socket) override;

 private:
  std::string file_;
  double seconds_ = 0.0;  ///< 0: until Ctrl-C
  std::string config_;    ///< --config, no longer read
  std::string reference_ = "none";
  bool force_ = false;
};

}  // namespace omega::ctl
