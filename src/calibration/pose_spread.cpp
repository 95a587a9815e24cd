#include "pose_spread.hpp"

#include <Eigen/SVD>
#include <cmath>
#include <cstdio>

namespace omega::calibration_detail {

int PoseSpread::rank(double min_fraction) const {
  int n = 0;
  for (int k = 0; k < 3; ++k) {
    if (fraction(k) >= min_fraction) ++n;
  }
  return n;
}

PoseSpread analyse_spread(std::span<const Vec3> poses) {
  PoseSpread out;
  const auto n = static_cast<Eigen::Index>(poses.size());
  if (n == 0) {
    out.directions = Mat3::Identity();
    return out;
  }
  Vec3 mean = Vec3::Zero();
  double sum_sq = 0.0;
  for (const Vec3& p : poses) {
    mean += p;
    sum_sq += p.squaredNorm();
  }
  mean /= static_cast<double>(n);
  out.rms_magnitude = std::sqrt(sum_sq / static_cast<double>(n));

  // Three columns at least, so that the SVD always yields three directions,
  // also for one or two poses (the missing ones then have zero spread).
  Eigen::Matrix<double, 3, Eigen::Dynamic> centred(3, std::max<Eigen::Index>(n, 3));
  centred.setZero();
  for (Eigen::Index i = 0; i < n; ++i) centred.col(i) = poses[static_cast<std::size_t>(i)] - mean;
  const Eigen::JacobiSVD<Eigen::Matrix<double, 3, Eigen::Dynamic>> svd(centred,
                                                                       Eigen::ComputeFullU);
  out.directions = svd.matrixU();
  for (int k = 0; k < 3; ++k) {
    Eigen::Index largest = 0;
    out.directions.col(k).cwiseAbs().maxCoeff(&largest);
    if (out.directions(largest, k) < 0.0) out.directions.col(k) *= -1.0;
  }
  if (out.rms_magnitude > 0.0) {
    out.fraction = svd.singularValues() / std::sqrt(static_cast<double>(n)) / out.rms_magnitude;
  }
  return out;
}

Vec3 singular_values(const Mat3& m) {
  // Dynamic size on purpose: GCC 12 reports a false "maybe-uninitialized" in
  // the fixed-size 3x3 JacobiSVD at -O2.
  return Eigen::JacobiSVD<Eigen::MatrixXd>(Eigen::MatrixXd(m)).singularValues();
}

std::string format_direction(const Vec3& v) {
  // Components that print as zero are made exactly zero, so that no "-0.000" appears.
  const auto tidy = [](double x) { return std::abs(x) < 5e-4 ? 0.0 : x; };
  char buf[96];
  std::snprintf(buf, sizeof buf, "(%.3f, %.3f, %.3f)", tidy(v.x()), tidy(v.y()), tidy(v.z()));
  return buf;
}

std::string format_percent(double fraction) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.2g %%", 100.0 * fraction);
  return buf;
}

}  // namespace omega::calibration_detail
