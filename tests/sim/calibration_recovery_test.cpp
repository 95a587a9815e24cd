// The calibration routines against the simulator: errors injected with the
// MPU-9150 error model, poses simulated as an operator would take them (rig
// held still or turned on a table, 500 noisy samples averaged per pose, as the
// article did), and the injected errors recovered within what the noise allows.
//
// Every tolerance is derived from the noise: the standard error of a pose
// average is sigma / sqrt(500), with sigma = density * sqrt(fs / 2); each
// fitted parameter's standard error follows from the least-squares design.
// Each test checks that every recovered parameter lies within 4.5 standard
// errors, AND that the pooled RMS of the normalised errors is close to 1, so a
// tolerance that is too loose (or noise that is not what it claims) fails too.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include "omega/calibration.hpp"
#include "omega/sim/poses.hpp"

namespace omega::sim {
namespace {

constexpr std::size_t kSamplesPerPose = 500;
constexpr double kRateHz = 100.0;
constexpr std::uint64_t kSeeds = 6;
constexpr double kMaxNormalisedError = 4.5;

using Mat4 = Eigen::Matrix4d;

PairGeneratorConfig pose_config(std::uint64_t seed) {
  PairGeneratorConfig c;
  c.sample_rate_hz = kRateHz;
  c.noise_seed = seed;
  c.accel_range = AccelRange::k2g;
  c.gyro_range = GyroRange::k250dps;
  return c;
}

double accel_sigma_of_mean() {
  return noise_sigma(kAccelNoiseDensity, kRateHz / 2.0) / std::sqrt(double{kSamplesPerPose});
}
double gyro_sigma_of_mean() {
  return noise_sigma(kGyroNoiseDensity, kRateHz / 2.0) / std::sqrt(double{kSamplesPerPose});
}

Rig compact_rig() {
  Rig rig;
  rig.sensors[0].position = Vec3(0.05, 0.0, 0.0);
  rig.sensors[1].position = Vec3(0.15, 0.02, 0.0);
  return rig;
}

/// (X^T X)^-1 for the design rows [x_k^T, 1]: the parameter covariance per
/// unit noise of a correction-model fit.
Mat4 design_inverse(const std::vector<Vec3>& regressors) {
  Mat4 xtx = Mat4::Zero();
  for (const Vec3& x : regressors) {
    const Eigen::Vector4d row(x.x(), x.y(), x.z(), 1.0);
    xtx += row * row.transpose();
  }
  return xtx.inverse();
}

/// Collects normalised errors z = error / standard error.
class Normalised {
 public:
  void add(double z) {
    EXPECT_LT(std::abs(z), kMaxNormalisedError);
    sum_sq_ += z * z;
    ++n_;
  }
  [[nodiscard]] double rms() const { return std::sqrt(sum_sq_ / n_); }
  [[nodiscard]] int count() const { return n_; }
  /// Puts the pooled RMS into the test's XML record, to see how tight it is.
  void record(const char* key) const {
    ::testing::Test::RecordProperty(key, std::to_string(rms()));
  }

 private:
  double sum_sq_ = 0.0;
  int n_ = 0;
};

SixPositionReadings six_readings(const std::array<PoseAverage, 6>& poses, std::size_t sensor,
                                 bool gyro) {
  const auto pick = [&](std::size_t k) {
    return gyro ? poses[k].gyro[sensor] : poses[k].accel[sensor];
  };
  return {pick(0), pick(1), pick(2), pick(3), pick(4), pick(5)};
}

TEST(CalibrationRecovery, SixPositionAccelerometer) {
  // Eq. (25): V column j = (U+j - U-j) / 2g and b0 = mean of the six, so the
  // standard errors are sigma_m / (sqrt(2) g) for V and sigma_m / sqrt(6) for b0.
  const double sigma_m = accel_sigma_of_mean();
  const double se_gain = sigma_m / (std::sqrt(2.0) * kStandardGravity);
  const double se_bias = sigma_m / std::sqrt(6.0);
  Normalised gain_errors;
  Normalised bias_errors;
  double residual_sq = 0.0;
  int fits = 0;
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    const auto errors = draw_rig_errors(ErrorSigmas::uncalibrated(), seed);
    const std::array<Quat, 6> orientations = six_position_orientations();
    std::array<PoseAverage, 6> poses;
    for (std::size_t k = 0; k < 6; ++k) {
      poses[k] = average_static_pose(compact_rig(), errors, orientations[k], kSamplesPerPose,
                                     pose_config(seed), k);
    }
    for (std::size_t i = 0; i < 2; ++i) {
      const Mat3 gain = errors[i].accel.gain();
      const Vec3 bias = errors[i].accel.bias;
      // The injected errors are far above what the test can resolve.
      ASSERT_GT((gain - Mat3::Identity()).cwiseAbs().maxCoeff(), 100.0 * se_gain);
      const CalibrationFit fit = fit_six_position_accel(six_readings(poses, i, false));
      EXPECT_EQ(fit.report.method, CalibrationMethod::kSixPosition);
      const Mat3 left = fit.map.matrix * gain - Mat3::Identity();  // K S M - I
      const Vec3 offset = fit.map.matrix * bias + fit.map.offset;  // K b + c
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) gain_errors.add(left(r, c) / se_gain);
        bias_errors.add(offset[r] / se_bias);
      }
      residual_sq += fit.report.rms_residual * fit.report.rms_residual;
      ++fits;
    }
  }
  gain_errors.record("gain_errors");
  EXPECT_NEAR(gain_errors.rms(), 1.0, 0.25) << gain_errors.count() << " gain entries";
  bias_errors.record("bias_errors");
  EXPECT_NEAR(bias_errors.rms(), 1.0, 0.35) << bias_errors.count() << " bias components";
  // Leverage 2/3 per pose leaves sigma_m^2 / 3 per residual component, so the
  // reported RMS residual should be sigma_m itself.
  EXPECT_NEAR(std::sqrt(residual_sq / fits) / sigma_m, 1.0, 0.3);
}

TEST(CalibrationRecovery, SixPositionGyroOnATurntable) {
  const double rate = 100.0 * kDegToRad;
  const double sigma_m = gyro_sigma_of_mean();
  const double se_gain = sigma_m / (std::sqrt(2.0) * rate);
  const double se_bias = sigma_m / std::sqrt(6.0);
  Normalised gain_errors;
  Normalised bias_errors;
  const std::array<Vec3, 6> up = {Vec3::UnitX(),  -Vec3::UnitX(), Vec3::UnitY(),
                                  -Vec3::UnitY(), Vec3::UnitZ(),  -Vec3::UnitZ()};
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    const auto errors = draw_rig_errors(ErrorSigmas::uncalibrated(), 100 + seed);
    std::array<PoseAverage, 6> poses;
    for (std::size_t k = 0; k < 6; ++k) {
      poses[k] = average_turntable_pose(compact_rig(), errors, up[k], rate, kSamplesPerPose,
                                        pose_config(seed), k);
    }
    for (std::size_t i = 0; i < 2; ++i) {
      const Mat3 gain = errors[i].gyro.gain();
      ASSERT_GT(errors[i].gyro.bias.cwiseAbs().maxCoeff(), 100.0 * se_bias);
      const CalibrationFit fit = fit_six_position_gyro(six_readings(poses, i, true), rate);
      const Mat3 left = fit.map.matrix * gain - Mat3::Identity();
      const Vec3 offset = fit.map.matrix * errors[i].gyro.bias + fit.map.offset;
      for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) gain_errors.add(left(r, c) / se_gain);
        bias_errors.add(offset[r] / se_bias);
      }
    }
  }
  gain_errors.record("gain_errors");
  EXPECT_NEAR(gain_errors.rms(), 1.0, 0.25);
  bias_errors.record("bias_errors");
  EXPECT_NEAR(bias_errors.rms(), 1.0, 0.35);
}

TEST(CalibrationRecovery, RelativeCalibrationTakesSensor2IntoSensor1Axes) {
  // Both chips uncalibrated, sensor 2 also mounted 3 degrees off; twelve static
  // poses in random orientations nobody measured. With A_i = G_i f_i + b_i and
  // f_2 = mount^T f, the map is K = G1 mount G2^-1, c = b1 - K b2.
  const double sigma_m = accel_sigma_of_mean();
  const std::size_t pose_count = 12;
  Normalised parameter_errors;
  Normalised fresh_pose_errors;
  double residual_sq = 0.0;
  double expected_residual_sq = 0.0;
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    const auto errors = draw_rig_errors(ErrorSigmas::uncalibrated(), 200 + seed);
    Rig rig = compact_rig();
    const Mat3 mount =
        Eigen::AngleAxisd(3.0 * kDegToRad, Vec3(0.3, -0.5, 0.8).normalized()).toRotationMatrix();
    rig.sensors[1].body_from_sensor = mount;
    const Mat3 k_true = errors[0].accel.gain() * mount * errors[1].accel.gain().inverse();
    const Vec3 c_true = errors[0].accel.bias - k_true * errors[1].accel.bias;

    const std::vector<Quat> orientations = random_orientations(pose_count + 1, seed);
    std::vector<Vec3> s1;
    std::vector<Vec3> s2;
    for (std::size_t k = 0; k < pose_count; ++k) {
      const PoseAverage avg =
          average_static_pose(rig, errors, orientations[k], kSamplesPerPose, pose_config(seed), k);
      s1.push_back(avg.accel[0]);
      s2.push_back(avg.accel[1]);
    }
    const CalibrationFit fit = fit_relative_accel(s1, s2);
    EXPECT_EQ(fit.report.method, CalibrationMethod::kRelative);
    ASSERT_GT((k_true - Mat3::Identity()).cwiseAbs().maxCoeff(), 0.01);

    // Row r's regression noise: sensor 1's own, plus sensor 2's carried by K.
    const Mat4 dinv = design_inverse(s2);
    for (int r = 0; r < 3; ++r) {
      const double sigma_row = sigma_m * std::sqrt(1.0 + k_true.row(r).squaredNorm());
      for (int c = 0; c < 3; ++c) {
        parameter_errors.add((fit.map.matrix(r, c) - k_true(r, c)) /
                             (sigma_row * std::sqrt(dinv(c, c))));
      }
      parameter_errors.add((fit.map.offset[r] - c_true[r]) / (sigma_row * std::sqrt(dinv(3, 3))));
      expected_residual_sq += sigma_row * sigma_row * (pose_count - 4.0) / pose_count;
    }
    residual_sq += fit.report.rms_residual * fit.report.rms_residual;

    // In use: at a new pose, mapped sensor 2 agrees with sensor 1 to the noise.
    const PoseAverage fresh = average_static_pose(rig, errors, orientations[pose_count],
                                                  kSamplesPerPose, pose_config(seed), 99);
    const Vec3 mismatch = fit.map.apply(fresh.accel[1]) - fresh.accel[0];
    const Eigen::Vector4d x(fresh.accel[1].x(), fresh.accel[1].y(), fresh.accel[1].z(), 1.0);
    const double leverage = x.dot(dinv * x);
    for (int r = 0; r < 3; ++r) {
      const double sigma_row = sigma_m * std::sqrt(1.0 + k_true.row(r).squaredNorm());
      fresh_pose_errors.add(mismatch[r] / (sigma_row * std::sqrt(1.0 + leverage)));
    }
  }
  parameter_errors.record("parameter_errors");
  EXPECT_NEAR(parameter_errors.rms(), 1.0, 0.25) << parameter_errors.count() << " parameters";
  fresh_pose_errors.record("fresh_pose_errors");
  EXPECT_NEAR(fresh_pose_errors.rms(), 1.0, 0.5) << fresh_pose_errors.count() << " components";
  EXPECT_NEAR(std::sqrt(residual_sq / expected_residual_sq), 1.0, 0.25);
}

TEST(CalibrationRecovery, ArticleInPlaneMethodOnTheSimulatedArm) {
  // The article's five arm angles (section 7), the arm held still at each:
  // the simulator's pendulum axes and the calibration's in-plane references
  // must agree, and the fit must map every in-plane specific force back.
  const double sigma_m = accel_sigma_of_mean();
  Normalised in_plane_errors;
  for (std::uint64_t seed = 1; seed <= kSeeds; ++seed) {
    const auto errors = draw_rig_errors(ErrorSigmas::uncalibrated(), 300 + seed);
    const Rig rig = article_rig(0.533);
    std::vector<Vec3> references;
    std::array<std::vector<Vec3>, 2> readings;
    for (std::size_t k = 0; k < kArticleArmAnglesDeg.size(); ++k) {
      const double angle = kArticleArmAnglesDeg[k] * kDegToRad;
      const Quat arm(Eigen::AngleAxisd(angle - kPi / 2.0, Vec3::UnitY()));
      const PoseAverage avg =
          average_static_pose(rig, errors, arm, kSamplesPerPose, pose_config(seed), k);
      references.push_back(in_plane_reference_mps2(angle));
      ASSERT_LT((avg.accel_truth[0] - references.back()).norm(), 1e-12);
      ASSERT_LT((avg.accel_truth[1] - references.back()).norm(), 1e-12);
      for (std::size_t i = 0; i < 2; ++i) readings[i].push_back(avg.accel[i]);
    }
    for (std::size_t i = 0; i < 2; ++i) {
      const CalibrationFit fit = fit_in_plane(references, readings[i]);
      EXPECT_EQ(fit.map.matrix.row(1).norm(), 0.0);  // the Y axis is discarded
      EXPECT_EQ(fit.map.offset.y(), 0.0);
      // Only errors in the readings: row r's noise is sigma_m |K_r|.
      const Mat4 dinv = design_inverse(readings[i]);
      const ImuErrorModel model(errors[i], 0, 1.0, 1.0);
      for (const double deg : {-45.0, -40.0, -15.0, 0.0, 10.0, 35.0, 45.0}) {
        const Vec3 f = in_plane_reference_mps2(deg * kDegToRad);
        const Vec3 reading = model.accel_mean(f, 0.0);  // what the chip reads on average
        const Vec3 corrected = fit.map.apply(reading);
        const Eigen::Vector4d x(reading.x(), reading.y(), reading.z(), 1.0);
        const double leverage = x.dot(dinv * x);
        for (const int r : {0, 2}) {
          const double se = sigma_m * fit.map.matrix.row(r).norm() * std::sqrt(leverage);
          in_plane_errors.add((corrected[r] - f[r]) / se);
        }
      }
    }
  }
  // Seven test angles share one fit per sensor, so these are correlated:
  // only a loose check on their spread.
  in_plane_errors.record("in_plane_errors");
  EXPECT_NEAR(in_plane_errors.rms(), 1.0, 0.5) << in_plane_errors.count() << " components";
}

}  // namespace
}  // namespace omega::sim
