// The applied form of every calibration: corrected = K * reading + c.
//
// Six-position (eq. 25) gives W = [V | b0]; its correction V^-1 (A - b0) is
// K = V^-1, c = -V^-1 b0. The article's in-plane M (eq. 32-34) is K = M[:, 0:3],
// c = M[:, 3]. The relative map of sensor 2 into sensor 1's axes composes on
// top of sensor 2's own correction. Keeping one applied form means the
// pipeline never needs to know which method produced a calibration.
#pragma once

#include "omega/types.hpp"

namespace omega {

struct AffineMap {
  Mat3 matrix = Mat3::Identity();
  Vec3 offset = Vec3::Zero();  ///< in the output's units (m/s^2 or rad/s)

  [[nodiscard]] Vec3 apply(const Vec3& reading) const { return matrix * reading + offset; }
  /// (this ∘ inner)(x) = this(inner(x)).
  [[nodiscard]] AffineMap after(const AffineMap& inner) const {
    return AffineMap{matrix * inner.matrix, matrix * inner.offset + offset};
  }
  [[nodiscard]] bool is_identity() const {
    return matrix == Mat3::Identity() && offset == Vec3::Zero();
  }
};

/// What the pipeline applies to each pair: per-sensor accelerometer and gyro
/// corrections, both sensors ending in the body axes (= sensor 1's axes).
struct CalibrationSet {
  std::array<AffineMap, 2> accel{};
  std::array<AffineMap, 2> gyro{};
};

}  // namespace omega
