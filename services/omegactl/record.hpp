// omegactl record FILE: the raw pairs a running omegad streams (watch with
// "raw":true) written as a recording (docs/recording.md), with a header built
// from the daemon's configuration file and the calibration it has in effect,
// so that `omegactl replay` runs the same pipeline on the same pairs.
#pragma once

#include <string>

namespace CLI {
class App;
}

namespace omega::ctl {

class RecordCommand {
 public:
  explicit RecordCommand(CLI::App& app);
  [[nodiscard]] bool selected() const;
  int run(const std::string& socket);

 private:
  CLI::App* command_;
  std::string file_;
  double seconds_ = 0.0;  ///< 0: until Ctrl-C
  std::string config_;    ///< --config, no longer read
  std::string reference_ = "none";
  bool force_ = false;
};

}  // namespace omega::ctl
