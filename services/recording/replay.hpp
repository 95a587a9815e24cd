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
#include "recording/format.hpp"
#include "recording/reader.hpp"

namespace omega::recording {

/// Settings a replay may change from the recording's header.
struct ReplayOverrides {
  std::optional<int> filter_order;
  std::optional<double> filter_cutoff_hz;
  std::optional<std::string> estimator_kind;
};

/// The protocol's flag bits, in its order (docs/protocol.md, Flags).
enum PublishedFlag : std::uint32_t {
  kPubSynced = 1u << 0,
  kPubCalibrated = 1u << 1,
  kPubSaturated = 1u << 2,
  kPubConverged = 1u << 3,
  kPubGated = 1u << 4,
  kPubFault = 1u << 5,
  kPubMisaligned = 1u << 6,
  kPubMissedTick = 1u << 7,
  kPubOverrun = 1u << 8,
  kPubRecovered = 1u << 9,
  kPubSimulated = 1u << 10,
  kPubIrregularTick = 1u << 11,
  kPubSignUnknown = 1u << 12,
  kPubInconsistent = 1u << 13,
};
inline constexpr int kPublishedFlagCount = 14;
/// "synced", "calibrated", ... as the protocol names them.
[[nodiscard]] std::string_view published_flag_name(int bit) noexcept;

/// One OMEGA message's values; NaN where the protocol leaves a field out.
struct PublishedValues {
  std::uint64_t seq = 0;
  MonoNs t_mono_ns = 0;
  double omega = std::numeric_limits<double>::quiet_NaN();
  double sigma = std::numeric_limits<double>::quiet_NaN();
  double omega_c = std::numeric_limits<double>::quiet_NaN();
  double omega_t = std::numeric_limits<double>::quiet_NaN();
  double alpha = std::numeric_limits<double>::quiet_NaN();
  std::array<Vec3, 2> gyro{Vec3::Constant(std::numeric_limits<double>::quiet_NaN()),
                           Vec3::Constant(std::numeric_limits<double>::quiet_NaN())};
  std::uint32_t flags = 0;  ///< PublishedFlag bits
};

/// What omegad publishes for one pipeline output, by the rules of
/// services/omegad/sampler.cpp (held pairs lose their values, a gated
/// centripetal estimate is left out, the centripetal kind takes alpha from
/// the tangential estimator).
[[nodiscard]] PublishedValues published_values(const PipelineOutput& out, const SamplePair& pair,
                                               std::string_view estimator_kind, bool calibrated,
                                               bool simulated);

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
ReplayResult replay(RecordingReader& reader, const ReplayOverrides& overrides,
                    const std::function<void(const ReplayStep&)>& sink = {});

/// The fixed-interval smoother (smooth.hpp) over a replay: the forward pass
/// above, kept whole in memory, then the backward pass. `smoothed` and
/// `smoothed_sigma` get one value per pair (NaN where there is none); with a
/// reference, result.summary->smoothed gets its metrics.
ReplayResult replay_smoothed(RecordingReader& reader, const ReplayOverrides& overrides,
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
