// Replay: the recorded pairs through the same omega::Pipeline the daemon
// runs, turned into the values the daemon publishes (docs/protocol.md OMEGA),
// and, when the recording has a reference, the article's Table 1 metrics.
#pragma once

#include <array>
#include <cstdint>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "omega/bessel.hpp"
#include "omega/metrics.hpp"
#include "omega/pipeline.hpp"
#include "published/published.hpp"
#include "recording/format.hpp"
#include "recording/reader.hpp"

namespace omega::recording {

/// Settings a replay may change from the recording's header.
struct ReplayOverrides {
  std::optional<int> filter_order;
  std::optional<double> filter_cutoff_hz;
  std::optional<std::string> estimator_kind;
};

/// The estimates CSV: the protocol's OMEGA field names; gyro as gyro_1_x ..
/// gyro_2_z; flags as the protocol's names joined by '|'; a missing value is
/// an empty field; ref_omega (the reference through the same filter) last
/// when the recording has one.
[[nodiscard]] std::string estimates_csv_header(bool with_reference);
void append_estimates_row(std::string& out, const PublishedValues& values, bool with_reference,
                          double reference);

/// One replayed pair.
struct ReplayStep {
  const RecordedPair* row = nullptr;
  PipelineOutput output;
  PublishedValues values;
  double reference = std::numeric_limits<double>::quiet_NaN();  ///< ref_omega, filtered
};

/// Table 1 metrics of the three estimators against the filtered reference,
/// over the pairs where each estimator's estimate is converged and not held
/// (the others are counted as skipped).
struct ReplaySummary {
  std::size_t turning_points = 0;
  std::size_t peaks = 0;
  std::array<metrics::ErrorSums, 3> estimators{};  ///< fused, centripetal, tangential
  std::optional<metrics::ErrorSums> smoothed;      ///< with --smooth (smooth.hpp)
};
inline constexpr std::array<std::string_view, 3> kEstimatorNames = {"fused", "centripetal",
                                                                    "tangential"};

struct ReplayResult {
  PipelineConfig config;
  std::string estimator_kind;
  std::uint64_t pairs = 0;
  bool truncated = false;                ///< the file ended in a partial line, ignored
  std::optional<ReplaySummary> summary;  ///< when the recording has ref_omega
};

/// The header's settings with the overrides applied; throws RecordingError
/// (or std::invalid_argument from the pipeline) saying what is wrong.
[[nodiscard]] PipelineConfig replay_config(const RecordingHeader& header,
                                           const ReplayOverrides& overrides);

/// Replays every remaining row of `reader`, calling `sink` for each.
ReplayResult replay(PairReader& reader, const ReplayOverrides& overrides,
                    const std::function<void(const ReplayStep&)>& sink = {});

/// The fixed-interval smoother (smooth.hpp) over a replay: the forward pass
/// above, kept whole in memory, then the backward pass. `smoothed` and
/// `smoothed_sigma` get one value per pair (NaN where there is none); with a
/// reference, result.summary->smoothed gets its metrics.
ReplayResult replay_smoothed(PairReader& reader, const ReplayOverrides& overrides,
                             const std::function<void(const ReplayStep&, double smoothed,
                                                      double smoothed_sigma)>& sink = {});

/// The metrics of series sampled at `rate_hz` (exposed for tests).
[[nodiscard]] ReplaySummary summarize(const std::vector<double>& reference,
                                      const std::array<std::vector<double>, 3>& omega,
                                      const std::array<std::vector<double>, 3>& sigma,
                                      double rate_hz);

/// The summary as text laid out like the article's Table 1 (deg/s), and as JSON.
[[nodiscard]] std::string format_summary(const ReplayResult& result, const std::string& file);
[[nodiscard]] std::string format_summary_json(const ReplayResult& result, const std::string& file);

}  // namespace omega::recording
