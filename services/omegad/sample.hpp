// What the sampling thread hands to the server for each pair: a flat,
// trivially copyable record (it travels through a seqlock), with NaN marking a
// value that does not exist for this pair, so the encoder can omit it rather
// than send a fake zero.
#pragma once

#include <array>
#include <cmath>
#include <cstdint>
#include <limits>

#include "omega/types.hpp"
#include "published/published.hpp"

namespace omega::service {

inline constexpr double kMissing = std::numeric_limits<double>::quiet_NaN();

[[nodiscard]] inline bool present(double value) noexcept {
  return std::isfinite(value);
}

struct PublishedSample {
  std::uint64_t seq = 0;
  MonoNs t_mono_ns = 0;
  double omega = kMissing;    ///< rad/s, signed about the configured axis
  double sigma = kMissing;    ///< 1-sigma of omega, rad/s
  double omega_c = kMissing;  ///< centripetal estimate, rad/s
  double omega_t = kMissing;  ///< tangential estimate, rad/s
  double alpha = kMissing;    ///< rad/s^2 about the configured axis
  std::array<std::array<double, 3>, 2> gyro{
      {{kMissing, kMissing, kMissing}, {kMissing, kMissing, kMissing}}};
  // The raw pair, sent only to watchers that asked for it.
  std::array<std::array<double, 3>, 2> raw_accel{};  ///< m/s^2, each sensor's own axes
  std::array<std::array<double, 3>, 2> raw_gyro{};   ///< rad/s, each sensor's own axes
  std::array<double, 2> temperature_c{kMissing, kMissing};
  std::array<MonoNs, 2> read_done_ns{};
  std::array<std::array<std::int16_t, 8>, 2> counts{};  ///< accel xyz, temp, gyro xyz, (pad)
  // The simulator's truth for the estimate (one filter delay back), when simulated.
  double truth_omega = kMissing;
  double truth_alpha = kMissing;
  /// The simulator's rate when the pair's samples were taken: a recording's ref_omega.
  double truth_sample_omega = kMissing;
  std::uint32_t flags = 0;  ///< PublishedFlag bits (published/published.hpp)
  /// The pair's own PairFlag bits and the calibration it was estimated with
  /// (CalibrationUpdate::generation, 0 at start-up): what the Recorder needs
  /// to write the pair exactly as the pipeline saw it.
  std::uint32_t pair_flags = 0;
  std::uint32_t calibration_generation = 0;
  std::array<std::uint8_t, 2> fsync{};
  bool raw_valid = false;
  std::uint8_t pad_ = 0;
};

static_assert(sizeof(PublishedSample) % sizeof(std::uint64_t) == 0);

}  // namespace omega::service
