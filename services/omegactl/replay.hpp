// omegactl replay FILE: a recording through the same pipeline the daemon
// runs, offline, with the estimates as CSV and, when the recording has a
// reference, the article's Table 1 summary.
#pragma once

#include <optional>
#include <string>

#include "subcommand.hpp"

namespace omega::ctl {

class ReplayCommand final : public Subcommand {
 public:
  explicit ReplayCommand(CLI::App& app);
  int run(const std::string& socket) override;

 private:
  std::string file_;
  std::string output_;
  bool json_ = false;
  bool smooth_ = false;
  std::optional<int> filter_order_;
  std::optional<double> cutoff_hz_;
  std::optional<std::string> estimator_;
};

}  // namespace omega::ctl
