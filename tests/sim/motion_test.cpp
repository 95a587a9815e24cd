#include "omega/sim/motion.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "omega/sim/rig.hpp"
#include "test_support.hpp"

namespace omega::sim {
namespace {

Quat random_orientation(std::mt19937_64& engine) {
  std::normal_distribution<double> n(0.0, 1.0);
  Quat q(n(engine), n(engine), n(engine), n(engine));
  q.normalize();
  return q;
}

// Five-point central difference: truncation h^4 omega^(5) / 30, ~1e-11 here.
void expect_alpha_is_derivative(const MotionProfile& motion, double t, double tolerance) {
  const double h = 1e-4;
  const auto w = [&](double dt) { return motion.state(t + dt).omega; };
  const Vec3 numeric = (w(-2.0 * h) - 8.0 * w(-h) + 8.0 * w(h) - w(2.0 * h)) / (12.0 * h);
  EXPECT_LT((motion.state(t).alpha - numeric).norm(), tolerance) << "t = " << t;
}

void expect_orientation_follows_omega(const MotionProfile& motion, double t, double tolerance) {
  const Mat3 numeric = testing::numerical_rate_matrix(motion, t, 1e-5);
  EXPECT_LT((numeric - testing::skew(motion.state(t).omega)).norm(), tolerance) << "t = " << t;
}

TEST(Motion, AtRestTheSpecificForceIsGUpInBodyAxes) {
  std::mt19937_64 engine(7);
  for (int i = 0; i < 20; ++i) {
    ConstantSpinParams p;
    p.rate_radps = 0.0;
    p.initial_orientation = random_orientation(engine);
    const ConstantSpin still(p);
    const RigidState s = still.state(3.0);
    const Vec3 f = specific_force_at(s, Vec3(0.3, -0.2, 1.1));
    EXPECT_NEAR(f.norm(), kStandardGravity, 1e-12);
    // In world axes it points up: +g along world Z.
    EXPECT_LT((s.orientation * f - Vec3(0.0, 0.0, kStandardGravity)).norm(), 1e-12);
  }
  // Level and at rest: the body Z axis reads +g.
  const ConstantSpin level(ConstantSpinParams{Vec3::UnitZ(), 0.0, Quat::Identity(), Vec3::Zero()});
  EXPECT_LT(
      (specific_force_at(level.state(0.0), Vec3::Zero()) - Vec3(0.0, 0.0, kStandardGravity)).norm(),
      1e-15);
}

TEST(Motion, ConstantSpinIsAClosedFormRotation) {
  ConstantSpinParams p;
  p.axis = Vec3(1.0, 2.0, -2.0);  // normalised to (1, 2, -2) / 3
  p.rate_radps = 2.5;
  const ConstantSpin spin(p);
  const RigidState s = spin.state(0.9);
  EXPECT_LT((s.omega - 2.5 / 3.0 * Vec3(1.0, 2.0, -2.0)).norm(), 1e-14);
  EXPECT_EQ(s.alpha.norm(), 0.0);
  EXPECT_NEAR(Quat::Identity().angularDistance(s.orientation), 2.5 * 0.9, 1e-12);
  expect_orientation_follows_omega(spin, 0.7, 1e-8);
  // The rotation axis is fixed in both frames.
  EXPECT_LT((s.orientation * p.axis.normalized() - p.axis.normalized()).norm(), 1e-14);
}

TEST(Motion, SpinRampsReachTheirRatesWithAlphaTheDerivative) {
  for (const RampShape shape : {RampShape::kLinear, RampShape::kSmooth}) {
    for (const double end_rate : {20.0, -5.0}) {  // spin-up, then reversal through 0
      SpinRampParams p;
      p.axis = Vec3(0.0, 1.0, 1.0);
      p.rate_start_radps = 3.0;
      p.rate_end_radps = end_rate;
      p.ramp_start_s = 0.5;
      p.ramp_duration_s = 2.0;
      p.shape = shape;
      const SpinRamp ramp(p);
      const Vec3 u = p.axis.normalized();
      EXPECT_LT((ramp.state(0.2).omega - 3.0 * u).norm(), 1e-14);
      EXPECT_LT((ramp.state(1.5).omega - (3.0 + end_rate) / 2.0 * u).norm(), 1e-12);
      EXPECT_LT((ramp.state(2.5).omega - end_rate * u).norm(), 1e-12);
      EXPECT_LT((ramp.state(9.0).omega - end_rate * u).norm(), 1e-14);
      EXPECT_EQ(ramp.state(9.0).alpha.norm(), 0.0);
      // Inside the segments (the linear ramp's alpha steps at its ends).
      for (const double t : {0.25, 0.8, 1.5, 2.3, 4.0}) {
        expect_alpha_is_derivative(ramp, t, 1e-8);
        expect_orientation_follows_omega(ramp, t, 1e-6);
      }
      // The swept angle is the integral of the rate: (3 + end)/2 * 2 s over the ramp.
      EXPECT_NEAR(ramp.angle(2.5) - ramp.angle(0.5), (3.0 + end_rate), 1e-12);
      EXPECT_NEAR(ramp.angle(5.0) - ramp.angle(2.5), end_rate * 2.5, 1e-12);
    }
  }
  // The smooth ramp starts and ends with zero alpha; the linear one does not.
  SpinRampParams p;
  p.shape = RampShape::kSmooth;
  const SpinRamp smooth(p);
  EXPECT_NEAR(smooth.state(1e-9).alpha.norm(), 0.0, 1e-6);
  EXPECT_NEAR(smooth.state(0.5).alpha.norm(), 10.0 * kPi / 2.0, 1e-12);
  p.shape = RampShape::kLinear;
  const SpinRamp linear(p);
  EXPECT_NEAR(linear.state(1e-9).alpha.norm(), 10.0, 1e-12);
}

TEST(Motion, TumbleAlphaIsTheExactDerivativeOfOmega) {
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    RandomTumbleParams p;
    p.seed = seed;
    p.duration_s = 20.0;
    p.rate_rms_radps = 3.0;
    p.max_frequency_hz = 3.0;
    const RandomTumble tumble(p);
    for (const double t : {0.001, 3.14159, 10.0, 19.9}) expect_alpha_is_derivative(tumble, t, 1e-8);
  }
}

TEST(Motion, TumbleOrientationFollowsOmega) {
  for (std::uint64_t seed = 1; seed <= 10; ++seed) {
    RandomTumbleParams p;
    p.seed = seed;
    p.duration_s = 30.0;
    p.rate_rms_radps = 3.0;
    std::mt19937_64 engine(seed);
    p.initial_orientation = random_orientation(engine);
    const RandomTumble tumble(p);
    for (const double t : {0.005, 0.0137, 7.77, 29.99}) {
      expect_orientation_follows_omega(tumble, t, 1e-7);
    }
  }
}

TEST(Motion, TumbleWithConstantRateMatchesTheClosedForm) {
  // Only the mean rate: the integrated attitude must equal the exact rotation
  // after 60 s and thousands of steps (catches integrator order and drift).
  RandomTumbleParams p;
  p.rate_rms_radps = 0.0;
  p.mean_rate = Vec3(1.2, -3.4, 2.2);
  p.duration_s = 60.0;
  const RandomTumble tumble(p);
  const ConstantSpin exact(
      ConstantSpinParams{p.mean_rate, p.mean_rate.norm(), Quat::Identity(), Vec3::Zero()});
  for (const double t : {0.0, 0.005, 12.3456, 59.999, 60.0}) {
    EXPECT_LT(tumble.state(t).orientation.angularDistance(exact.state(t).orientation), 1e-9)
        << "t = " << t;
  }
}

TEST(Motion, TumbleCanHoldTheRateAboutAnAxisAtZero) {
  RandomTumbleParams p;
  p.zero_rate_about = Vec3(1.0, 1.0, 0.0);
  p.mean_rate = Vec3(0.5, 0.5, 0.5);
  const RandomTumble tumble(p);
  const Vec3 u = Vec3(1.0, 1.0, 0.0).normalized();
  double rms = 0.0;
  for (double t = 0.0; t < 60.0; t += 0.1) {
    const RigidState s = tumble.state(t);
    EXPECT_NEAR(s.omega.dot(u), 0.0, 1e-14);
    EXPECT_NEAR(s.alpha.dot(u), 0.0, 1e-14);
    rms += s.omega.squaredNorm();
  }
  EXPECT_GT(std::sqrt(rms / 600.0), 1.0);  // it still tumbles about the other two axes
}

TEST(Motion, TumbleRateHasTheRequestedRms) {
  RandomTumbleParams p;
  p.rate_rms_radps = 2.0;
  p.components = 8;
  p.duration_s = 150.0;
  p.min_frequency_hz = 0.3;
  p.max_frequency_hz = 1.5;
  p.origin_accel_rms_mps2 = 0.0;
  const RandomTumble tumble(p);
  Vec3 sum_sq = Vec3::Zero();
  int n = 0;
  for (double t = 0.0; t <= 150.0; t += 0.05, ++n) sum_sq += tumble.state(t).omega.cwiseAbs2();
  for (int i = 0; i < 3; ++i) EXPECT_NEAR(std::sqrt(sum_sq[i] / n), 2.0, 0.1) << "axis " << i;
  EXPECT_EQ(tumble.state(17.0).origin_accel.norm(), 0.0);
}

TEST(Motion, ProfilesArePureFunctionsOfTime) {
  RandomTumbleParams p;
  p.seed = 42;
  const RandomTumble a(p);
  const RandomTumble b(p);
  const RigidState late = a.state(55.5);  // query a out of order
  const RigidState early = a.state(0.25);
  const RigidState b_early = b.state(0.25);
  const RigidState b_late = b.state(55.5);
  EXPECT_EQ(late.orientation.coeffs(), b_late.orientation.coeffs());
  EXPECT_EQ(early.orientation.coeffs(), b_early.orientation.coeffs());
  EXPECT_EQ(early.omega, b_early.omega);
  EXPECT_EQ(early.origin_accel, b_early.origin_accel);
  p.seed = 43;
  const RandomTumble c(p);
  EXPECT_GT((c.state(0.25).omega - early.omega).norm(), 1e-3);
}

TEST(Motion, TumbleRefusesTimesOutsideItsSpanAndBadParameters) {
  RandomTumbleParams p;
  p.duration_s = 5.0;
  const RandomTumble tumble(p);
  EXPECT_THROW((void)tumble.state(-0.001), std::out_of_range);
  EXPECT_THROW((void)tumble.state(5.001), std::out_of_range);
  EXPECT_NO_THROW((void)tumble.state(5.0));
  RandomTumbleParams bad = p;
  bad.components = 0;
  EXPECT_THROW(RandomTumble{bad}, std::invalid_argument);
  bad = p;
  bad.max_frequency_hz = 100.0;
  EXPECT_THROW(RandomTumble{bad}, std::invalid_argument);
  bad = p;
  bad.zero_rate_about = Vec3::Zero();
  EXPECT_THROW(RandomTumble{bad}, std::invalid_argument);
  SpinRampParams ramp;
  ramp.ramp_duration_s = 0.0;
  EXPECT_THROW(SpinRamp{ramp}, std::invalid_argument);
  ConstantSpinParams spin;
  spin.axis = Vec3::Zero();
  EXPECT_THROW(ConstantSpin{spin}, std::invalid_argument);
}

}  // namespace
}  // namespace omega::sim
