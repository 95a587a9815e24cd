// The general least-squares fit and six-position (method.md section 3): exact
// recovery of a known sensor error without noise, scatter matching the noise
// with it, and refusals that say why.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "calibration_test_support.hpp"
#include "omega/calibration.hpp"

namespace omega {
namespace {

using test::example_sensor;
using test::max_abs_diff;
using test::SensorModel;
using ::testing::AllOf;
using ::testing::HasSubstr;

SixPositionReadings six_position_readings(const SensorModel& sensor, double magnitude) {
  return SixPositionReadings{
      sensor.read(Vec3::UnitX() * magnitude), sensor.read(-Vec3::UnitX() * magnitude),
      sensor.read(Vec3::UnitY() * magnitude), sensor.read(-Vec3::UnitY() * magnitude),
      sensor.read(Vec3::UnitZ() * magnitude), sensor.read(-Vec3::UnitZ() * magnitude)};
}

std::vector<Vec3> six_position_references(double magnitude) {
  return {Vec3::UnitX() * magnitude,  -Vec3::UnitX() * magnitude, Vec3::UnitY() * magnitude,
          -Vec3::UnitY() * magnitude, Vec3::UnitZ() * magnitude,  -Vec3::UnitZ() * magnitude};
}

std::vector<Vec3> gravity_poses(std::size_t n, std::uint64_t seed) {
  std::vector<Vec3> out;
  for (const Mat3& r : test::random_orientations(n, seed)) out.push_back(test::gravity_in_body(r));
  return out;
}

// Message of the CalibrationError a call throws ("" if it does not throw).
template <typename F>
std::string refusal(F&& call) {
  try {
    call();
  } catch (const CalibrationError& e) {
    return e.what();
  }
  return "";
}

// ---- Without noise: the known scale, misalignment and bias come back exactly.

TEST(SixPositionAccel, RecoversScaleMisalignmentAndBiasWithoutNoise) {
  const SensorModel sensor = example_sensor(kStandardGravity);  // biases of 0.2-0.4 m/s^2
  const CalibrationFit fit =
      fit_six_position_accel(six_position_readings(sensor, kStandardGravity));
  const AffineMap truth = sensor.correction();
  EXPECT_LT(max_abs_diff(fit.map.matrix, truth.matrix), 1e-9);
  EXPECT_LT(max_abs_diff(fit.map.offset, truth.offset), 1e-9);
  // The sensor model itself, W = [V | b0] of eq. 25.
  EXPECT_LT(max_abs_diff(Mat3(fit.map.matrix.inverse()), sensor.transfer), 1e-9);
  EXPECT_LT(max_abs_diff(Vec3(-fit.map.matrix.inverse() * fit.map.offset), sensor.bias), 1e-9);
  EXPECT_LT(fit.report.rms_residual, 1e-12);
  ASSERT_EQ(fit.report.pose_residuals.size(), 6u);
  EXPECT_EQ(fit.report.method, CalibrationMethod::kSixPosition);
  // A perfect six-position set: design singular values sqrt(2) (x3) and sqrt(6).
  EXPECT_NEAR(fit.report.condition_number, std::sqrt(3.0), 1e-12);
}

TEST(SixPositionAccel, CorrectsAsVInverseOfReadingMinusBiasNotTheArticlesEq26) {
  const SensorModel sensor = example_sensor(kStandardGravity);
  const CalibrationFit fit =
      fit_six_position_accel(six_position_readings(sensor, kStandardGravity));
  const Vec3 truth(3.1, -7.4, 5.2);
  const Vec3 reading = sensor.read(truth);
  EXPECT_LT(max_abs_diff(fit.map.apply(reading), truth), 1e-9);
  // eq. 26 as printed, V^-1 A - b0, is off by about |b0 - V^-1 b0| here:
  // the test above would catch an implementation of it.
  const Mat3 v = fit.map.matrix.inverse();
  const Vec3 b0 = -v * fit.map.offset;
  const Vec3 eq26 = v.inverse() * reading - b0;
  EXPECT_GT((eq26 - truth).norm(), 0.01);
}

TEST(SixPositionAccel, LocalGravityScalesTheReferences) {
  const double local_g = 9.8123;
  const SensorModel sensor = example_sensor(kStandardGravity, 1);
  const CalibrationFit fit =
      fit_six_position_accel(six_position_readings(sensor, local_g), local_g);
  EXPECT_LT(max_abs_diff(fit.map.matrix, sensor.correction().matrix), 1e-9);
  EXPECT_LT(max_abs_diff(fit.map.offset, sensor.correction().offset), 1e-9);
}

TEST(SixPositionGyro, RecoversScaleMisalignmentAndBiasWithoutNoise) {
  const double rate = 90.0 * kDegToRad;               // turntable at 90 degrees/s
  const SensorModel sensor = example_sensor(0.5, 2);  // biases of 0.01-0.03 rad/s
  const CalibrationFit fit = fit_six_position_gyro(six_position_readings(sensor, rate), rate);
  EXPECT_LT(max_abs_diff(fit.map.matrix, sensor.correction().matrix), 1e-9);
  EXPECT_LT(max_abs_diff(fit.map.offset, sensor.correction().offset), 1e-9);
  EXPECT_LT(fit.report.rms_residual, 1e-12);
  EXPECT_NEAR(fit.report.condition_number, std::sqrt(3.0), 1e-12);
}

TEST(FitAffine, BothModelsRecoverTheSensorFromArbitraryGravityPoses) {
  const SensorModel sensor = example_sensor(kStandardGravity, 1);
  const std::vector<Vec3> refs = gravity_poses(12, 7);
  std::vector<Vec3> reads;
  for (const Vec3& r : refs) reads.push_back(sensor.read(r));
  for (const FitModel model : {FitModel::kSensorModel, FitModel::kCorrectionModel}) {
    SCOPED_TRACE(model == FitModel::kSensorModel ? "sensor model" : "correction model");
    const CalibrationFit fit = fit_affine(refs, reads, model);
    EXPECT_LT(max_abs_diff(fit.map.matrix, sensor.correction().matrix), 1e-9);
    EXPECT_LT(max_abs_diff(fit.map.offset, sensor.correction().offset), 1e-9);
    EXPECT_LT(fit.report.rms_residual, 1e-12);
    EXPECT_GT(fit.report.condition_number, 1.0);
    EXPECT_LT(fit.report.condition_number, 10.0);
  }
  EXPECT_EQ(fit_affine(refs, reads, FitModel::kSensorModel).report.method,
            CalibrationMethod::kGeneralSensorModel);
  EXPECT_EQ(fit_affine(refs, reads, FitModel::kCorrectionModel).report.method,
            CalibrationMethod::kGeneralCorrectionModel);
}

TEST(FitAffine, ConditionNumberDoesNotDependOnTheUnit) {
  const SensorModel sensor = example_sensor(1.0, 1);
  const std::vector<Vec3> refs = gravity_poses(8, 11);
  std::vector<Vec3> refs_g;
  std::vector<Vec3> reads;
  std::vector<Vec3> reads_g;
  for (const Vec3& r : refs) {
    reads.push_back(sensor.read(r));
    refs_g.push_back(r / kStandardGravity);
    reads_g.push_back(reads.back() / kStandardGravity);
  }
  const CalibrationFit si = fit_affine(refs, reads, FitModel::kSensorModel);
  const CalibrationFit g = fit_affine(refs_g, reads_g, FitModel::kSensorModel);
  EXPECT_NEAR(si.report.condition_number, g.report.condition_number, 1e-9);
  EXPECT_LT(max_abs_diff(si.map.matrix, g.map.matrix), 1e-12);
  EXPECT_LT(max_abs_diff(si.map.offset, Vec3(g.map.offset * kStandardGravity)), 1e-12);
}

// ---- With noise: the scatter of the fitted map is what the noise predicts.

TEST(SixPositionAccel, ScatterWithNoiseMatchesThePredictionFromTheNoise) {
  // 0.2 mg per axis: an MPU-9150 (400 ug/sqrt(Hz)) averaged over 500 samples.
  const double sigma = 0.2e-3 * kStandardGravity;
  const SensorModel sensor = example_sensor(kStandardGravity);
  const test::PredictedStd sd =
      test::sensor_model_std(sensor, six_position_references(kStandardGravity), sigma);
  // Sanity of the prediction: about sigma / (sqrt(2) g) for K, sigma / sqrt(6) for c.
  EXPECT_NEAR(sd.matrix(0, 0), sigma / (std::sqrt(2.0) * kStandardGravity),
              0.1 * sigma / kStandardGravity);
  EXPECT_NEAR(sd.offset(0), sigma / std::sqrt(6.0), 0.1 * sigma);

  std::mt19937_64 rng(20240501);
  test::NormalisedErrors errors;
  double residual_sq = 0.0;
  constexpr int kTrials = 400;
  for (int t = 0; t < kTrials; ++t) {
    SixPositionReadings r = six_position_readings(sensor, kStandardGravity);
    for (Vec3* v : {&r.plus_x, &r.minus_x, &r.plus_y, &r.minus_y, &r.plus_z, &r.minus_z}) {
      *v += test::gaussian(rng, sigma);
    }
    const CalibrationFit fit = fit_six_position_accel(r);
    errors.add(fit.map, sensor.correction(), sd);
    residual_sq += fit.report.rms_residual * fit.report.rms_residual;
  }
  EXPECT_NEAR(errors.rms(), 1.0, 0.08);
  EXPECT_LT(errors.max_abs, 5.0);
  // E[rms^2] = (N - 4) / N * sigma^2 * |K|_F^2 for the corrected residuals.
  const double k_fro_sq = sensor.correction().matrix.squaredNorm();
  const double expected = (6.0 - 4.0) / 6.0 * sigma * sigma * k_fro_sq;
  EXPECT_NEAR(residual_sq / kTrials / expected, 1.0, 0.1);
}

TEST(FitAffine, ManyNoisyPosesStayWithinFiveSigmaOfTheTruth) {
  const double sigma = 0.5e-3 * kStandardGravity;
  const SensorModel sensor = example_sensor(kStandardGravity, 2);
  const std::vector<Vec3> refs = gravity_poses(30, 3);
  std::mt19937_64 rng(99);
  std::vector<Vec3> reads;
  for (const Vec3& r : refs) reads.push_back(sensor.read(r) + test::gaussian(rng, sigma));

  const CalibrationFit fit = fit_affine(refs, reads, FitModel::kSensorModel);
  const test::PredictedStd sd = test::sensor_model_std(sensor, refs, sigma);
  const AffineMap truth = sensor.correction();
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) {
      EXPECT_LT(std::abs(fit.map.matrix(i, j) - truth.matrix(i, j)), 5.0 * sd.matrix(i, j))
          << i << "," << j;
    }
    EXPECT_LT(std::abs(fit.map.offset(i) - truth.offset(i)), 5.0 * sd.offset(i)) << i;
  }
  // 30 poses, 12 parameters: 78 degrees of freedom, so the residual estimates
  // sigma to about 8 %.
  const double expected_rms = sigma * std::sqrt((30.0 - 4.0) / 30.0 * truth.matrix.squaredNorm());
  EXPECT_NEAR(fit.report.rms_residual / expected_rms, 1.0, 0.3);
}

TEST(FitAffine, CorrectionModelScatterWithNoiseMatchesThePrediction) {
  const double sigma = 0.3e-3 * kStandardGravity;
  const SensorModel sensor = example_sensor(kStandardGravity, 1);
  const std::vector<Vec3> refs = gravity_poses(10, 5);
  std::vector<Vec3> clean;
  for (const Vec3& r : refs) clean.push_back(sensor.read(r));
  // Noise in the readings acts on the targets through K: row i's variance is
  // sigma^2 * |K row i|^2.
  const Mat3 k = sensor.correction().matrix;
  const Vec3 row_variance = sigma * sigma * k.rowwise().squaredNorm();
  const test::PredictedStd sd = test::correction_model_std(clean, row_variance);

  std::mt19937_64 rng(4242);
  test::NormalisedErrors errors;
  for (int t = 0; t < 300; ++t) {
    std::vector<Vec3> reads = clean;
    for (Vec3& r : reads) r += test::gaussian(rng, sigma);
    errors.add(fit_affine(refs, reads, FitModel::kCorrectionModel).map, sensor.correction(), sd);
  }
  EXPECT_NEAR(errors.rms(), 1.0, 0.1);
  EXPECT_LT(errors.max_abs, 5.0);
}

// ---- Refusals: each says what is wrong and which pose to add.

TEST(FitAffineRefuses, MismatchedSizes) {
  const std::vector<Vec3> refs = six_position_references(kStandardGravity);
  const std::vector<Vec3> reads(refs.begin(), refs.end() - 1);
  EXPECT_THAT(refusal([&] { (void)fit_affine(refs, reads, FitModel::kSensorModel); }),
              AllOf(HasSubstr("6 references but 5 readings"), HasSubstr("one of each per pose")));
}

TEST(FitAffineRefuses, NoPoses) {
  EXPECT_THAT(refusal([] { (void)fit_affine({}, {}, FitModel::kSensorModel); }),
              AllOf(HasSubstr("no poses given"), HasSubstr("at least 4 poses spanning 3-D")));
}

TEST(FitAffineRefuses, FewerThanFourPosesAndNamesTheMissingDirection) {
  const std::vector<Vec3> refs{Vec3(kStandardGravity, 0, 0), Vec3(-kStandardGravity, 0, 0),
                               Vec3(0, kStandardGravity, 0)};
  const std::string msg = refusal([&] { (void)fit_affine(refs, refs, FitModel::kSensorModel); });
  EXPECT_THAT(msg, AllOf(HasSubstr("general-sensor-model fit: 3 poses given, at least 4"),
                         HasSubstr("do not vary along (0.000, 0.000, 1.000)"),
                         HasSubstr("Add a pose whose reference has a large component along "
                                   "(0.000, 0.000, 1.000)")));
}

TEST(FitAffineRefuses, NonFiniteInputNamingThePose) {
  std::vector<Vec3> refs = six_position_references(kStandardGravity);
  std::vector<Vec3> reads = refs;
  reads[2].y() = std::nan("");
  EXPECT_THAT(refusal([&] { (void)fit_affine(refs, reads, FitModel::kSensorModel); }),
              AllOf(HasSubstr("pose 3: the reading (0, nan, 0) is not finite"),
                    HasSubstr("Measure pose 3 again")));
  reads[2].y() = 0.0;
  refs[5].x() = INFINITY;
  EXPECT_THAT(refusal([&] { (void)fit_affine(refs, reads, FitModel::kCorrectionModel); }),
              HasSubstr("pose 6: the reference (inf, 0, -9.80665) is not finite"));
}

TEST(FitAffineRefuses, PlanarReferencesAndSaysWhichPoseToAdd) {
  // Eight poses, all with the sensor's Z axis horizontal: Z is never observed.
  std::vector<Vec3> refs;
  for (int k = 0; k < 8; ++k) {
    const double a = k * kPi / 4.0;
    refs.emplace_back(kStandardGravity * std::cos(a), kStandardGravity * std::sin(a), 0.0);
  }
  const std::string msg = refusal([&] { (void)fit_affine(refs, refs, FitModel::kSensorModel); });
  EXPECT_THAT(msg, AllOf(HasSubstr("in the 8 poses, the references lie in a plane"),
                         HasSubstr("along (0.000, 0.000, 1.000) they vary by only"),
                         HasSubstr("at least 1 % is needed"),
                         HasSubstr("Add a pose whose reference has a large component along "
                                   "(0.000, 0.000, 1.000)")));
}

TEST(FitAffineRefuses, CollinearAndIdenticalPoses) {
  const std::vector<Vec3> line{Vec3(kStandardGravity, 0, 0), Vec3(-kStandardGravity, 0, 0),
                               Vec3(kStandardGravity, 0, 0), Vec3(-kStandardGravity, 0, 0)};
  EXPECT_THAT(refusal([&] { (void)fit_affine(line, line, FitModel::kSensorModel); }),
              AllOf(HasSubstr("lie on a line along (1.000, 0.000, 0.000)"),
                    HasSubstr("(0.000, 1.000, 0.000) and (0.000, 0.000, 1.000)")));
  const std::vector<Vec3> same(5, Vec3(0, 0, kStandardGravity));
  EXPECT_THAT(refusal([&] { (void)fit_affine(same, same, FitModel::kCorrectionModel); }),
              AllOf(HasSubstr("in all 5 poses, the readings are the same"),
                    HasSubstr("the poses do not differ")));
}

TEST(FitAffineRefuses, NoisyReadingsThatOnlyVaryInAPlane) {
  // Correction model: the readings are the regressors. Poses all in the X-Y
  // plane, with 0.2 mg of noise: the noise alone is no observation of Z.
  std::mt19937_64 rng(8);
  std::vector<Vec3> refs;
  std::vector<Vec3> reads;
  for (int k = 0; k < 8; ++k) {
    const double a = k * kPi / 4.0;
    refs.emplace_back(kStandardGravity * std::cos(a), kStandardGravity * std::sin(a), 0.0);
    reads.push_back(refs.back() + test::gaussian(rng, 0.2e-3 * kStandardGravity));
  }
  EXPECT_THAT(refusal([&] { (void)fit_affine(refs, reads, FitModel::kCorrectionModel); }),
              AllOf(HasSubstr("in the 8 poses, the readings lie in a plane"),
                    HasSubstr("Add a pose whose reading varies along")));
}

TEST(SixPositionRefuses, AStuckChannel) {
  const SensorModel sensor = example_sensor(kStandardGravity);
  SixPositionReadings r = six_position_readings(sensor, kStandardGravity);
  for (Vec3* v : {&r.plus_x, &r.minus_x, &r.plus_y, &r.minus_y, &r.plus_z, &r.minus_z}) {
    v->y() = 0.31;  // the Y channel reads the same whatever the pose
  }
  EXPECT_THAT(refusal([&] { (void)fit_six_position_accel(r); }),
              AllOf(HasSubstr("six-position fit: in the 6 poses, the readings lie in a plane"),
                    HasSubstr("the sensor does not respond along (0.000, 1.000, 0.000)"),
                    HasSubstr("dead, stuck or saturated")));
}

TEST(SixPositionRefuses, ANonPositiveTableRateOrGravity) {
  const SixPositionReadings r = six_position_readings(example_sensor(0.1), 1.0);
  EXPECT_THAT(refusal([&] { (void)fit_six_position_gyro(r, 0.0); }),
              HasSubstr("turntable rate must be a positive finite value in rad/s"));
  EXPECT_THAT(refusal([&] { (void)fit_six_position_gyro(r, -1.0); }),
              HasSubstr("Give its magnitude"));
  EXPECT_THAT(refusal([&] { (void)fit_six_position_accel(r, std::nan("")); }),
              HasSubstr("gravity must be a positive finite value in m/s^2"));
}

}  // namespace
}  // namespace omega
