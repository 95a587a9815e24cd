#include "omega/sim/pendulum.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

#include "omega/sim/rig.hpp"
#include "test_support.hpp"

namespace omega::sim {
namespace {

using testing::bisect;

// Times of the first n downward zero crossings of theta (the arm passing the
// vertical in the direction it first swings), each bracketed on a 5 ms grid.
std::vector<double> vertical_crossings(const PendulumMotion& p, int n) {
  std::vector<double> out;
  const auto theta = [&](double t) { return p.swing(t).theta; };
  const double step = 0.005;
  for (double t = 0.0; static_cast<int>(out.size()) < n; t += step) {
    if (theta(t) > 0.0 && theta(t + step) <= 0.0) out.push_back(bisect(theta, t, t + step));
  }
  return out;
}

TEST(Pendulum, ArticleArmIsThePhysicalPendulumDocumented) {
  const PendulumParams p = article_pendulum(30.0);
  EXPECT_DOUBLE_EQ(p.mass_kg, 28.0);
  EXPECT_NEAR(p.pivot_to_com_m, 41.4 / 28.0, 1e-12);
  EXPECT_NEAR(p.inertia_kgm2, 67.0100, 5e-5);
  EXPECT_NEAR(p.inertia_kgm2 / (p.mass_kg * p.pivot_to_com_m), 1.6186, 1e-4);
  EXPECT_NEAR(p.small_angle_period(), 2.5527, 1e-4);
  EXPECT_NEAR(p.release_angle_rad, kPi / 6.0, 1e-15);
}

TEST(Pendulum, SmallAnglePeriodMatchesFormula) {
  for (const double damping_free_inertia : {67.01, 120.0}) {
    PendulumParams p = article_pendulum(0.0);
    p.inertia_kgm2 = damping_free_inertia;
    p.release_angle_rad = 1e-3;  // amplitude correction (1 + theta^2/16) is 6e-8
    p.duration_s = 40.0;
    const PendulumMotion motion(p);
    const std::vector<double> crossings = vertical_crossings(motion, 11);
    const double period = (crossings.back() - crossings.front()) / 10.0;
    const double expected =
        2.0 * kPi * std::sqrt(p.inertia_kgm2 / (p.mass_kg * kStandardGravity * p.pivot_to_com_m));
    EXPECT_NEAR(period / expected, 1.0, 1e-4);
    EXPECT_NEAR(period / p.small_angle_period(), 1.0, 1e-4);
    // First crossing at a quarter period.
    EXPECT_NEAR(crossings.front() / (expected / 4.0), 1.0, 1e-4);
  }
}

TEST(Pendulum, LargeAnglePeriodMatchesEllipticIntegral) {
  for (const double release_deg : {15.0, 30.0, 45.0, 120.0}) {
    PendulumParams p = article_pendulum(release_deg);
    p.duration_s = 30.0;
    const PendulumMotion motion(p);
    const std::vector<double> crossings = vertical_crossings(motion, 6);
    const double period = (crossings.back() - crossings.front()) / 5.0;
    const double k = std::sin(p.release_angle_rad / 2.0);
    const double exact = 4.0 / std::sqrt(p.natural_frequency_squared()) * std::comp_ellint_1(k);
    EXPECT_NEAR(period / exact, 1.0, 1e-9) << release_deg << " deg";
  }
}

TEST(Pendulum, PeakRateFollowsFromEnergy) {
  for (const double release_deg : {15.0, 30.0, 45.0}) {
    PendulumParams p = article_pendulum(release_deg);
    p.duration_s = 5.0;
    const PendulumMotion motion(p);
    const double t_bottom = vertical_crossings(motion, 1).front();
    const double peak =
        std::sqrt(2.0 * p.natural_frequency_squared() * (1.0 - std::cos(p.release_angle_rad)));
    EXPECT_NEAR(motion.swing(t_bottom).theta_dot, -peak, 1e-9 * peak);
  }
}

TEST(Pendulum, EnergyConservedWithoutDamping) {
  PendulumParams p = article_pendulum(45.0);
  p.duration_s = 60.0;
  const PendulumMotion motion(p);
  const double e0 = motion.energy(0.0);
  ASSERT_GT(e0, 100.0);  // J: m g l (1 - cos 45 deg) = 119 J
  double worst = 0.0;
  // Off-grid times too, so the query-time integration is covered.
  for (double t = 0.0; t <= 60.0; t += 0.0137) {
    worst = std::max(worst, std::abs(motion.energy(t) - e0) / e0);
  }
  EXPECT_LT(worst, 1e-9);  // the requirement is 1e-6; RK4 at 1 ms gives ~1e-12
}

TEST(Pendulum, DampingDrainsEnergyAtTheViscousRate) {
  PendulumParams p = article_pendulum(30.0, 0.05);
  p.duration_s = 60.0;
  const PendulumMotion motion(p);
  double previous = motion.energy(0.0);
  for (double t = 0.05; t <= 60.0; t += 0.05) {
    const double e = motion.energy(t);
    EXPECT_LE(e, previous) << "t = " << t;
    previous = e;
  }
  // dE/dt = -c I theta'^2, checked by central differences.
  for (const double t : {0.7, 3.3, 17.9, 42.1}) {
    const double h = 1e-4;
    const double rate = (motion.energy(t + h) - motion.energy(t - h)) / (2.0 * h);
    const double theta_dot = motion.swing(t).theta_dot;
    const double expected = -p.damping_per_s * p.inertia_kgm2 * theta_dot * theta_dot;
    EXPECT_NEAR(rate, expected, 1e-5 * std::abs(expected) + 1e-7) << "t = " << t;
  }
  // Light damping: energy decays about as exp(-c t) over whole swings.
  const double swing = p.small_angle_period() * 1.017;  // 30 deg amplitude lengthens it
  const double ratio = motion.energy(20.0 * swing) / motion.energy(0.0);
  EXPECT_NEAR(std::log(ratio) / (-p.damping_per_s * 20.0 * swing), 1.0, 0.02);
}

TEST(Pendulum, AlphaIsTheDerivativeOfOmegaAndTheDynamics) {
  PendulumParams p = article_pendulum(45.0, 0.03);
  p.duration_s = 30.0;
  const PendulumMotion motion(p);
  for (double t = 0.013; t < 29.0; t += 0.731) {
    const double h = 1e-4;
    const RigidState s = motion.state(t);
    const auto w = [&](double dt) { return motion.state(t + dt).omega; };
    const Vec3 numeric = (w(-2.0 * h) - 8.0 * w(-h) + 8.0 * w(h) - w(2.0 * h)) / (12.0 * h);
    EXPECT_LT((s.alpha - numeric).norm(), 1e-9) << "t = " << t;
    const PendulumMotion::Swing sw = motion.swing(t);
    EXPECT_NEAR(sw.theta_ddot,
                -p.natural_frequency_squared() * std::sin(sw.theta) - 0.03 * sw.theta_dot, 1e-12);
    EXPECT_EQ(s.omega.x(), 0.0);
    EXPECT_EQ(s.omega.z(), 0.0);
    EXPECT_DOUBLE_EQ(s.omega.y(), sw.theta_dot);
  }
}

TEST(Pendulum, OrientationFollowsOmega) {
  PendulumParams p = article_pendulum(30.0, 0.02);
  p.duration_s = 20.0;
  const PendulumMotion motion(p);
  for (double t = 0.31; t < 19.0; t += 1.37) {
    const Mat3 numeric = testing::numerical_rate_matrix(motion, t, 1e-5);
    EXPECT_LT((numeric - testing::skew(motion.state(t).omega)).norm(), 1e-7) << "t = " << t;
  }
}

TEST(Pendulum, AxesAreTheArticles) {
  // Held at the release angle before t = 0. The article's in-plane table reads
  // (X, Z) = (cos a, sin a) g at arm angle a: X towards CR, Z tangential.
  for (const double deg : {45.0, 30.0, 0.0, -30.0, -45.0}) {
    PendulumParams params = article_pendulum(deg);
    params.duration_s = 1.0;
    const PendulumMotion motion(params);
    const RigidState s = motion.state(-1.0);
    EXPECT_EQ(s.omega.norm(), 0.0);
    EXPECT_EQ(s.alpha.norm(), 0.0);
    const Rig rig = article_rig(0.533);
    for (const RigSensor& sensor : rig.sensors) {
      const Vec3 f = specific_force_at(s, sensor.position);
      EXPECT_NEAR(f.x(), kStandardGravity * std::cos(deg * kDegToRad), 1e-12);
      EXPECT_NEAR(f.y(), 0.0, 1e-12);
      EXPECT_NEAR(f.z(), kStandardGravity * std::sin(deg * kDegToRad), 1e-12);
    }
    // Body X in world is (sin a, 0, cos a); the arm hangs down at 0.
    const Vec3 x_world = s.orientation * Vec3::UnitX();
    EXPECT_NEAR((x_world - Vec3(std::sin(deg * kDegToRad), 0.0, std::cos(deg * kDegToRad))).norm(),
                0.0, 1e-12);
    EXPECT_NEAR((s.orientation * Vec3::UnitY() - Vec3::UnitY()).norm(), 0.0, 1e-12);
  }
}

TEST(Pendulum, PeriodicReleaseRepeatsAtATurningPoint) {
  PendulumParams p = article_pendulum(30.0, 0.02);
  p.release_period_s = 30.0;
  const PendulumMotion motion(p);
  const double period = motion.release_period();
  // Moved to a whole number of swings, within half a swing of what was asked.
  EXPECT_NEAR(period, 30.0, 0.5 * p.small_angle_period() * 1.02);
  EXPECT_EQ(motion.end_time(), std::numeric_limits<double>::infinity());
  // Just before the re-release the arm is at a release-side turning point.
  const PendulumMotion::Swing before = motion.swing(period - 1e-9);
  EXPECT_NEAR(before.theta_dot, 0.0, 1e-8);
  EXPECT_GT(before.theta, 0.0);
  EXPECT_LT(before.theta, p.release_angle_rad);
  // Amplitude decays about as exp(-c t / 2) (exactly so only for small swings).
  EXPECT_NEAR(std::log(before.theta / p.release_angle_rad) / (-0.5 * 0.02 * period), 1.0, 0.05);
  // Then it starts over.
  const PendulumMotion::Swing after = motion.swing(period);
  EXPECT_NEAR(after.theta, p.release_angle_rad, 1e-12);
  for (const double t : {0.0, 1.234, 17.5, 29.0}) {
    for (const int k : {1, 2, 1000}) {
      const RigidState a = motion.state(t);
      const RigidState b = motion.state(t + k * period);
      EXPECT_NEAR((a.omega - b.omega).norm(), 0.0, 1e-9) << t << " + " << k << " periods";
      EXPECT_NEAR(a.orientation.angularDistance(b.orientation), 0.0, 1e-9);
    }
  }
}

TEST(Pendulum, ReleasedOnceRunsForItsDuration) {
  PendulumParams p = article_pendulum(30.0);
  p.duration_s = 12.0;
  const PendulumMotion motion(p);
  EXPECT_EQ(motion.end_time(), 12.0);
  EXPECT_NO_THROW((void)motion.state(12.0));
  EXPECT_THROW((void)motion.state(12.001), std::out_of_range);
}

TEST(Pendulum, RefusesImpossibleParameters) {
  const auto expect_message = [](PendulumParams p, const char* word) {
    try {
      const PendulumMotion motion(p);
      ADD_FAILURE() << "accepted " << word;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(word), std::string::npos) << e.what();
    }
  };
  PendulumParams p = article_pendulum(30.0);
  PendulumParams bad = p;
  bad.inertia_kgm2 = 10.0;  // below m l^2 = 61.2
  expect_message(bad, "inertia_kgm2");
  bad = p;
  bad.mass_kg = 0.0;
  expect_message(bad, "mass_kg");
  bad = p;
  bad.damping_per_s = -1.0;
  expect_message(bad, "damping_per_s");
  bad = p;
  bad.release_angle_rad = 4.0;
  expect_message(bad, "release_angle_rad");
  bad = p;
  bad.release_period_s = 1.0;  // shorter than one swing
  expect_message(bad, "release_period_s");
  bad = p;
  bad.duration_s = 1e6;
  expect_message(bad, "duration_s");
}

}  // namespace
}  // namespace omega::sim
