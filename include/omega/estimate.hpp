// What every estimator produces for one pair.
//
// Observability (see docs/method.md): two points on one line see the rate
// about every axis perpendicular to the baseline d, never the rate about d
// itself (omega_parallel), which enters the difference signal only through
// cross terms omega_parallel * omega_perp in the components perpendicular to d.
// The estimators therefore report omega_perp only; the component along d of
// omega_perp is zero by construction, and nothing is invented for it.
#pragma once

#include <cstdint>

#include "omega/types.hpp"

namespace omega {

enum EstimateFlag : std::uint32_t {
  kEstGated = 1u << 0,           ///< centripetal: signal under the zero gate, output forced to 0
  kEstSaturatedInput = 1u << 1,  ///< an input channel was saturated; value not trustworthy
  kEstNotConverged = 1u << 2,    ///< fused: still converging after start or reset
  kEstInvalidInput = 1u << 3,    ///< input pair flagged as faulty; estimate held, not updated
  kEstSignFromRule = 1u << 4,    ///< centripetal: sign taken from the tangential rule
  // 1u << 5 is kEstParallelRateCrossTerms (estimators.hpp).
  /// The magnitude is measured but the sign is not observable yet (a steady
  /// spin, a start at the peak of a swing): omega is reported as +|omega|,
  /// and never flagged converged. See FusedConfig::sign_from_gyro.
  kEstSignUnknown = 1u << 6,
  /// fused: the measurements disagreed with the estimate beyond chance over
  /// the consistency window (a wrong branch, a knock, a calibration that no
  /// longer fits); the estimator has restarted its acquisition.
  kEstInconsistent = 1u << 7,
  /// fused: the sign was settled by the gyros (FusedConfig::sign_from_gyro),
  /// not by the accelerometers' own evidence.
  kEstSignFromGyro = 1u << 8,
};

struct Estimate {
  Vec3 omega_perp = Vec3::Zero();  ///< rad/s, body axes, perpendicular to d
  double omega = 0.0;              ///< rad/s: |omega_perp| with the sign of omega_perp . axis
  Vec3 alpha_perp = Vec3::Zero();  ///< rad/s^2, body axes
  double alpha = 0.0;              ///< rad/s^2 about the configured axis
  double sigma = 0.0;              ///< 1-sigma uncertainty of omega, rad/s
  std::uint32_t flags = 0;         ///< EstimateFlag bits
};

}  // namespace omega
