// What a published value is: the one rule, shared by the daemon's sampler,
// `omegactl replay`, the recorder and every client that names a flag, that
// turns one pipeline output into the values and flags of an OMEGA message
// (docs/protocol.md, OMEGA and Flags). Pure: no I/O, no state.
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <string_view>

#include "omega/pipeline.hpp"
#include "omega/types.hpp"

namespace omega {

/// The protocol's flags, one bit each, in its order; their names are
/// published_flag_name's.
enum PublishedFlag : std::uint32_t {
  kFlagSynced = 1u << 0,      ///< both chips strobed by one hardware trigger, tags agree
  kFlagCalibrated = 1u << 1,  ///< a calibration file is applied
  kFlagSaturated = 1u << 2,   ///< an input channel sat at its full-scale limit
  kFlagConverged = 1u << 3,   ///< the selected estimator has converged
  kFlagGated = 1u << 4,       ///< centripetal under its zero gate: omega_c omitted
  kFlagFault = 1u << 5,       ///< a sensor read failed: estimate held, values omitted
  kFlagMisaligned = 1u << 6,  ///< the two FSYNC tags disagree
  kFlagMissedTick = 1u << 7,  ///< one or more ticks were lost before this pair
  kFlagOverrun = 1u << 8,     ///< the reads did not finish before the next tick
  kFlagRecovered = 1u << 9,   ///< first pair after a sensor was reset and reconfigured
  kFlagSimulated = 1u << 10,  ///< the sensors are simulated
  /// The tick came more than a quarter period off its expected spacing (a
  /// trigger that jitters); the estimate is made, from unevenly spaced samples.
  kFlagIrregularTick = 1u << 11,
  /// The rate's magnitude is measured, its sign not yet observable (a steady
  /// spin, a start near the peak of a swing): omega is +|omega|.
  kFlagSignUnknown = 1u << 12,
  /// The estimate disagreed with the measurements beyond chance; the
  /// estimator restarted its acquisition (counted in status).
  kFlagInconsistent = 1u << 13,
  /// The sign was settled by the gyros (estimator.sign_from_gyro), not by
  /// the accelerometers' own evidence.
  kFlagSignFromGyro = 1u << 14,
  /// FIFO mode: the chips' clocks are not fitted yet (at start, after a FIFO
  /// restart): the pair's two samples may be up to a sample period apart.
  kFlagTimingUnsettled = 1u << 15,
};
inline constexpr int kPublishedFlagCount = 16;

/// "synced", "calibrated", ... as the protocol names bit `bit`; "unknown"
/// outside 0..kPublishedFlagCount-1.
[[nodiscard]] std::string_view published_flag_name(int bit) noexcept;
/// The flag the protocol calls `name`, if any.
[[nodiscard]] std::optional<PublishedFlag> published_flag_named(std::string_view name) noexcept;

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
  /// The estimate was held (a sensor fault, an input the estimators refused):
  /// the values are left out and the pair is not a valid one.
  bool held = false;
};

/// Who publishes: what the values depend on beyond the pair itself.
struct PublishingContext {
  std::string_view estimator_kind = "fused";  ///< fused, centripetal or tangential
  bool calibrated = false;                    ///< a calibration file is applied
  bool simulated = false;                     ///< the sensors are simulated
};

/// What omegad publishes for one pipeline output: held pairs lose their
/// values, a gated centripetal estimate is left out (its 0 is forced, not
/// measured), and the centripetal kind takes alpha from the tangential
/// estimator (it has none of its own). `pair_flags` are the pair's PairFlag
/// bits.
[[nodiscard]] PublishedValues published_values(const PipelineOutput& out, std::uint32_t pair_flags,
                                               const PublishingContext& context);

/// The flags that say something went wrong with the pair or its reading
/// (omegactl view shows them apart).
inline constexpr std::uint32_t kFaultFlags = kFlagFault | kFlagMisaligned | kFlagMissedTick |
                                             kFlagOverrun | kFlagSaturated | kFlagRecovered |
                                             kFlagIrregularTick | kFlagTimingUnsettled;

/// The PairFlag bits a message's flags say its pair had: the inverse of
/// published_values' pair part, for rebuilding recorded pairs from OMEGA
/// messages. A misaligned pair was strobed by hardware when
/// `hardware_synchronous` (its tags could only disagree then). The sensor
/// fault is not here: a message without its raw pair says that.
[[nodiscard]] std::uint32_t pair_flags_of(std::uint32_t published_flags,
                                          bool hardware_synchronous) noexcept;

/// The estimate `kind` names (the fused one for any other name).
[[nodiscard]] const Estimate& selected_estimate(const PipelineOutput& out,
                                                std::string_view kind) noexcept;

}  // namespace omega
