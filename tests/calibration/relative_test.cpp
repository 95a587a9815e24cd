// Relative calibration: sensor 2 into sensor 1's axes from static poses in
// unknown orientations, using only that both see the same specific force.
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

// Sensor 2 as seen from sensor 1's axes: a 2.5 degree mounting rotation on top
// of its own scale, misalignment and bias.
SensorModel sensor2_in_sensor1_axes() {
  SensorModel s = example_sensor(kStandardGravity, 1);
  s.transfer = s.transfer * test::rotation(Vec3(0.3, -0.5, 0.8), 2.5 * kDegToRad);
  return s;
}

std::vector<Vec3> specific_forces(const std::vector<Mat3>& orientations) {
  std::vector<Vec3> out;
  for (const Mat3& r : orientations) out.push_back(test::gravity_in_body(r));
  return out;
}

std::string refusal_of(const std::vector<Vec3>& s1, const std::vector<Vec3>& s2) {
  try {
    (void)fit_relative_accel(s1, s2);
  } catch (const CalibrationError& e) {
    return e.what();
  }
  return "";
}

TEST(RelativeCalibration, RecoversSensor2IntoSensor1AxesWithoutNoise) {
  const SensorModel s2 = sensor2_in_sensor1_axes();
  // Four poses with gravity towards the corners of a tetrahedron (the fewest
  // that span 3-D), and nine random ones.
  std::vector<Vec3> tetrahedron;
  for (const Vec3& d : {Vec3(1, 1, 1), Vec3(1, -1, -1), Vec3(-1, 1, -1), Vec3(-1, -1, 1)}) {
    tetrahedron.push_back(d.normalized() * kStandardGravity);
  }
  for (const std::vector<Vec3>& f :
       {tetrahedron, specific_forces(test::random_orientations(9, 17))}) {
    const std::size_t poses = f.size();
    SCOPED_TRACE(poses);
    std::vector<Vec3> read2;
    for (const Vec3& v : f) read2.push_back(s2.read(v));
    const CalibrationFit fit = fit_relative_accel(f, read2);
    EXPECT_LT(max_abs_diff(fit.map.matrix, s2.correction().matrix), 1e-9);
    EXPECT_LT(max_abs_diff(fit.map.offset, s2.correction().offset), 1e-9);
    EXPECT_LT(fit.report.rms_residual, 1e-12);
    EXPECT_EQ(fit.report.method, CalibrationMethod::kRelative);
    EXPECT_EQ(fit.report.pose_residuals.size(), poses);
  }
}

TEST(RelativeCalibration, ComposedOnTopOfEachSensorsOwnCorrection) {
  // Both sensors raw, with their own errors; each gets a six-position
  // correction first, then sensor 2 is mapped into sensor 1's axes.
  const SensorModel raw1 = example_sensor(kStandardGravity, 0);
  const SensorModel raw2 = example_sensor(kStandardGravity, 2);
  const Mat3 mounting = test::rotation(Vec3(1.0, 0.2, -0.4), 3.0 * kDegToRad);  // 2 -> 1 axes
  // Six-position references are in each sensor's own axes.
  const auto six = [](const SensorModel& s) {
    return SixPositionReadings{
        s.read(Vec3::UnitX() * kStandardGravity), s.read(-Vec3::UnitX() * kStandardGravity),
        s.read(Vec3::UnitY() * kStandardGravity), s.read(-Vec3::UnitY() * kStandardGravity),
        s.read(Vec3::UnitZ() * kStandardGravity), s.read(-Vec3::UnitZ() * kStandardGravity)};
  };
  CalibrationSet own;
  own.accel[0] = fit_six_position_accel(six(raw1)).map;
  own.accel[1] = fit_six_position_accel(six(raw2)).map;
  own.gyro[1].offset = Vec3(0.01, 0.02, 0.03);

  // Poses in unknown orientations: f in sensor 1's (body) axes, and
  // mounting^T f in sensor 2's.
  const std::vector<Vec3> f = specific_forces(test::random_orientations(7, 23));
  std::vector<Vec3> s1;
  std::vector<Vec3> s2;
  for (const Vec3& v : f) {
    s1.push_back(own.accel[0].apply(raw1.read(v)));
    s2.push_back(own.accel[1].apply(raw2.read(mounting.transpose() * v)));
  }
  const CalibrationFit rel = fit_relative_accel(s1, s2);
  EXPECT_LT(max_abs_diff(rel.map.matrix, mounting), 1e-9);  // the own fits leave only the mounting
  EXPECT_LT(rel.map.offset.norm(), 1e-9);

  const CalibrationSet set = compose_relative_accel(own, rel.map);
  // Any new specific force now reads the same on both sensors.
  for (const Vec3& v : {Vec3(1.0, -2.0, 9.5), Vec3(-15.0, 3.0, 0.2)}) {
    const Vec3 body1 = set.accel[0].apply(raw1.read(v));
    const Vec3 body2 = set.accel[1].apply(raw2.read(mounting.transpose() * v));
    EXPECT_LT(max_abs_diff(body1, v), 1e-9);
    EXPECT_LT(max_abs_diff(body2, v), 1e-9);
  }
  // Only accel[1] changes.
  EXPECT_EQ(set.accel[0].matrix, own.accel[0].matrix);
  EXPECT_EQ(set.accel[0].offset, own.accel[0].offset);
  EXPECT_EQ(set.gyro[1].offset, own.gyro[1].offset);
  EXPECT_TRUE(set.gyro[0].is_identity());
}

TEST(RelativeCalibration, ScatterWithNoiseOnBothSensorsMatchesThePrediction) {
  const double sigma1 = 0.2e-3 * kStandardGravity;
  const double sigma2 = 0.3e-3 * kStandardGravity;
  const SensorModel s2 = sensor2_in_sensor1_axes();
  const std::vector<Vec3> f = specific_forces(test::random_orientations(12, 31));
  std::vector<Vec3> clean2;
  for (const Vec3& v : f) clean2.push_back(s2.read(v));
  // Sensor 1's noise enters each target row directly, sensor 2's through K.
  const Mat3 k = s2.correction().matrix;
  const Vec3 row_variance =
      Vec3::Constant(sigma1 * sigma1) + sigma2 * sigma2 * k.rowwise().squaredNorm();
  const test::PredictedStd sd = test::correction_model_std(clean2, row_variance);

  std::mt19937_64 rng(77);
  test::NormalisedErrors errors;
  double residual_sq = 0.0;
  constexpr int kTrials = 300;
  for (int t = 0; t < kTrials; ++t) {
    std::vector<Vec3> s1 = f;
    std::vector<Vec3> r2 = clean2;
    for (Vec3& v : s1) v += test::gaussian(rng, sigma1);
    for (Vec3& v : r2) v += test::gaussian(rng, sigma2);
    const CalibrationFit fit = fit_relative_accel(s1, r2);
    errors.add(fit.map, s2.correction(), sd);
    residual_sq += fit.report.rms_residual * fit.report.rms_residual;
  }
  EXPECT_NEAR(errors.rms(), 1.0, 0.1);
  EXPECT_LT(errors.max_abs, 5.0);
  // E[rms^2] = (N - 4) / N * (sum of the row variances).
  const double expected = (12.0 - 4.0) / 12.0 * row_variance.sum();
  EXPECT_NEAR(residual_sq / kTrials / expected, 1.0, 0.1);
}

// Six poses whose gravity all lies within 35 degrees of sensor 1's +X (the
// body only ever tilted about one face): a small residual, yet an offset
// hard to tell from K.
std::vector<Vec3> leaning_forces() {
  std::vector<Vec3> f;
  for (const Vec3& d : {Vec3(1.0, 0.6, 0.1), Vec3(1.0, -0.6, 0.2), Vec3(1.0, 0.1, 0.7),
                        Vec3(1.0, -0.2, -0.6), Vec3(1.0, 0.4, -0.4), Vec3(1.0, 0.0, 0.0)}) {
    f.push_back(d.normalized() * kStandardGravity);
  }
  return f;
}

TEST(RelativeCalibration, OffsetNoiseGainPredictsTheOffsetsScatter) {
  // The six faces: (X^T X)^-1's offset entry is 1/6 whatever the magnitude.
  const double g = kStandardGravity;
  const std::vector<Vec3> faces{Vec3(g, 0, 0),  Vec3(-g, 0, 0), Vec3(0, g, 0),
                                Vec3(0, -g, 0), Vec3(0, 0, g),  Vec3(0, 0, -g)};
  EXPECT_NEAR(fit_relative_accel(faces, faces).report.offset_noise_gain, 1.0 / std::sqrt(6.0),
              1e-9);

  // Leaning poses: measured over many noisy fits, the offset's scatter is
  // the gain times the noise, and an order of magnitude above the faces'.
  const std::vector<Vec3> f = leaning_forces();
  const double gain = fit_relative_accel(f, f).report.offset_noise_gain;
  EXPECT_GT(gain, 4.0) << gain;
  const double sigma = 1e-3 * kStandardGravity;
  std::mt19937_64 rng(5);
  constexpr int kTrials = 2000;
  Vec3 sum_sq = Vec3::Zero();
  for (int t = 0; t < kTrials; ++t) {
    std::vector<Vec3> s1 = f;
    for (Vec3& v : s1) v += test::gaussian(rng, sigma);
    const CalibrationFit fit = fit_relative_accel(s1, f);
    sum_sq += fit.map.offset.cwiseAbs2();  // the true offset is zero
  }
  for (int a = 0; a < 3; ++a) {
    EXPECT_NEAR(std::sqrt(sum_sq(a) / kTrials) / (gain * sigma), 1.0, 0.06) << "axis " << a;
  }
}

TEST(RelativeCalibration, TheMostInformativeNextPoseIsTheMissingFace) {
  const double g = kStandardGravity;
  // Five faces: the sixth, -X, is the one to add.
  const std::vector<Vec3> five{Vec3::UnitX() * g, Vec3::UnitY() * g, -Vec3::UnitY() * g,
                               Vec3::UnitZ() * g, -Vec3::UnitZ() * g};
  EXPECT_LT((most_informative_pose_direction(five) - Vec3(-1, 0, 0)).norm(), 1e-12);
  // Leaning towards +X: the pose to add is -X up, and it cuts the offset's
  // gain by more than half.
  std::vector<Vec3> f = leaning_forces();
  const Vec3 next = most_informative_pose_direction(f);
  EXPECT_LT((next - Vec3(-1, 0, 0)).norm(), 1e-12) << next.transpose();
  const double before = fit_relative_accel(f, f).report.offset_noise_gain;
  f.push_back(next * g);
  EXPECT_LT(fit_relative_accel(f, f).report.offset_noise_gain, 0.5 * before);
  // Too few poses to observe the offset at all: no candidate helps.
  EXPECT_EQ(most_informative_pose_direction(std::vector<Vec3>{Vec3::UnitX() * g}), Vec3::UnitZ());
}

TEST(RelativeCalibrationRefuses, PosesThatAreAllRotationsAboutOneAxis) {
  // The body turned about one of its own axes only: gravity traces a cone
  // about that axis, whose direction is then never observed.
  const Vec3 axis = Vec3(0.0, 0.0, 1.0);
  const Mat3 start = test::rotation(Vec3(1.0, 0.0, 0.0), 50.0 * kDegToRad);
  std::vector<Mat3> orientations;
  for (int k = 0; k < 8; ++k) orientations.push_back(start * test::rotation(axis, k * 0.7));
  const std::vector<Vec3> f = specific_forces(orientations);

  // Without noise the direction is exact; both sensors identical.
  EXPECT_THAT(refusal_of(f, f),
              AllOf(HasSubstr("relative fit: in the 8 poses, sensor 2's readings lie in a plane"),
                    HasSubstr("along (0.000, 0.000, 1.000) they vary by only"),
                    HasSubstr("All poses are rotations about that axis"),
                    HasSubstr("turned so that (0.000, 0.000, 1.000) points up or down")));

  // With noise on both, still refused: noise is no observation.
  std::mt19937_64 rng(5);
  const SensorModel s2 = sensor2_in_sensor1_axes();
  std::vector<Vec3> s1;
  std::vector<Vec3> r2;
  for (const Vec3& v : f) {
    s1.push_back(v + test::gaussian(rng, 0.2e-3 * kStandardGravity));
    r2.push_back(s2.read(v) + test::gaussian(rng, 0.2e-3 * kStandardGravity));
  }
  EXPECT_THAT(refusal_of(s1, r2), AllOf(HasSubstr("lie in a plane"),
                                        HasSubstr("All poses are rotations about that axis")));
}

TEST(RelativeCalibrationRefuses, TooFewPosesOrMismatchedCounts) {
  const std::vector<Vec3> f = specific_forces(test::random_orientations(3, 2));
  EXPECT_THAT(refusal_of(f, f), AllOf(HasSubstr("3 poses given, at least 4"),
                                      HasSubstr("Add a pose with the body turned so that")));
  const std::vector<Vec3> f5 = specific_forces(test::random_orientations(5, 2));
  EXPECT_THAT(refusal_of(f5, f), HasSubstr("5 readings of sensor 1 but 3 readings of sensor 2"));
}

}  // namespace
}  // namespace omega
