// Rigid-body kinematics of two accelerometers on one baseline (pure functions).
//
// With the baseline d = p2 - p1 in body axes, angular rate omega and angular
// acceleration alpha (body axes), the difference of the two specific-force
// readings, both expressed in the same body axes, is
//
//     delta_a = a2 - a1 = alpha x d + omega x (omega x d)                  (1)
//
// Gravity and the common translational acceleration cancel. Write the
// baseline frame (d_hat, e2, e3), right-handed, and omega = w_par d_hat +
// w2 e2 + w3 e3. With y = delta_a / |d| in that frame:
//
//     y1 = delta_a . d_hat / |d| = -(w2^2 + w3^2)       = -|omega_perp|^2
//     y2 = delta_a . e2    / |d| =  alpha3 + w_par * w2
//     y3 = delta_a . e3    / |d| = -alpha2 + w_par * w3
//
// What is observable, and what is not:
//  - |omega_perp| (the rate about every axis perpendicular to d) from y1,
//    without sign;
//  - alpha_perp from y2, y3, but only up to the cross term
//        alpha_apparent = alpha_perp + w_par * (d_hat x omega_perp),
//    which vanishes only when the rate about the baseline, w_par, is zero;
//  - w_par itself is NOT observable from two points on one line: it appears
//    only in that cross term, multiplied by the unknown omega_perp. Nothing in
//    this header returns a value for it. A gyro (or a third, off-axis
//    accelerometer) can supply it; alpha_perp_given_parallel_rate() then
//    removes the cross term exactly.
//  - alpha about d_hat does not appear in delta_a at all.
#pragma once

#include <Eigen/Geometry>

#include "omega/types.hpp"

namespace omega {

/// The right-handed orthonormal frame (d_hat, e2, e3) attached to the
/// baseline. e2 is the configured sign axis projected perpendicular to d, so
/// that a signed rate "about the configured axis" has one meaning even when the
/// axis is not exactly perpendicular to the baseline; e3 = d_hat x e2.
struct BaselineFrame {
  Vec3 d = Vec3::UnitX();  ///< p2 - p1, metres, body axes
  double length_m = 1.0;   ///< |d|
  Vec3 d_hat = Vec3::UnitX();
  Vec3 e2 = Vec3::UnitY();
  Vec3 e3 = Vec3::UnitZ();
  Mat3 frame_to_body = Mat3::Identity();  ///< columns d_hat, e2, e3

  /// Components of a body-axes vector along (d_hat, e2, e3).
  [[nodiscard]] Vec3 to_frame(const Vec3& body) const { return frame_to_body.transpose() * body; }
  [[nodiscard]] Vec3 to_body(const Vec3& frame) const { return frame_to_body * frame; }
};

/// Shortest baseline accepted, and the smallest angle between the sign axis
/// and the baseline: below either, the frame is not defined well enough.
inline constexpr double kMinBaselineM = 1e-3;
inline constexpr double kMinSignAxisAngleRad = 5.0 * kDegToRad;

/// Builds the frame. Throws std::invalid_argument, naming the values, when the
/// baseline is shorter than kMinBaselineM or not finite, or when the sign axis
/// is zero or within kMinSignAxisAngleRad of the baseline.
BaselineFrame make_baseline_frame(const Vec3& baseline_m, const Vec3& sign_axis);

/// Forward model (1): delta_a = alpha x d + omega x (omega x d).
[[nodiscard]] Vec3 rigid_difference(const Vec3& omega, const Vec3& alpha, const Vec3& d);

/// omega split against the baseline: omega = parallel * d_hat + perp.
struct RateSplit {
  double parallel = 0.0;
  Vec3 perp = Vec3::Zero();
};
[[nodiscard]] RateSplit split_rate(const Vec3& omega, const BaselineFrame& frame);

/// Everything delta_a says, and nothing more. There is deliberately no field
/// for the rate about the baseline.
struct DifferenceObservables {
  /// |omega_perp|^2 = -y1, rad^2/s^2. Negative values are possible under
  /// noise and bias and are kept: clamping is the caller's decision.
  double omega_perp_sq = 0.0;
  /// alpha_perp + w_par * (d_hat x omega_perp), rad/s^2, body axes, in the
  /// plane perpendicular to d. Equals alpha_perp only when w_par = 0.
  Vec3 alpha_perp_apparent = Vec3::Zero();
};
[[nodiscard]] DifferenceObservables invert_difference(const Vec3& delta_a,
                                                      const BaselineFrame& frame);

/// y = frame components of delta_a / |d| (rad^2/s^2 or rad/s^2).
[[nodiscard]] Vec3 normalized_difference(const Vec3& delta_a, const BaselineFrame& frame);

/// |omega_perp| from delta_a . d_hat, clamped at zero.
[[nodiscard]] double omega_perp_magnitude(const Vec3& delta_a, const BaselineFrame& frame);

/// The cross term w_par * (d_hat x omega_perp) that alpha_perp_apparent
/// carries; its magnitude is |w_par| * |omega_perp|.
[[nodiscard]] Vec3 parallel_rate_cross_term(double omega_parallel, const Vec3& omega_perp,
                                            const BaselineFrame& frame);

/// alpha_perp with the cross term removed, given w_par from an independent
/// source (a gyro) and omega_perp (an estimate, or the truth in tests).
[[nodiscard]] Vec3 alpha_perp_given_parallel_rate(const Vec3& delta_a, const BaselineFrame& frame,
                                                  double omega_parallel, const Vec3& omega_perp);

/// |omega_perp| with the sign of omega_perp . e2: the signed rate "about the
/// configured axis" that every Estimate reports.
[[nodiscard]] double signed_rate_about_axis(const Vec3& omega_perp, const BaselineFrame& frame);

}  // namespace omega
