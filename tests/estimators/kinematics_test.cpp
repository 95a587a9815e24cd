// The kinematic identities and their inversion (kinematics.hpp), checked
// against the simulator's independent rigid-body truth over many random
// tumbles and rigs.
#include "omega/kinematics.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

#include "omega/sim/motion.hpp"
#include "omega/sim/rig.hpp"

namespace omega {
namespace {

Vec3 random_unit(std::mt19937_64& rng) {
  std::normal_distribution<double> n(0.0, 1.0);
  Vec3 v(n(rng), n(rng), n(rng));
  return v.normalized();
}

/// A rig with both sensors at random places (0.2 .. 1.5 m apart) and
/// randomly rotated mounts: nothing about it is aligned with anything.
sim::Rig random_rig(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> length(0.2, 1.5);
  std::uniform_real_distribution<double> offset(-1.0, 1.0);
  sim::Rig rig;
  const Vec3 p1(offset(rng), offset(rng), offset(rng));
  rig.sensors[0].position = p1;
  rig.sensors[1].position = p1 + length(rng) * random_unit(rng);
  for (auto& sensor : rig.sensors) {
    sensor.body_from_sensor =
        Eigen::AngleAxisd(std::uniform_real_distribution<double>(0, kPi)(rng), random_unit(rng))
            .toRotationMatrix();
  }
  return rig;
}

sim::RandomTumble tumble(std::uint64_t seed, const std::optional<Vec3>& zero_rate_about) {
  sim::RandomTumbleParams p;
  p.seed = seed;
  p.duration_s = 10.0;
  p.rate_rms_radps = 2.0;
  p.mean_rate = Vec3(0.3, -0.2, 0.5);
  p.origin_accel_rms_mps2 = 2.0;
  p.zero_rate_about = zero_rate_about;
  return sim::RandomTumble(p);
}

TEST(BaselineFrame, IsRightHandedOrthonormalWithE2AlongTheProjectedAxis) {
  std::mt19937_64 rng(7);
  for (int i = 0; i < 200; ++i) {
    const Vec3 d = std::uniform_real_distribution<double>(0.01, 3.0)(rng) * random_unit(rng);
    Vec3 axis = random_unit(rng);
    if (std::abs(axis.dot(d.normalized())) > 0.95) axis = d.normalized().unitOrthogonal();
    const BaselineFrame f = make_baseline_frame(d, 2.5 * axis);
    EXPECT_NEAR(f.length_m, d.norm(), 1e-12);
    EXPECT_NEAR((f.d_hat - d.normalized()).norm(), 0.0, 1e-12);
    EXPECT_NEAR((f.frame_to_body.transpose() * f.frame_to_body - Mat3::Identity()).norm(), 0.0,
                1e-12);
    EXPECT_NEAR(f.frame_to_body.determinant(), 1.0, 1e-12);
    const Vec3 projected = axis - axis.dot(f.d_hat) * f.d_hat;
    EXPECT_NEAR((f.e2 - projected.normalized()).norm(), 0.0, 1e-12);
    EXPECT_NEAR((f.e3 - f.d_hat.cross(f.e2)).norm(), 0.0, 1e-12);
    const Vec3 v = random_unit(rng);
    EXPECT_NEAR((f.to_body(f.to_frame(v)) - v).norm(), 0.0, 1e-12);
  }
}

TEST(BaselineFrame, RefusesShortBaselinesAndAxesAlongTheBaseline) {
  EXPECT_THROW(make_baseline_frame(Vec3(0.0005, 0, 0), Vec3::UnitY()), std::invalid_argument);
  EXPECT_THROW(make_baseline_frame(Vec3(NAN, 0, 0), Vec3::UnitY()), std::invalid_argument);
  EXPECT_THROW(make_baseline_frame(Vec3(0.5, 0, 0), Vec3::Zero()), std::invalid_argument);
  // 4 degrees from the baseline is refused, 6 degrees accepted.
  const double a4 = 4.0 * kDegToRad;
  const double a6 = 6.0 * kDegToRad;
  EXPECT_THROW(make_baseline_frame(Vec3(0.5, 0, 0), Vec3(std::cos(a4), std::sin(a4), 0)),
               std::invalid_argument);
  EXPECT_NO_THROW(make_baseline_frame(Vec3(0.5, 0, 0), Vec3(std::cos(a6), std::sin(a6), 0)));
  try {
    make_baseline_frame(Vec3(0.5, 0, 0), Vec3::UnitX());
    FAIL() << "a sign axis along the baseline must be refused";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("perpendicular"), std::string::npos) << e.what();
  }
}

TEST(Kinematics, ForwardModelMatchesTheSimulatorsSpecificForces) {
  std::mt19937_64 rng(11);
  for (std::uint64_t seed = 1; seed <= 20; ++seed) {
    const sim::RandomTumble motion = tumble(seed, std::nullopt);
    const sim::Rig rig = random_rig(rng);
    for (double t : {0.3, 2.2, 7.9}) {
      const sim::RigTruth truth = sim::rig_truth(motion, rig, t);
      const Vec3 expected = truth.specific_force_difference();
      const Vec3 model = rigid_difference(truth.state.omega, truth.state.alpha, rig.baseline());
      EXPECT_NEAR((model - expected).norm(), 0.0, 1e-9 * (1.0 + expected.norm()));
    }
  }
}

// |omega_perp| from delta_a . d_hat, for any rigid motion, to 1e-6 relative.
TEST(Kinematics, RecoversOmegaPerpMagnitudeFromTheBaselineComponent) {
  std::mt19937_64 rng(12);
  int checked = 0;
  for (std::uint64_t seed = 1; seed <= 60; ++seed) {
    const sim::RandomTumble motion = tumble(seed, std::nullopt);
    const sim::Rig rig = random_rig(rng);
    const BaselineFrame frame =
        make_baseline_frame(rig.baseline(), rig.baseline().unitOrthogonal());
    for (int k = 0; k < 25; ++k) {
      const double t = 0.4 * k;
      const sim::RigTruth truth = sim::rig_truth(motion, rig, t);
      const double expected = truth.omega_perp.norm();
      const double got = omega_perp_magnitude(truth.specific_force_difference(), frame);
      ASSERT_NEAR(got, expected, 1e-6 * std::max(expected, 1e-3)) << "seed " << seed << " t " << t;
      EXPECT_NEAR(split_rate(truth.state.omega, frame).parallel, truth.omega_parallel, 1e-12);
      ++checked;
    }
  }
  EXPECT_EQ(checked, 60 * 25);
}

// alpha_perp from the perpendicular components, to 1e-6, when the rate
// about the baseline is zero.
TEST(Kinematics, RecoversAlphaPerpWhenTheRateAboutTheBaselineIsZero) {
  std::mt19937_64 rng(13);
  for (std::uint64_t seed = 1; seed <= 60; ++seed) {
    const sim::Rig rig = random_rig(rng);
    const sim::RandomTumble motion = tumble(seed, rig.baseline());
    const BaselineFrame frame =
        make_baseline_frame(rig.baseline(), rig.baseline().unitOrthogonal());
    for (int k = 0; k < 25; ++k) {
      const sim::RigTruth truth = sim::rig_truth(motion, rig, 0.4 * k);
      ASSERT_LT(std::abs(truth.omega_parallel), 1e-9);
      const DifferenceObservables obs = invert_difference(truth.specific_force_difference(), frame);
      const double scale = std::max(truth.alpha_perp.norm(), 1e-3);
      ASSERT_NEAR((obs.alpha_perp_apparent - truth.alpha_perp).norm(), 0.0, 1e-6 * scale)
          << "seed " << seed;
      ASSERT_NEAR(obs.alpha_perp_apparent.dot(frame.d_hat), 0.0, 1e-9);
      ASSERT_NEAR(obs.omega_perp_sq, truth.omega_perp.squaredNorm(),
                  1e-6 * std::max(truth.omega_perp.squaredNorm(), 1e-3));
    }
  }
}

// With a rate about the baseline the perpendicular components carry the
// cross term w_par (d_hat x omega_perp): the inversion reports exactly that
// term (it does not hide it in alpha), and removes it given w_par.
TEST(Kinematics, ReportsTheCrossTermWhenTheRateAboutTheBaselineIsNotZero) {
  std::mt19937_64 rng(14);
  int significant = 0;
  for (std::uint64_t seed = 1; seed <= 60; ++seed) {
    const sim::Rig rig = random_rig(rng);
    const sim::RandomTumble motion = tumble(seed, std::nullopt);
    const BaselineFrame frame =
        make_baseline_frame(rig.baseline(), rig.baseline().unitOrthogonal());
    for (int k = 0; k < 25; ++k) {
      const sim::RigTruth truth = sim::rig_truth(motion, rig, 0.4 * k);
      const Vec3 delta_a = truth.specific_force_difference();
      const DifferenceObservables obs = invert_difference(delta_a, frame);
      const Vec3 cross = parallel_rate_cross_term(truth.omega_parallel, truth.omega_perp, frame);
      const double scale = std::max(truth.alpha_perp.norm() + cross.norm(), 1e-3);
      ASSERT_NEAR((obs.alpha_perp_apparent - truth.alpha_perp - cross).norm(), 0.0, 1e-6 * scale);
      EXPECT_NEAR(cross.norm(), std::abs(truth.omega_parallel) * truth.omega_perp.norm(), 1e-9);
      const Vec3 corrected =
          alpha_perp_given_parallel_rate(delta_a, frame, truth.omega_parallel, truth.omega_perp);
      ASSERT_NEAR((corrected - truth.alpha_perp).norm(), 0.0, 1e-6 * scale);
      if (cross.norm() > 0.1) {
        // The apparent alpha is then visibly wrong: the report is needed.
        EXPECT_GT((obs.alpha_perp_apparent - truth.alpha_perp).norm(), 0.09);
        ++significant;
      }
    }
  }
  EXPECT_GT(significant, 500) << "the tumbles must exercise the cross term";
}

TEST(Kinematics, SignedRateFollowsTheConfiguredAxis) {
  const BaselineFrame frame = make_baseline_frame(Vec3(0.533, 0, 0), Vec3::UnitY());
  EXPECT_DOUBLE_EQ(signed_rate_about_axis(Vec3(0, 1.5, 0), frame), 1.5);
  EXPECT_DOUBLE_EQ(signed_rate_about_axis(Vec3(0, -1.5, 0), frame), -1.5);
  EXPECT_NEAR(signed_rate_about_axis(Vec3(0, -0.3, 0.4), frame), -0.5, 1e-15);
  // The article's pendulum: rotation about Y, d along +X, alpha = -2 rad/s^2.
  const Vec3 delta_a = rigid_difference(Vec3(0, 1.2, 0), Vec3(0, -2.0, 0), frame.d);
  const DifferenceObservables obs = invert_difference(delta_a, frame);
  EXPECT_NEAR(obs.omega_perp_sq, 1.44, 1e-12);
  EXPECT_NEAR(obs.alpha_perp_apparent.y(), -2.0, 1e-12);
}

}  // namespace
}  // namespace omega
