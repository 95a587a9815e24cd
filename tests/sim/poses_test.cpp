#include "omega/sim/poses.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

namespace omega::sim {
namespace {

TEST(Poses, SixPositionsPutEachSensorAxisUpAndDown) {
  const Mat3 mount = Eigen::AngleAxisd(0.4, Vec3(1.0, -2.0, 0.5).normalized()).toRotationMatrix();
  for (const Mat3& body_from_sensor : {Mat3(Mat3::Identity()), mount}) {
    Rig rig;
    rig.sensors[1].position = Vec3(0.5, 0.0, 0.0);
    rig.sensors[0].body_from_sensor = body_from_sensor;
    const std::array<Quat, 6> poses = six_position_orientations(body_from_sensor);
    PairGeneratorConfig config;
    config.sample_rate_hz = 100.0;
    for (std::size_t k = 0; k < poses.size(); ++k) {
      const PoseAverage avg = average_static_pose(rig, {ImuErrors::ideal(), ImuErrors::ideal()},
                                                  poses[k], 3, config, k);
      Vec3 expected = Vec3::Zero();
      expected[static_cast<Eigen::Index>(k / 2)] = (k % 2 == 0 ? 1.0 : -1.0) * kStandardGravity;
      EXPECT_LT((avg.accel_truth[0] - expected).norm(), 1e-12) << "pose " << k;
      // 16-bit counts at 2 g: within half an LSB (0.3 mm/s^2) per axis.
      EXPECT_LT((avg.accel[0] - expected).cwiseAbs().maxCoeff(), 0.5 * kStandardGravity / 16384)
          << "pose " << k;
      EXPECT_EQ(avg.gyro_truth[0].norm(), 0.0);
    }
  }
}

TEST(Poses, AveragingShrinksNoiseBySqrtN) {
  // 500 samples per pose, as the article averaged: sigma / sqrt(500).
  Rig rig;
  rig.sensors[1].position = Vec3(0.533, 0.0, 0.0);
  const std::array<ImuErrors, 2> errors{ImuErrors::datasheet_noise(), ImuErrors::datasheet_noise()};
  PairGeneratorConfig config;
  config.sample_rate_hz = 100.0;
  const double sigma_of_mean = noise_sigma(kAccelNoiseDensity, 50.0) / std::sqrt(500.0);
  const std::vector<Quat> orientations = random_orientations(20, 5);
  double sum_sq = 0.0;
  for (std::size_t k = 0; k < orientations.size(); ++k) {
    const PoseAverage avg = average_static_pose(rig, errors, orientations[k], 500, config, k);
    EXPECT_EQ(avg.samples, 500u);
    for (std::size_t i = 0; i < 2; ++i) {
      EXPECT_NEAR(avg.accel_truth[i].norm(), kStandardGravity, 1e-12);
      sum_sq += (avg.accel[i] - avg.accel_truth[i]).squaredNorm();
    }
  }
  // 120 error components: the RMS has a 6.5 % standard error.
  EXPECT_NEAR(std::sqrt(sum_sq / 120.0) / sigma_of_mean, 1.0, 0.2);
}

TEST(Poses, TurntableTurnsAboutTheChosenBodyAxis) {
  Rig rig;
  rig.sensors[1].position = Vec3(0.0, 0.3, 0.0);
  PairGeneratorConfig config;
  config.gyro_range = GyroRange::k500dps;
  const double rate = 90.0 * kDegToRad;
  for (const Vec3& axis : {Vec3(Vec3::UnitX()), Vec3(-Vec3::UnitZ())}) {
    const PoseAverage avg = average_turntable_pose(rig, {ImuErrors::ideal(), ImuErrors::ideal()},
                                                   axis, rate, 50, config, 0);
    EXPECT_LT((avg.gyro_truth[0] - rate * axis).norm(), 1e-12);
    EXPECT_LT((avg.gyro[0] - rate * axis).cwiseAbs().maxCoeff(), 0.5 * kDegToRad / 65.5);
    // The axis is up: gravity reads +g along it at the origin.
    EXPECT_LT((avg.accel_truth[0] - kStandardGravity * axis).norm(), 1e-9);
    // Sensor 2, 0.3 m off the table axis, also feels rate^2 r towards it.
    EXPECT_NEAR((avg.accel_truth[1] - avg.accel_truth[0]).norm(), rate * rate * 0.3, 1e-9);
  }
}

TEST(Poses, RandomOrientationsCoverTheSphere) {
  const std::vector<Quat> q = random_orientations(3000, 17);
  ASSERT_EQ(q.size(), 3000u);
  Vec3 mean_up = Vec3::Zero();
  Mat3 second = Mat3::Zero();
  for (const Quat& r : q) {
    EXPECT_NEAR(r.norm(), 1.0, 1e-15);
    const Vec3 up = r.conjugate() * Vec3::UnitZ();  // world up in body axes
    mean_up += up / 3000.0;
    second += up * up.transpose() / 3000.0;
  }
  // Uniform on the sphere: zero mean, second moment I/3 (standard errors ~0.01).
  EXPECT_LT(mean_up.norm(), 0.05);
  EXPECT_LT((second - Mat3::Identity() / 3.0).cwiseAbs().maxCoeff(), 0.03);
  EXPECT_EQ(random_orientations(3, 17)[2].coeffs(), q[2].coeffs());
  EXPECT_THROW((void)orientation_with_up(Vec3::Zero()), std::invalid_argument);
}

TEST(StillPosesMotion, HoldsEachPoseThenTurnsSmoothlyOntoTheNext) {
  const auto six = six_position_orientations();
  const std::vector<Quat> poses{six[0], six[2], six[4]};  // +X, +Y, +Z up
  const double hold_s = 2.0;
  const double move_s = 1.0;
  const StillPosesMotion motion(poses, hold_s, move_s);
  for (const double t : {-5.0, 0.0, 1.999}) {
    const RigidState s = motion.state(t);
    EXPECT_LT(s.orientation.angularDistance(poses[0]), 1e-12) << t;
    EXPECT_EQ(s.omega.norm(), 0.0) << "held still at " << t;
  }
  // The slew starts and ends at rest and is fastest half-way.
  EXPECT_NEAR(motion.state(hold_s).omega.norm(), 0.0, 1e-12);
  const double angle = poses[0].angularDistance(poses[1]);
  EXPECT_GT(angle, 1.0) << "a turn worth the name";
  EXPECT_NEAR(motion.state(hold_s + move_s / 2.0).omega.norm(),
              std::numbers::pi / 2.0 / move_s * angle, 1e-12);
  EXPECT_NEAR(motion.state(hold_s + move_s / 2.0).alpha.norm(), 0.0, 1e-9);
  EXPECT_LT(motion.state(hold_s + move_s - 1e-9).orientation.angularDistance(poses[1]), 1e-8);
  EXPECT_LT(motion.state(hold_s + move_s).orientation.angularDistance(poses[1]), 1e-12);
  // The rate it reports is the turn it makes: integrated over the slew, the
  // angle between the two poses.
  double turned = 0.0;
  const int steps = 10000;
  for (int i = 0; i < steps; ++i) {
    const double t = hold_s + (i + 0.5) * move_s / steps;
    turned += motion.state(t).omega.norm() * move_s / steps;
  }
  EXPECT_NEAR(turned, angle, 1e-6);
  // After the last pose, the first again.
  EXPECT_LT(motion.state(3 * (hold_s + move_s) + 0.5).orientation.angularDistance(poses[0]), 1e-12);
}

TEST(StillPosesMotion, RefusesACycleItCannotRun) {
  EXPECT_THROW(StillPosesMotion({}, 1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(StillPosesMotion({Quat::Identity()}, -1.0, 1.0), std::invalid_argument);
  EXPECT_THROW(StillPosesMotion({Quat::Identity()}, 1.0, 0.0), std::invalid_argument);
}

}  // namespace
}  // namespace omega::sim
