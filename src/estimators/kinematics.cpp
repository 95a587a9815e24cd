#include "omega/kinematics.hpp"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace omega {
namespace {

std::string describe(const Vec3& v) {
  std::ostringstream out;
  out << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return out.str();
}

}  // namespace

BaselineFrame make_baseline_frame(const Vec3& baseline_m, const Vec3& sign_axis) {
  if (!baseline_m.allFinite() || baseline_m.norm() < kMinBaselineM) {
    throw std::invalid_argument("baseline " + describe(baseline_m) +
                                " m is shorter than 1 mm or not finite: set it to p2 - p1, the "
                                "vector from sensor 1 to sensor 2 in body axes, in metres");
  }
  if (!sign_axis.allFinite() || sign_axis.norm() == 0.0) {
    throw std::invalid_argument("sign axis " + describe(sign_axis) +
                                " is zero or not finite: set it to the body axis the rate is "
                                "signed about, e.g. (0, 1, 0)");
  }
  BaselineFrame frame;
  frame.d = baseline_m;
  frame.length_m = baseline_m.norm();
  frame.d_hat = baseline_m / frame.length_m;
  const Vec3 axis = sign_axis.normalized();
  const Vec3 projected = axis - axis.dot(frame.d_hat) * frame.d_hat;
  // sin(angle between axis and baseline) = |projected|.
  if (projected.norm() < std::sin(kMinSignAxisAngleRad)) {
    throw std::invalid_argument("sign axis " + describe(sign_axis) +
                                " is within 5 degrees of the baseline " + describe(baseline_m) +
                                ": the rate about the baseline is not observable, so choose a "
                                "sign axis perpendicular to the baseline");
  }
  frame.e2 = projected.normalized();
  frame.e3 = frame.d_hat.cross(frame.e2);
  frame.frame_to_body.col(0) = frame.d_hat;
  frame.frame_to_body.col(1) = frame.e2;
  frame.frame_to_body.col(2) = frame.e3;
  return frame;
}

Vec3 rigid_difference(const Vec3& omega, const Vec3& alpha, const Vec3& d) {
  return alpha.cross(d) + omega.cross(omega.cross(d));
}

RateSplit split_rate(const Vec3& omega, const BaselineFrame& frame) {
  const double parallel = omega.dot(frame.d_hat);
  return RateSplit{parallel, omega - parallel * frame.d_hat};
}

Vec3 normalized_difference(const Vec3& delta_a, const BaselineFrame& frame) {
  return frame.to_frame(delta_a) / frame.length_m;
}

DifferenceObservables invert_difference(const Vec3& delta_a, const BaselineFrame& frame) {
  const Vec3 y = normalized_difference(delta_a, frame);
  // y2 = alpha3 + w_par w2 and y3 = -alpha2 + w_par w3, see the header.
  const Vec3 alpha_frame(0.0, -y.z(), y.y());
  return DifferenceObservables{-y.x(), frame.to_body(alpha_frame)};
}

double omega_perp_magnitude(const Vec3& delta_a, const BaselineFrame& frame) {
  const double sq = invert_difference(delta_a, frame).omega_perp_sq;
  return sq > 0.0 ? std::sqrt(sq) : 0.0;
}

Vec3 parallel_rate_cross_term(double omega_parallel, const Vec3& omega_perp,
                              const BaselineFrame& frame) {
  return omega_parallel * frame.d_hat.cross(omega_perp);
}

Vec3 alpha_perp_given_parallel_rate(const Vec3& delta_a, const BaselineFrame& frame,
                                    double omega_parallel, const Vec3& omega_perp) {
  return invert_difference(delta_a, frame).alpha_perp_apparent -
         parallel_rate_cross_term(omega_parallel, omega_perp, frame);
}

double signed_rate_about_axis(const Vec3& omega_perp, const BaselineFrame& frame) {
  const double magnitude = omega_perp.norm();
  return omega_perp.dot(frame.e2) < 0.0 ? -magnitude : magnitude;
}

}  // namespace omega
