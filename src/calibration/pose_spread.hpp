// How a set of pose vectors fills 3-D space: the RMS spread along each
// principal direction, relative to the poses' RMS magnitude. An affine fit
// needs spread in all three directions; this is what the refusal messages
// name when one is missing.
#pragma once

#include <span>
#include <string>

#include "omega/types.hpp"

namespace omega::calibration_detail {

struct PoseSpread {
  double rms_magnitude = 0.0;      ///< RMS of |x_i|, in the poses' unit
  Vec3 fraction = Vec3::Zero();    ///< RMS spread along each direction / rms_magnitude, descending
  Mat3 directions = Mat3::Zero();  ///< column k: the unit direction of fraction(k)
  /// Number of directions whose spread reaches min_fraction (0..3).
  [[nodiscard]] int rank(double min_fraction) const;
};

/// Principal spread of the centred poses (an SVD of the 3 x N scatter).
/// Directions are signed so that their largest component is positive, so
/// messages are reproducible.
PoseSpread analyse_spread(std::span<const Vec3> poses);

/// Singular values of a 3x3 matrix, descending.
Vec3 singular_values(const Mat3& m);

/// "(0.707, 0.000, -0.707)", fixed 3 decimals.
std::string format_direction(const Vec3& v);
/// A number in short human form, e.g. "0.0066 %" for a fraction 6.6e-5.
std::string format_percent(double fraction);

}  // namespace omega::calibration_detail
