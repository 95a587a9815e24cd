#include "omega/sim/rig.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "omega/sim/pendulum.hpp"

namespace omega::sim {
namespace {

Vec3 random_vector(std::mt19937_64& engine, double scale) {
  std::uniform_real_distribution<double> u(-scale, scale);
  return Vec3(u(engine), u(engine), u(engine));
}

Mat3 random_rotation(std::mt19937_64& engine) {
  std::normal_distribution<double> n(0.0, 1.0);
  return Quat(n(engine), n(engine), n(engine), n(engine)).normalized().toRotationMatrix();
}

RandomTumbleParams tumble_params(std::uint64_t seed) {
  RandomTumbleParams p;
  p.seed = seed;
  p.duration_s = 3.0;
  p.rate_rms_radps = 4.0;
  p.mean_rate = Vec3(0.5, -1.0, 2.0);
  p.max_frequency_hz = 4.0;
  p.origin_accel_rms_mps2 = 20.0;  // large, so the cancellation is really tested
  return p;
}

TEST(Rig, DifferenceOfSpecificForcesIsTheKinematicIdentity) {
  // Any rigid motion, any rig, no sensor errors: f2 - f1 = alpha x d + omega x (omega x d).
  for (std::uint64_t seed = 1; seed <= 40; ++seed) {
    const RandomTumble tumble(tumble_params(seed));
    std::mt19937_64 engine(seed * 7919);
    Rig rig;
    rig.sensors[0].position = random_vector(engine, 2.0);
    rig.sensors[1].position = random_vector(engine, 2.0);
    rig.sensors[1].body_from_sensor = random_rotation(engine);
    for (int k = 0; k < 25; ++k) {
      const double t = 3.0 * std::uniform_real_distribution<double>(0.0, 1.0)(engine);
      const RigTruth truth = rig_truth(tumble, rig, t);
      const Vec3 expected =
          kinematic_difference(truth.state.omega, truth.state.alpha, rig.baseline());
      EXPECT_LT((truth.specific_force_difference() - expected).norm(), 1e-9)
          << "seed " << seed << " t " << t;
      // Sensor 2 reads the body truth in its own, rotated axes.
      EXPECT_LT(
          (rig.sensors[1].body_from_sensor * truth.accel_ideal[1] - truth.specific_force[1]).norm(),
          1e-12);
      EXPECT_LT((rig.sensors[1].body_from_sensor * truth.gyro_ideal[1] - truth.state.omega).norm(),
                1e-12);
      EXPECT_EQ(truth.accel_ideal[0], truth.specific_force[0]);
    }
  }
}

TEST(Rig, SpecificForceMatchesSecondDifferencesOfThePointsPath) {
  // Independent of the formula: the world acceleration of a body point is the
  // origin's plus d^2/dt^2 (R(t) p); the accelerometer reads R^T (a - g_world).
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    RandomTumbleParams params = tumble_params(seed);
    params.rate_rms_radps = 2.0;
    params.max_frequency_hz = 1.0;
    const RandomTumble tumble(params);
    std::mt19937_64 engine(seed);
    const Vec3 p = random_vector(engine, 1.5);
    for (const double t : {0.5, 1.321, 2.5}) {
      // Five-point second difference: truncation h^4 x^(6) / 90, ~1e-9 here.
      const double h = 1e-3;
      const auto point = [&](double dt) { return Vec3(tumble.state(t + dt).orientation * p); };
      const Vec3 relative_accel = (-point(-2.0 * h) + 16.0 * point(-h) - 30.0 * point(0.0) +
                                   16.0 * point(h) - point(2.0 * h)) /
                                  (12.0 * h * h);
      const RigidState s = tumble.state(t);
      const Vec3 expected =
          s.orientation.conjugate() * (s.origin_accel + relative_accel - gravity_world());
      EXPECT_LT((specific_force_at(s, p) - expected).norm(), 1e-5) << "seed " << seed;
    }
  }
}

TEST(Rig, ArticleRigGivesTheArticlesEquations) {
  // Eq. (4): a_x2 - a_x1 = omega^2 (r2 - r1); eq. (12): a_z2 - a_z1 = alpha_y (r2 - r1).
  for (const double d : kArticleBaselines) {
    PendulumParams params = article_pendulum(45.0, 0.01);
    params.duration_s = 10.0;
    const PendulumMotion pendulum(params);
    const Rig rig = article_rig(d);
    EXPECT_LT((rig.baseline() - Vec3(d, 0.0, 0.0)).norm(), 1e-15);
    const double r1 = kArticleOuterRadius;
    const double r2 = kArticleOuterRadius - d;
    for (double t = 0.0; t < 10.0; t += 0.173) {
      const RigTruth truth = rig_truth(pendulum, rig, t);
      const Vec3 diff = truth.specific_force_difference();
      const double w = truth.state.omega.y();
      const double a = truth.state.alpha.y();
      EXPECT_NEAR(diff.x(), w * w * (r2 - r1), 1e-12);
      EXPECT_NEAR(diff.y(), 0.0, 1e-12);
      EXPECT_NEAR(diff.z(), a * (r2 - r1), 1e-12);
      // Each sensor: gravity plus centripetal (towards CR, +X) and tangential.
      const PendulumMotion::Swing s = pendulum.swing(t);
      const Vec3 f1(kStandardGravity * std::cos(s.theta) + w * w * r1, 0.0,
                    kStandardGravity * std::sin(s.theta) + a * r1);
      EXPECT_LT((truth.specific_force[0] - f1).norm(), 1e-12);
      // The rate is all perpendicular to the baseline.
      EXPECT_EQ(truth.omega_parallel, 0.0);
      EXPECT_EQ(truth.omega_perp, truth.state.omega);
    }
  }
}

TEST(Rig, SplitsOmegaIntoPartsAlongAndAcrossTheBaseline) {
  Rig rig;
  rig.sensors[0].position = Vec3(0.1, 0.2, 0.3);
  rig.sensors[1].position = Vec3(0.1, 1.2, 0.3);  // d along body Y
  ConstantSpinParams p;
  p.axis = Vec3(3.0, 4.0, 0.0);
  p.rate_radps = 5.0;  // omega = (3, 4, 0)
  const RigTruth truth = rig_truth(ConstantSpin(p), rig, 0.4);
  EXPECT_NEAR(truth.omega_parallel, 4.0, 1e-14);
  EXPECT_LT((truth.omega_perp - Vec3(3.0, 0.0, 0.0)).norm(), 1e-14);
  // Along the baseline the difference is -|omega_perp|^2 |d|.
  EXPECT_NEAR(truth.specific_force_difference().y(), -9.0, 1e-12);
}

TEST(Rig, RefusesACoincidentPairOrABadMount) {
  Rig rig;
  EXPECT_THROW(check_rig(rig), std::invalid_argument);
  rig.sensors[1].position = Vec3(0.5, 0.0, 0.0);
  EXPECT_NO_THROW(check_rig(rig));
  rig.sensors[1].body_from_sensor = 1.01 * Mat3::Identity();
  EXPECT_THROW(check_rig(rig), std::invalid_argument);
  rig.sensors[1].body_from_sensor = -Mat3::Identity();  // a reflection
  EXPECT_THROW(check_rig(rig), std::invalid_argument);
  EXPECT_THROW((void)article_rig(2.0), std::invalid_argument);
}

}  // namespace
}  // namespace omega::sim
