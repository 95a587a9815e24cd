#include "published/published.hpp"

#include <cmath>

namespace omega {
namespace {

constexpr std::array<std::string_view, kPublishedFlagCount> kFlagNames = {
    "synced",       "calibrated",   "saturated",      "converged",
    "gated",        "fault",        "misaligned",     "missed_tick",
    "overrun",      "recovered",    "simulated",      "irregular_tick",
    "sign_unknown", "inconsistent", "sign_from_gyro", "timing_unsettled"};

double finite_or_nan(double value) {
  return std::isfinite(value) ? value : std::numeric_limits<double>::quiet_NaN();
}

}  // namespace

std::string_view published_flag_name(int bit) noexcept {
  return bit >= 0 && bit < kPublishedFlagCount ? kFlagNames[static_cast<std::size_t>(bit)]
                                               : "unknown";
}

std::optional<PublishedFlag> published_flag_named(std::string_view name) noexcept {
  for (int bit = 0; bit < kPublishedFlagCount; ++bit) {
    if (kFlagNames[static_cast<std::size_t>(bit)] == name) {
      return static_cast<PublishedFlag>(1u << bit);
    }
  }
  return std::nullopt;
}

std::uint32_t pair_flags_of(std::uint32_t published, bool hardware_synchronous) noexcept {
  std::uint32_t pair = 0;
  if ((published & kFlagSynced) != 0) pair |= kPairHardwareSync;
  if ((published & kFlagMisaligned) != 0) {
    pair |= kPairTagMismatch | (hardware_synchronous ? kPairHardwareSync : 0u);
  }
  if ((published & kFlagMissedTick) != 0) pair |= kPairAfterMissedTick;
  if ((published & kFlagOverrun) != 0) pair |= kPairOverrun;
  if ((published & kFlagRecovered) != 0) pair |= kPairSensorRecovered;
  if ((published & kFlagIrregularTick) != 0) pair |= kPairIrregularTick;
  if ((published & kFlagTimingUnsettled) != 0) pair |= kPairTimingUnsettled;
  return pair;
}

const Estimate& selected_estimate(const PipelineOutput& out, std::string_view kind) noexcept {
  if (kind == "centripetal") return out.centripetal;
  if (kind == "tangential") return out.tangential;
  return out.fused;
}

PublishedValues published_values(const PipelineOutput& out, std::uint32_t pair_flags,
                                 const PublishingContext& context) {
  const Estimate& estimate = selected_estimate(out, context.estimator_kind);
  PublishedValues v;
  v.held = (out.pipeline_flags & kPipelineHeld) != 0 || (estimate.flags & kEstInvalidInput) != 0;
  v.seq = out.seq;
  v.t_mono_ns = out.t_ns;
  if (!v.held) {
    v.omega = finite_or_nan(estimate.omega);
    if (estimate.sigma > 0.0) v.sigma = finite_or_nan(estimate.sigma);
    if ((out.centripetal.flags & (kEstGated | kEstInvalidInput)) == 0) {
      v.omega_c = finite_or_nan(out.centripetal.omega);
    }
    if ((out.tangential.flags & kEstInvalidInput) == 0) {
      v.omega_t = finite_or_nan(out.tangential.omega);
    }
    const Estimate& for_alpha = context.estimator_kind == "centripetal" ? out.tangential : estimate;
    v.alpha = finite_or_nan(for_alpha.alpha);
    v.gyro = out.gyro_radps;
  }
  std::uint32_t flags = 0;
  const std::uint32_t pf = pair_flags;
  if ((pf & kPairHardwareSync) != 0 && (pf & kPairTagMismatch) == 0) flags |= kFlagSynced;
  if (context.calibrated) flags |= kFlagCalibrated;
  if ((estimate.flags & kEstSaturatedInput) != 0 ||
      (out.pipeline_flags & kPipelineGyroSaturated) != 0) {
    flags |= kFlagSaturated;
  }
  if ((estimate.flags & kEstNotConverged) == 0 && !v.held) flags |= kFlagConverged;
  if ((out.centripetal.flags & kEstGated) != 0) flags |= kFlagGated;
  if ((pf & kPairSensorFault) != 0 || v.held) flags |= kFlagFault;
  if ((pf & kPairTagMismatch) != 0) flags |= kFlagMisaligned;
  if ((pf & kPairAfterMissedTick) != 0) flags |= kFlagMissedTick;
  if ((pf & kPairOverrun) != 0) flags |= kFlagOverrun;
  if ((pf & kPairSensorRecovered) != 0) flags |= kFlagRecovered;
  if (context.simulated) flags |= kFlagSimulated;
  if ((pf & kPairIrregularTick) != 0) flags |= kFlagIrregularTick;
  if ((pf & kPairTimingUnsettled) != 0) flags |= kFlagTimingUnsettled;
  if ((estimate.flags & kEstSignUnknown) != 0 && !v.held) flags |= kFlagSignUnknown;
  if ((estimate.flags & kEstInconsistent) != 0) flags |= kFlagInconsistent;
  if ((estimate.flags & kEstSignFromGyro) != 0 && !v.held) flags |= kFlagSignFromGyro;
  v.flags = flags;
  return v;
}

}  // namespace omega
