#include "omegactl/replay.hpp"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <memory>

#include "recording/reader.hpp"
#include "recording/replay.hpp"

namespace omega::ctl {

ReplayCommand::ReplayCommand(CLI::App& app)
    : Subcommand(app, "replay",
                 "Run a recording through the daemon's pipeline offline; estimates as CSV") {
  command()
      .add_option("FILE", file_,
                  "A recording (omegactl record or simulate, omegad [record]) or a stream "
                  "recording (omegad [record] in FIFO mode)")
      ->required();
  command().add_option("-o,--output", output_,
                       "Write the estimates here as CSV, columns named as the OMEGA fields");
  command().add_flag("--json", json_, "Print the summary as one JSON object, for scripts");
  command().add_flag("--smooth", smooth_,
                     "Add a forward-backward smoothed fused estimate (omega_smooth, "
                     "sigma_smooth); holds the whole recording in memory");
  command()
      .add_option("--filter-order", filter_order_, "Bessel order (default: the recording's)")
      ->check(CLI::Range(1, 8));
  command()
      .add_option("--cutoff", cutoff_hz_, "Bessel cut-off in Hz (default: the recording's)")
      ->check(CLI::PositiveNumber);
  command()
      .add_option("--estimator", estimator_,
                  "fused, centripetal or tangential (default: the recording's)")
      ->check(CLI::IsMember({"fused", "centripetal", "tangential"}));
}

int ReplayCommand::run(const std::string& /*socket*/) {
  // A pair recording, or a stream recording whose pairs the alignment makes again.
  const std::unique_ptr<recording::PairReader> opened = recording::open_recording(file_);
  recording::PairReader& reader = *opened;
  recording::ReplayOverrides overrides;
  overrides.filter_order = filter_order_;
  overrides.filter_cutoff_hz = cutoff_hz_;
  overrides.estimator_kind = estimator_;

  std::FILE* out = nullptr;
  if (!output_.empty()) {
    out = std::fopen(output_.c_str(), "w");
    if (out == nullptr) {
      throw std::runtime_error(
          fmt::format("cannot write {}: {}; check the directory", output_, std::strerror(errno)));
    }
  }
  const bool with_reference = reader.has_reference();
  std::string buffer;
  if (out != nullptr) {
    buffer = recording::estimates_csv_header(with_reference);
    if (smooth_) buffer.insert(buffer.size() - 1, ",omega_smooth,sigma_smooth");
  }
  const auto drain = [&] {
    if (out == nullptr || buffer.empty()) return;
    if (std::fwrite(buffer.data(), 1, buffer.size(), out) != buffer.size()) {
      throw std::runtime_error(fmt::format("writing {} failed: {}", output_, std::strerror(errno)));
    }
    buffer.clear();
  };
  recording::ReplayResult result;
  try {
    if (smooth_) {
      result = recording::replay_smoothed(
          reader, overrides,
          [&](const recording::ReplayStep& step, double smoothed, double smoothed_sigma) {
            if (out == nullptr) return;
            recording::append_estimates_row(buffer, step.values, with_reference, step.reference);
            buffer.pop_back();  // the newline: two more columns follow
            for (const double v : {smoothed, smoothed_sigma}) {
              buffer.push_back(',');
              if (std::isfinite(v)) buffer += fmt::format("{}", v);
            }
            buffer.push_back('\n');
            if (buffer.size() > (1u << 16)) drain();
          });
    } else {
      result = recording::replay(reader, overrides, [&](const recording::ReplayStep& step) {
        if (out == nullptr) return;
        recording::append_estimates_row(buffer, step.values, with_reference, step.reference);
        if (buffer.size() > (1u << 16)) drain();
      });
    }
    drain();
  } catch (...) {
    if (out != nullptr) std::fclose(out);
    throw;
  }
  if (out != nullptr && std::fclose(out) != 0) {
    throw std::runtime_error(fmt::format("writing {} failed: {}", output_, std::strerror(errno)));
  }
  const std::string summary = json_ ? recording::format_summary_json(result, file_)
                                    : recording::format_summary(result, file_);
  std::fputs(summary.c_str(), stdout);
  if (!json_ && out != nullptr) std::printf("estimates written to %s\n", output_.c_str());
  return 0;
}

}  // namespace omega::ctl
