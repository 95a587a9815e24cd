// Synthetic sensors and poses for the calibration tests: a known error model
// (scale, misalignment, bias) whose exact correction the fits must recover.
#pragma once

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <random>
#include <vector>

#include "omega/affine.hpp"
#include "omega/types.hpp"

namespace omega::test {

/// reading = transfer * truth + bias (method.md eq. 16-18, transfer = S_a M_a).
struct SensorModel {
  Mat3 transfer = Mat3::Identity();
  Vec3 bias = Vec3::Zero();

  [[nodiscard]] Vec3 read(const Vec3& truth) const { return transfer * truth + bias; }
  /// The exact correction: truth = transfer^-1 (reading - bias).
  [[nodiscard]] AffineMap correction() const {
    const Mat3 k = transfer.inverse();
    return AffineMap{k, -k * bias};
  }
};

/// Scale factors of a few percent and misalignment of about a degree, as an
/// MPU-9150 mounted by hand might show; different per call site via `variant`.
inline SensorModel example_sensor(double bias_scale, int variant = 0) {
  const double v = variant;
  const Mat3 scale = Vec3(1.021 + 0.01 * v, 0.968, 1.006 - 0.02 * v).asDiagonal();
  Mat3 misalignment;
  misalignment << 1.0, 0.012 + 0.003 * v, -0.019,  //
      -0.015, 1.0, 0.008 - 0.004 * v,              //
      0.011, -0.006, 1.0;
  return SensorModel{scale * misalignment, Vec3(0.031, -0.022, 0.045 + 0.01 * v) * bias_scale};
}

inline Mat3 rotation(const Vec3& axis, double angle_rad) {
  return Eigen::AngleAxisd(angle_rad, axis.normalized()).toRotationMatrix();
}

/// Gravity's specific force (m/s^2, +g "up") in the axes of a body with the
/// given orientation (body -> world).
inline Vec3 gravity_in_body(const Mat3& body_to_world, double g = kStandardGravity) {
  return body_to_world.transpose() * Vec3(0.0, 0.0, g);
}

/// n orientations uniformly distributed over SO(3), fixed by seed.
inline std::vector<Mat3> random_orientations(std::size_t n, std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<Mat3> out;
  for (std::size_t i = 0; i < n; ++i) {
    Eigen::Quaterniond q(normal(rng), normal(rng), normal(rng), normal(rng));
    out.push_back(q.normalized().toRotationMatrix());
  }
  return out;
}

inline Vec3 gaussian(std::mt19937_64& rng, double sigma) {
  std::normal_distribution<double> normal(0.0, sigma);
  return Vec3(normal(rng), normal(rng), normal(rng));
}

inline double max_abs_diff(const Mat3& a, const Mat3& b) {
  return (a - b).cwiseAbs().maxCoeff();
}
inline double max_abs_diff(const Vec3& a, const Vec3& b) {
  return (a - b).cwiseAbs().maxCoeff();
}

}  // namespace omega::test

namespace omega::test {

/// 1-sigma of each entry of a fitted map (K and c), to first order.
struct PredictedStd {
  Mat3 matrix = Mat3::Zero();
  Vec3 offset = Vec3::Zero();
};

/// Normal matrix sum_i [x_i; 1][x_i; 1]^T of a set of regressor vectors.
inline Eigen::Matrix4d normal_matrix(const std::vector<Vec3>& x) {
  Eigen::Matrix4d n = Eigen::Matrix4d::Zero();
  for (const Vec3& v : x) {
    const Eigen::Vector4d p(v.x(), v.y(), v.z(), 1.0);
    n += p * p.transpose();
  }
  return n;
}

/// Correction model (reference = [K | c] [reading; 1]): row i of [K | c] has
/// covariance row_variance(i) * (A A^T)^-1 when each target component has
/// variance row_variance(i).
inline PredictedStd correction_model_std(const std::vector<Vec3>& readings,
                                         const Vec3& row_variance) {
  const Eigen::Matrix4d inv = normal_matrix(readings).inverse();
  PredictedStd out;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out.matrix(i, j) = std::sqrt(row_variance(i) * inv(j, j));
    out.offset(i) = std::sqrt(row_variance(i) * inv(3, 3));
  }
  return out;
}

/// Sensor model (reading = [V | b0] [reference; 1], reading noise sigma per
/// component): propagates Cov(row of W) = sigma^2 (P P^T)^-1 through
/// K = V^-1, c = -V^-1 b0 with a numerical Jacobian.
inline PredictedStd sensor_model_std(const SensorModel& truth, const std::vector<Vec3>& references,
                                     double sigma) {
  using Vec12 = Eigen::Matrix<double, 12, 1>;
  const Eigen::Matrix4d row_cov = sigma * sigma * normal_matrix(references).inverse();
  const auto outputs = [](const Vec12& w) {
    Mat3 v;
    Vec3 b;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) v(i, j) = w(4 * i + j);
      b(i) = w(4 * i + 3);
    }
    const Mat3 k = v.inverse();
    const Vec3 c = -k * b;
    Vec12 o;
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) o(4 * i + j) = k(i, j);
      o(4 * i + 3) = c(i);
    }
    return o;
  };
  Vec12 w;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) w(4 * i + j) = truth.transfer(i, j);
    w(4 * i + 3) = truth.bias(i);
  }
  Eigen::Matrix<double, 12, 12> jacobian;
  constexpr double kStep = 1e-6;
  for (int p = 0; p < 12; ++p) {
    Vec12 up = w;
    Vec12 down = w;
    up(p) += kStep;
    down(p) -= kStep;
    jacobian.col(p) = (outputs(up) - outputs(down)) / (2.0 * kStep);
  }
  Eigen::Matrix<double, 12, 12> cov_w = Eigen::Matrix<double, 12, 12>::Zero();
  for (int i = 0; i < 3; ++i) cov_w.block<4, 4>(4 * i, 4 * i) = row_cov;
  const Eigen::Matrix<double, 12, 12> cov_o = jacobian * cov_w * jacobian.transpose();
  PredictedStd out;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) out.matrix(i, j) = std::sqrt(cov_o(4 * i + j, 4 * i + j));
    out.offset(i) = std::sqrt(cov_o(4 * i + 3, 4 * i + 3));
  }
  return out;
}

/// Accumulates fit errors normalised by their predicted 1-sigma over many
/// trials: their RMS should be 1 and none should be far out.
struct NormalisedErrors {
  double sum_sq = 0.0;
  double max_abs = 0.0;
  int count = 0;

  void add(const AffineMap& fitted, const AffineMap& truth, const PredictedStd& sd) {
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j)
        push((fitted.matrix(i, j) - truth.matrix(i, j)) / sd.matrix(i, j));
      push((fitted.offset(i) - truth.offset(i)) / sd.offset(i));
    }
  }
  void push(double z) {
    sum_sq += z * z;
    max_abs = std::max(max_abs, std::abs(z));
    ++count;
  }
  [[nodiscard]] double rms() const { return std::sqrt(sum_sq / count); }
};

}  // namespace omega::test
