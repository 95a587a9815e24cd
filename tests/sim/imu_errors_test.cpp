#include "omega/sim/imu_errors.hpp"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <stdexcept>
#include <vector>

#include "omega/sim/noise.hpp"

namespace omega::sim {
namespace {

TEST(ImuErrors, DensityMapsToSigmaThroughTheNoiseBandwidth) {
  // 400 ug/sqrt(Hz) over 500 Hz: 8.944 mg; 0.005 deg/s/sqrt(Hz) over 50 Hz: 0.0354 deg/s.
  EXPECT_NEAR(noise_sigma(kAccelNoiseDensity, 500.0) / kStandardGravity, 8.9443e-3, 1e-7);
  EXPECT_NEAR(noise_sigma(kGyroNoiseDensity, 50.0) * kRadToDeg, 0.035355, 1e-6);
  EXPECT_THROW((void)noise_sigma(kAccelNoiseDensity, 0.0), std::invalid_argument);
  // Behind the chip's DLPF (taken as one pole), capped at Nyquist.
  EXPECT_NEAR(dlpf_noise_bandwidth_hz(184.0, 1000.0), 289.03, 0.01);
  EXPECT_NEAR(dlpf_noise_bandwidth_hz(44.0, 1000.0), 69.115, 0.001);
  EXPECT_DOUBLE_EQ(dlpf_noise_bandwidth_hz(260.0, 100.0), 50.0);
  EXPECT_THROW((void)dlpf_noise_bandwidth_hz(0.0, 1000.0), std::invalid_argument);
  EXPECT_THROW((void)noise_sigma(-1.0, 10.0), std::invalid_argument);
}

struct Moments {
  Eigen::Matrix<double, 6, 1> mean = Eigen::Matrix<double, 6, 1>::Zero();
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 1> lag1 = Eigen::Matrix<double, 6, 1>::Zero();  ///< autocorrelation
  double within_one_sigma = 0.0;  ///< fraction of |z| < 1 over all channels
};

Moments noise_moments(const ImuErrorModel& model, int n, std::uint64_t index_step) {
  std::vector<Eigen::Matrix<double, 6, 1>> z(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    const ImuSample s =
        model.output(Vec3::Zero(), Vec3::Zero(), 0.0, static_cast<std::uint64_t>(k) * index_step);
    z[static_cast<std::size_t>(k)] << s.accel_mps2 / model.accel_sigma(),
        s.gyro_radps / model.gyro_sigma();
  }
  Moments m;
  for (const auto& v : z) m.mean += v / n;
  int inside = 0;
  for (std::size_t k = 0; k < z.size(); ++k) {
    const auto c = z[k] - m.mean;
    m.covariance += c * c.transpose() / (n - 1);
    if (k + 1 < z.size()) m.lag1 += c.cwiseProduct(z[k + 1] - m.mean) / (n - 1);
    for (int i = 0; i < 6; ++i) inside += std::abs(z[k][i]) < 1.0 ? 1 : 0;
  }
  m.lag1 = m.lag1.cwiseQuotient(m.covariance.diagonal());
  m.within_one_sigma = inside / (6.0 * n);
  return m;
}

TEST(ImuErrors, NoiseIsWhiteGaussianWithTheDatasheetDensity) {
  const int n = 40000;
  const ImuErrorModel model(ImuErrors::datasheet_noise(), 99, 500.0, 500.0);
  EXPECT_NEAR(model.accel_sigma(), 400e-6 * kStandardGravity * std::sqrt(500.0), 1e-15);
  EXPECT_NEAR(model.gyro_sigma(), 0.005 * kDegToRad * std::sqrt(500.0), 1e-15);
  const Moments m = noise_moments(model, n, 1'000'000);  // 1 kHz instants in ns
  const double se = 1.0 / std::sqrt(n);                  // 0.005
  for (int i = 0; i < 6; ++i) {
    EXPECT_NEAR(m.mean[i], 0.0, 4.0 * se) << "channel " << i;
    // The standard deviation's standard error is 1/sqrt(2n) = 0.35 %.
    EXPECT_NEAR(std::sqrt(m.covariance(i, i)), 1.0, 0.015) << "channel " << i;
    EXPECT_NEAR(m.lag1[i], 0.0, 4.0 * se) << "channel " << i;
    for (int j = 0; j < i; ++j) EXPECT_NEAR(m.covariance(i, j), 0.0, 4.0 * se);
  }
  // Gaussian: 68.27 % within one sigma (a uniform or wrong Box-Muller is far off).
  EXPECT_NEAR(m.within_one_sigma, 0.6827, 0.006);
}

TEST(ImuErrors, NoiseSigmaScalesWithTheSquareRootOfBandwidth) {
  // At 100 Hz (B = 50 Hz): 2.83 mg and 0.0354 deg/s per sample.
  const int n = 5000;
  const ImuErrorModel model(ImuErrors::datasheet_noise(), 7, 50.0, 50.0);
  double accel_sq = 0.0;
  double gyro_sq = 0.0;
  for (int k = 0; k < n; ++k) {
    const ImuSample s =
        model.output(Vec3::Zero(), Vec3::Zero(), 0.0, static_cast<std::uint64_t>(k) * 10'000'000);
    accel_sq += s.accel_mps2.squaredNorm() / 3.0;
    gyro_sq += s.gyro_radps.squaredNorm() / 3.0;
  }
  // Standard error of each RMS over 3n draws: 0.6 %.
  EXPECT_NEAR(std::sqrt(accel_sq / n) / kStandardGravity, 2.828e-3, 0.03 * 2.828e-3);
  EXPECT_NEAR(std::sqrt(gyro_sq / n) * kRadToDeg, 0.03536, 0.03 * 0.03536);
}

TEST(ImuErrors, AveragingNoiseShrinksItAsWhiteNoiseShould) {
  // Means of 100 samples have sigma / 10: no correlation between instants.
  const ImuErrorModel model(ImuErrors::datasheet_noise(), 5, 500.0, 500.0);
  const int blocks = 1000;
  double sum_sq = 0.0;
  std::uint64_t index = 0;
  for (int b = 0; b < blocks; ++b) {
    double mean = 0.0;
    for (int k = 0; k < 100; ++k, index += 1'000'000) {
      mean += model.output(Vec3::Zero(), Vec3::Zero(), 0.0, index).accel_mps2.x() / 100.0;
    }
    sum_sq += mean * mean;
  }
  // Standard error of that RMS over 1000 blocks: 2.2 %; correlated noise would be off by x10.
  EXPECT_NEAR(std::sqrt(sum_sq / blocks) / (model.accel_sigma() / 10.0), 1.0, 0.08);
}

TEST(ImuErrors, DeterministicErrorsFollowTheArticlesModel) {
  ImuErrors e;
  e.accel.scale = Vec3(1.01, 0.98, 1.002);
  e.accel.misalignment = misalignment_matrix(Vec3(0.01, -0.02, 0.005), Vec3(0.003, -0.001, 0.002));
  e.accel.bias = Vec3(0.05, -0.1, 0.2);
  e.gyro.scale = Vec3(0.99, 1.0, 1.03);
  e.gyro.bias = Vec3(0.01, 0.0, -0.02);
  const ImuErrorModel model(e, 1, 500.0, 500.0);
  EXPECT_EQ(model.accel_sigma(), 0.0);
  const Vec3 f(1.0, -9.0, 3.0);
  const Vec3 w(0.3, 0.2, -1.0);
  const ImuSample s = model.output(f, w, 12.0, 77);
  const Vec3 expected_a = e.accel.scale.asDiagonal() * e.accel.misalignment * f + e.accel.bias;
  EXPECT_LT((s.accel_mps2 - expected_a).norm(), 1e-14);
  EXPECT_LT((s.gyro_radps - (Vec3(0.297, 0.2, -1.03) + e.gyro.bias)).norm(), 1e-14);
  EXPECT_EQ(model.accel_mean(f, 12.0), s.accel_mps2);
}

TEST(ImuErrors, MisalignmentIsARotationTimesAUnitRowSkew) {
  const Vec3 r(0.02, -0.01, 0.03);
  const Mat3 rotation_only = misalignment_matrix(r, Vec3::Zero());
  EXPECT_LT((rotation_only * rotation_only.transpose() - Mat3::Identity()).norm(), 1e-15);
  EXPECT_LT(
      (rotation_only - Eigen::AngleAxisd(r.norm(), r.normalized()).toRotationMatrix().transpose())
          .norm(),
      1e-15);
  const Mat3 skewed = misalignment_matrix(Vec3::Zero(), Vec3(0.01, 0.02, -0.03));
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(skewed.row(i).norm(), 1.0, 1e-15);
  // The y axis leans 0.01 rad towards x; z leans towards x and y.
  EXPECT_NEAR(std::acos(skewed.row(0).dot(skewed.row(1))), kPi / 2.0 - 0.01, 1e-12);
  EXPECT_NEAR(std::asin(skewed(2, 0)), 0.02, 1e-12);
  EXPECT_NEAR(std::asin(skewed(2, 1)), -0.03, 1e-12);
}

TEST(ImuErrors, TemperatureDriftsAndMovesTheBias) {
  ImuErrors e;
  e.temperature = TemperatureModel{30.0, 40.0, 100.0, 25.0};
  e.accel.bias_per_degc = Vec3(1e-3, -2e-3, 0.0);
  e.gyro.bias_per_degc = Vec3(0.0, 0.0, 1e-4);
  const ImuErrorModel model(e, 1, 500.0, 500.0);
  EXPECT_DOUBLE_EQ(e.temperature.at(0.0), 30.0);
  EXPECT_NEAR(e.temperature.at(100.0), 40.0 - 10.0 / std::exp(1.0), 1e-12);
  EXPECT_NEAR(e.temperature.at(1e5), 40.0, 1e-9);
  const ImuSample s = model.output(Vec3::Zero(), Vec3::Zero(), 100.0, 0);
  const double dt = 40.0 - 10.0 / std::exp(1.0) - 25.0;
  EXPECT_NEAR(s.temperature_c, 25.0 + dt, 1e-12);
  EXPECT_LT((s.accel_mps2 - dt * e.accel.bias_per_degc).norm(), 1e-14);
  EXPECT_NEAR(s.gyro_radps.z(), dt * 1e-4, 1e-15);
  // Constant when tau <= 0.
  EXPECT_DOUBLE_EQ((TemperatureModel{31.0, 50.0, 0.0, 25.0}.at(1000.0)), 31.0);
}

TEST(ImuErrors, DrawnErrorsHaveTheRequestedSpread) {
  const ErrorSigmas sigmas = ErrorSigmas::residual_after_calibration();
  EXPECT_NEAR(sigmas.accel.bias, 0.005 * kStandardGravity, 1e-15);
  EXPECT_NEAR(sigmas.accel.misalignment_rad, 0.3 * kDegToRad, 1e-15);
  const int n = 4000;
  Vec3 bias_sq = Vec3::Zero();
  Vec3 scale_sq = Vec3::Zero();
  double rz_sq = 0.0;  // M(0, 1) = rotation z component (first order)
  double ry_sq = 0.0;  // M(0, 2) = -rotation y component
  for (int k = 0; k < n; ++k) {
    const ImuErrors e = draw_imu_errors(sigmas, static_cast<std::uint64_t>(k));
    bias_sq += e.accel.bias.cwiseAbs2();
    scale_sq += (e.accel.scale - Vec3::Ones()).cwiseAbs2();
    rz_sq += e.accel.misalignment(0, 1) * e.accel.misalignment(0, 1);
    ry_sq += e.accel.misalignment(0, 2) * e.accel.misalignment(0, 2);
    EXPECT_EQ(e.accel.noise_density, kAccelNoiseDensity);
  }
  // Standard error of a standard deviation from 4000 draws: 1.1 %.
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(std::sqrt(bias_sq[i] / n) / sigmas.accel.bias, 1.0, 0.05);
    EXPECT_NEAR(std::sqrt(scale_sq[i] / n) / 0.005, 1.0, 0.05);
  }
  EXPECT_NEAR(std::sqrt(rz_sq / n) / sigmas.accel.misalignment_rad, 1.0, 0.05);
  EXPECT_NEAR(std::sqrt(ry_sq / n) / sigmas.accel.misalignment_rad, 1.0, 0.05);
}

TEST(ImuErrors, DrawsAreReproducibleAndSeedDependent) {
  const ErrorSigmas sigmas = ErrorSigmas::uncalibrated();
  const ImuErrors a = draw_imu_errors(sigmas, 11);
  const ImuErrors b = draw_imu_errors(sigmas, 11);
  const ImuErrors c = draw_imu_errors(sigmas, 12);
  EXPECT_EQ(a.accel.bias, b.accel.bias);
  EXPECT_EQ(a.gyro.misalignment, b.gyro.misalignment);
  EXPECT_NE(a.accel.bias, c.accel.bias);
  const std::array<ImuErrors, 2> pair = draw_rig_errors(sigmas, 11);
  EXPECT_NE(pair[0].accel.bias, pair[1].accel.bias);
  EXPECT_GT((pair[0].accel.bias - pair[1].accel.bias).norm(), 1e-3);
}

TEST(Noise, NormalsArePureFunctionsOfSeedAndIndex) {
  const auto a = standard_normals(3, 1000);
  const auto b = standard_normals(3, 1000);
  const auto c = standard_normals(3, 1001);
  const auto d = standard_normals(4, 1000);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  EXPECT_NE(a, d);
  // mix_seed is a bijection of the key for a fixed seed.
  EXPECT_NE(mix_seed(1, 2), mix_seed(1, 3));
  EXPECT_NE(mix_seed(1, 2), mix_seed(2, 2));
}

}  // namespace
}  // namespace omega::sim
