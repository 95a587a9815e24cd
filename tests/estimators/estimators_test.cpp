// The three estimators on exact, noise-free inputs: the simulator's true
// specific forces, fed straight in (no filter, no quantisation). They must
// converge to the truth; the article's methods show their known faults.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <memory>
#include <stdexcept>

#include "omega/estimators.hpp"
#include "omega/sim/motion.hpp"
#include "omega/sim/pendulum.hpp"
#include "omega/sim/rig.hpp"

namespace omega {
namespace {

EstimatorContext context_for(const Vec3& baseline, double rate_hz,
                             const Vec3& axis = Vec3::UnitY()) {
  EstimatorContext c;
  c.frame = make_baseline_frame(baseline, axis);
  c.sample_rate_hz = rate_hz;
  return c;
}

struct Sample {
  double t;
  sim::RigTruth truth;
  EstimatorInput input;
};

/// Feeds `visit` the truth and the matching estimator input at every tick.
void run(const sim::MotionProfile& motion, const sim::Rig& rig, double rate_hz, double t0,
         double duration, const std::function<void(const Sample&)>& visit,
         const Vec3& extra_bias_2 = Vec3::Zero()) {
  const auto n = static_cast<long>(std::lround(duration * rate_hz));
  for (long k = 0; k < n; ++k) {
    const double t = t0 + static_cast<double>(k) / rate_hz;
    Sample s{t, sim::rig_truth(motion, rig, t), {}};
    s.input.dt_s = k == 0 ? 0.0 : 1.0 / rate_hz;
    s.input.accel1_mps2 = s.truth.specific_force[0];
    s.input.accel2_mps2 = s.truth.specific_force[1] + extra_bias_2;
    s.input.omega_parallel_radps = s.truth.omega_parallel;
    visit(s);
  }
}

double true_signed_rate(const sim::RigTruth& truth, const BaselineFrame& frame) {
  return signed_rate_about_axis(truth.omega_perp, frame);
}

// ------------------------------------------------------------- tangential

TEST(Tangential, IntegratesAlphaExactlyOnNoiseFreeInput) {
  const sim::PendulumMotion motion(sim::article_pendulum(30.0));
  const sim::Rig rig = sim::article_rig(0.533);
  const EstimatorContext ctx = context_for(rig.baseline(), 1000.0);
  TangentialEstimator est(ctx);
  double worst = 0.0;
  double sigma_1s = 0.0;
  double sigma_10s = 0.0;
  run(motion, rig, 1000.0, 0.0, 10.0, [&](const Sample& s) {
    const Estimate e = est.update(s.input);
    worst = std::max(worst, std::abs(e.omega - true_signed_rate(s.truth, ctx.frame)));
    EXPECT_NEAR(e.alpha, s.truth.state.alpha.y(), 1e-9);
    if (std::abs(s.t - 1.0) < 1e-9) sigma_1s = e.sigma;
    sigma_10s = e.sigma;
  });
  EXPECT_LT(worst, 2e-5);
  // Its sigma grows: the integration has nothing to stop the drift.
  EXPECT_GT(sigma_10s, 5.0 * sigma_1s);
}

TEST(Tangential, DriftsWithADifferentialBias) {
  const sim::PendulumMotion motion(sim::article_pendulum(30.0));
  const sim::Rig rig = sim::article_rig(0.533);
  const EstimatorContext ctx = context_for(rig.baseline(), 1000.0);
  TangentialEstimator est(ctx);
  double last_error = 0.0;
  // 5 mg on the tangential axis of sensor 2: 0.092 rad/s^2 of false alpha.
  run(
      motion, rig, 1000.0, 0.0, 10.0,
      [&](const Sample& s) {
        last_error = est.update(s.input).omega - true_signed_rate(s.truth, ctx.frame);
      },
      Vec3(0.0, 0.0, 5e-3 * kStandardGravity));
  EXPECT_NEAR(std::abs(last_error), 5e-3 * kStandardGravity / 0.533 * 10.0, 0.01);
}

// ------------------------------------------------------------ centripetal

TEST(Centripetal, MatchesTheMagnitudeOutsideTheGateWithTheRightSign) {
  const sim::PendulumMotion motion(sim::article_pendulum(30.0));
  const sim::Rig rig = sim::article_rig(0.533);
  const EstimatorContext ctx = context_for(rig.baseline(), 1000.0);
  CentripetalEstimator est(ctx, CentripetalConfig{0.1});
  EXPECT_DOUBLE_EQ(est.gate_radps(), 0.1);
  int gated = 0;
  int signed_ok = 0;
  run(motion, rig, 1000.0, 0.0, 10.0, [&](const Sample& s) {
    const Estimate e = est.update(s.input);
    const double truth = true_signed_rate(s.truth, ctx.frame);
    if (std::abs(truth) < 0.1) {
      ASSERT_TRUE(e.flags & kEstGated) << s.t;
      ASSERT_EQ(e.omega, 0.0);
      ++gated;
    } else {
      ASSERT_FALSE(e.flags & kEstGated) << s.t;
      ASSERT_TRUE(e.flags & kEstSignFromRule);
      ASSERT_NEAR(e.omega, truth, 1e-9) << s.t;  // sign included
      ASSERT_FALSE(e.flags & kEstNotConverged);
      ++signed_ok;
    }
  });
  EXPECT_GT(gated, 100);  // the dead zone at every turning point
  EXPECT_GT(signed_ok, 9000);
}

TEST(Centripetal, StartingAboveTheGateTheSignIsUnknownUntilTheRuleDecides) {
  const sim::PendulumMotion motion(sim::article_pendulum(30.0));
  const sim::Rig rig = sim::article_rig(0.533);
  const EstimatorContext ctx = context_for(rig.baseline(), 1000.0);
  CentripetalEstimator est(ctx, CentripetalConfig{0.1});
  bool decided = false;
  // Start at the bottom of the swing (|omega| at its peak, alpha ~ 0).
  const double period = 2.553;
  run(motion, rig, 1000.0, period / 4.0, 3.0, [&](const Sample& s) {
    const Estimate e = est.update(s.input);
    if (e.flags & kEstGated) return;
    if (e.flags & kEstNotConverged) {
      ASSERT_FALSE(decided);
      EXPECT_NEAR(e.sigma, std::abs(e.omega), 1e-12);  // no claim about the sign
    } else {
      decided = true;
      ASSERT_NEAR(e.omega, true_signed_rate(s.truth, ctx.frame), 1e-9);
    }
  });
  EXPECT_TRUE(decided);
}

TEST(Centripetal, RefusesANegativeGateAndChoosesOneFromTheNoise) {
  const EstimatorContext ctx = context_for(Vec3(0.533, 0, 0), 1000.0);
  EXPECT_THROW(CentripetalEstimator(ctx, CentripetalConfig{-0.1}), std::invalid_argument);
  EstimatorContext filtered = ctx;
  filtered.filter_noise_gain = 0.0125;  // a 10 Hz low-pass at 1 kHz
  const CentripetalEstimator automatic(filtered, CentripetalConfig{});
  // sqrt(3 sigma) of y1's filtered noise: 2 * (400 ug)^2 * 500 Hz * G / D^2.
  const double sigma =
      std::sqrt(2.0 * std::pow(400e-6 * kStandardGravity, 2) * 500.0 * 0.0125) / 0.533;
  EXPECT_NEAR(automatic.gate_radps(), std::sqrt(3.0 * sigma), 1e-12);
}

// ------------------------------------------------------------------ fused

TEST(Fused, ConvergesToTheTruthOnANoiseFreeSwing) {
  const sim::PendulumMotion motion(sim::article_pendulum(45.0));
  const sim::Rig rig = sim::article_rig(0.833);
  const EstimatorContext ctx = context_for(rig.baseline(), 1000.0);
  FusedEstimator est(ctx, FusedConfig{});
  double worst = 0.0;
  double late_sq = 0.0;
  long late = 0;
  double tracking_from = -1.0;
  run(motion, rig, 1000.0, 0.0, 10.0, [&](const Sample& s) {
    const Estimate e = est.update(s.input);
    const double truth = true_signed_rate(s.truth, ctx.frame);
    if (!est.tracking()) {
      // Released at t = 0, the body is moving from the first sample: the
      // hypotheses about its sign are told apart, and until then the
      // estimate claims no sign.
      EXPECT_LT(s.t, 1.5);
      EXPECT_TRUE(e.flags & kEstNotConverged);
      EXPECT_GE(e.sigma, std::abs(e.omega));
      return;
    }
    if (tracking_from < 0.0) tracking_from = s.t;
    worst = std::max(worst, std::abs(e.omega - truth));
    if (s.t > 5.0) {
      late_sq += (e.omega - truth) * (e.omega - truth);
      ++late;
    }
    // alpha is the measured one less the estimated errors: well within their
    // prior (0.08 rad/s^2 for the bias alone), the hypotheses having merged.
    EXPECT_NEAR(e.alpha, s.truth.state.alpha.y(), 5e-3 * std::abs(s.truth.state.alpha.y()) + 5e-3);
    EXPECT_NEAR(e.omega_perp.x(), 0.0, 1e-12);
    EXPECT_NEAR(e.omega_perp.z(), 0.0, 1e-12);
    // Converged once a consistency window (1 s) has been seen.
    if (s.t > tracking_from + 1.05) {
      EXPECT_FALSE(e.flags & kEstNotConverged) << s.t;
    }
    EXPECT_FALSE(e.flags & kEstSignUnknown) << s.t;
  });
  // The first swing carries what the error model has not learned yet; then
  // it converges.
  EXPECT_LT(worst, 5e-3);
  EXPECT_LT(std::sqrt(late_sq / late), 2e-4);
}

// The gyros as the sign's witness, fed the true rate: a swing started at
// its fastest is settled by them at once. Fed the opposite of the truth (a
// gyro mounted the other way up), they cannot make a wrong sign converged:
// the accelerometers' own evidence keeps finding the filter inconsistent.
TEST(Fused, TheGyrosSettleTheSignAndCannotImposeAWrongOne) {
  const sim::PendulumMotion motion(sim::article_pendulum(45.0));
  const sim::Rig rig = sim::article_rig(0.833);
  const EstimatorContext ctx = context_for(rig.baseline(), 1000.0);
  FusedConfig config;
  config.sign_from_gyro = true;
  for (const double gyro_sign : {1.0, -1.0}) {
    FusedEstimator est(ctx, config);
    long converged = 0;
    long converged_wrong = 0;
    long settled = 0;
    long inconsistent = 0;
    double first_tracking_s = -1.0;
    // From 2 s after the release, near the bottom of a swing: |omega| is at
    // its largest (about 100 deg/s), far beyond twice the 20 deg/s bound.
    run(motion, rig, 1000.0, 2.0, 8.0, [&](Sample s) {
      const double truth = true_signed_rate(s.truth, ctx.frame);
      s.input.gyro_rate_e2_radps = gyro_sign * s.truth.state.omega.dot(ctx.frame.e2);
      const Estimate e = est.update(s.input);
      if ((e.flags & kEstInconsistent) != 0) ++inconsistent;
      if (est.tracking() && first_tracking_s < 0.0) first_tracking_s = s.t - 2.0;
      if ((e.flags & kEstNotConverged) != 0) return;
      ++converged;
      if ((e.flags & kEstSignFromGyro) != 0) ++settled;
      if (std::abs(e.omega - truth) > 5.0 * e.sigma + 0.02) ++converged_wrong;
    });
    SCOPED_TRACE(::testing::Message() << "gyro sign " << gyro_sign);
    EXPECT_EQ(converged_wrong, 0);
    if (gyro_sign > 0.0) {
      EXPECT_GT(converged, 6000);
      EXPECT_EQ(settled, converged);
      EXPECT_GE(first_tracking_s, 0.0);
      EXPECT_LT(first_tracking_s, 0.2);
      EXPECT_EQ(inconsistent, 0);
    } else {
      EXPECT_GT(inconsistent, 0);
    }
  }
}

TEST(Fused, RemovesAConstantDifferentialBiasThatTheTangentialIntegrates) {
  const sim::PendulumMotion motion(sim::article_pendulum(30.0));
  const sim::Rig rig = sim::article_rig(0.533);
  const EstimatorContext ctx = context_for(rig.baseline(), 1000.0);
  FusedEstimator fused(ctx, FusedConfig{});
  TangentialEstimator tangential(ctx);
  const Vec3 bias(0.03, 0.0, -0.04);  // m/s^2 on sensor 2: 3 and 4 mg
  double fused_late = 0.0;
  double tangential_late = 0.0;
  long late = 0;
  run(
      motion, rig, 1000.0, 0.0, 30.0,
      [&](const Sample& s) {
        const double truth = true_signed_rate(s.truth, ctx.frame);
        const double f = fused.update(s.input).omega - truth;
        const double t = tangential.update(s.input).omega - truth;
        if (s.t > 20.0) {
          fused_late += f * f;
          tangential_late += t * t;
          ++late;
        }
      },
      bias);
  fused_late = std::sqrt(fused_late / late);
  tangential_late = std::sqrt(tangential_late / late);
  EXPECT_LT(fused_late, 5e-3);
  EXPECT_GT(tangential_late, 1.5);  // 0.075 rad/s^2 for 25 s
  const Vec3 b = fused.differential_bias_frame_mps2();
  EXPECT_NEAR(b.x(), bias.x(), 0.01);
  EXPECT_NEAR(b.z(), bias.z(), 0.01);
  EXPECT_TRUE(std::isnan(b.y()));  // not estimated in the fixed-axis model
}

/// A tumble whose rate about the baseline is zero: omega_perp turns in the
/// plane perpendicular to d, which only the general rate model follows.
sim::RandomTumble planar_tumble(std::uint64_t seed, const std::optional<Vec3>& zero_about) {
  sim::RandomTumbleParams p;
  p.seed = seed;
  p.duration_s = 40.0;
  p.rate_rms_radps = 1.0;
  p.min_frequency_hz = 0.05;
  p.max_frequency_hz = 0.5;
  p.origin_accel_rms_mps2 = 1.0;
  p.zero_rate_about = zero_about;
  return sim::RandomTumble(p);
}

TEST(Fused, GeneralModelFollowsATumbleStartedInMotion) {
  const sim::Rig rig = sim::article_rig(0.833);
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const sim::RandomTumble motion = planar_tumble(seed, rig.baseline());
    const EstimatorContext ctx = context_for(rig.baseline(), 500.0);
    FusedConfig config;
    config.rate_model = RateModel::kGeneral;
    FusedEstimator est(ctx, config);
    double late_sq = 0.0;
    long late = 0;
    bool tracked = false;
    run(motion, rig, 500.0, 0.0, 40.0, [&](const Sample& s) {
      const Estimate e = est.update(s.input);
      tracked = tracked || est.tracking();
      if (!est.tracking() && !(e.flags & kEstInconsistent)) {
        // Sign and direction still unknown: the estimate claims nothing.
        EXPECT_TRUE(e.flags & kEstNotConverged);
        EXPECT_GE(e.sigma, std::abs(e.omega));
      }
      if (s.t > 20.0) {
        late_sq += (e.omega_perp - s.truth.omega_perp).squaredNorm();
        ++late;
      }
    });
    EXPECT_TRUE(tracked) << "seed " << seed;
    EXPECT_LT(std::sqrt(late_sq / late), 0.02) << "seed " << seed;
  }
}

TEST(Fused, FlagsCrossTermsAndCanRemoveThemWithTheGyroRate) {
  const sim::Rig rig = sim::article_rig(0.833);
  const sim::RandomTumble motion = planar_tumble(5, std::nullopt);  // rate about d too
  const EstimatorContext ctx = context_for(rig.baseline(), 500.0);
  FusedConfig plain;
  plain.rate_model = RateModel::kGeneral;
  FusedConfig removing = plain;
  removing.remove_cross_terms_with_gyro = true;
  FusedEstimator fused_plain(ctx, plain);
  FusedEstimator fused_removing(ctx, removing);
  CentripetalEstimator centripetal(ctx, CentripetalConfig{0.1});
  TangentialEstimator tangential(ctx);
  double plain_sq = 0.0;
  double removing_sq = 0.0;
  long late = 0;
  long flagged = 0;
  long strong = 0;
  run(motion, rig, 500.0, 0.0, 40.0, [&](const Sample& s) {
    const Estimate p = fused_plain.update(s.input);
    const Estimate r = fused_removing.update(s.input);
    const Estimate c = centripetal.update(s.input);
    tangential.update(s.input);
    const double cross = std::abs(s.truth.omega_parallel) * s.truth.omega_perp.norm();
    if (cross > 3.0 * ctx.cross_term_flag_radps2 && !(c.flags & kEstGated)) {
      ++strong;
      if ((c.flags & kEstParallelRateCrossTerms) && (r.flags & kEstParallelRateCrossTerms)) {
        ++flagged;
      }
    }
    if (cross < 0.3 * ctx.cross_term_flag_radps2) {
      EXPECT_FALSE(c.flags & kEstParallelRateCrossTerms) << s.t;
    }
    if (s.t > 20.0) {
      plain_sq += (p.omega_perp - s.truth.omega_perp).squaredNorm();
      removing_sq += (r.omega_perp - s.truth.omega_perp).squaredNorm();
      ++late;
    }
  });
  ASSERT_GT(strong, 1000);
  EXPECT_GT(static_cast<double>(flagged) / static_cast<double>(strong), 0.95);
  // Ignoring the cross terms integrates the wrong alpha; removing them with
  // the gyro's rate about the baseline recovers the truth.
  EXPECT_LT(std::sqrt(removing_sq / late), 0.03);
  EXPECT_GT(std::sqrt(plain_sq / late), 5.0 * std::sqrt(removing_sq / late));
}

TEST(Fused, RefusesBadTunings) {
  const EstimatorContext ctx = context_for(Vec3(0.533, 0, 0), 1000.0);
  FusedConfig c;
  c.converged_sigma_radps = 0.0;
  EXPECT_THROW(FusedEstimator(ctx, c), std::invalid_argument);
  c = FusedConfig{};
  c.still_blocks = 0;
  EXPECT_THROW(FusedEstimator(ctx, c), std::invalid_argument);
  c = FusedConfig{};
  c.rate_model_noise = -1.0;
  EXPECT_THROW(FusedEstimator(ctx, c), std::invalid_argument);
  c = FusedConfig{};
  c.coast_jerk_sigma_radps3 = NAN;
  try {
    FusedEstimator bad(ctx, c);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("coast_jerk_sigma_radps3"), std::string::npos);
  }
}

TEST(Fused, CoastsOverSaturatedInputAndSaysSo) {
  const sim::PendulumMotion motion(sim::article_pendulum(30.0));
  const sim::Rig rig = sim::article_rig(0.533);
  const EstimatorContext ctx = context_for(rig.baseline(), 1000.0);
  FusedEstimator est(ctx, FusedConfig{});
  double sigma_before = 0.0;
  double sigma_after = 0.0;
  double worst_after = 0.0;
  run(motion, rig, 1000.0, 0.0, 8.0, [&](const Sample& s) {
    EstimatorInput in = s.input;
    const bool saturated = s.t >= 5.0 && s.t < 5.05;
    if (saturated) {
      in.saturated = true;
      in.accel2_mps2 = Vec3::Constant(2.0 * kStandardGravity);  // clipped garbage
    }
    const Estimate e = est.update(in);
    const double truth = true_signed_rate(s.truth, ctx.frame);
    if (saturated) {
      EXPECT_TRUE(e.flags & kEstSaturatedInput);
      EXPECT_LT(std::abs(e.omega - truth), 3.0 * e.sigma + 1e-3) << s.t;
    } else {
      EXPECT_FALSE(e.flags & kEstSaturatedInput);
    }
    if (std::abs(s.t - 4.999) < 1e-9) sigma_before = e.sigma;
    if (std::abs(s.t - 5.049) < 1e-9) sigma_after = e.sigma;
    if (s.t > 5.05) worst_after = std::max(worst_after, std::abs(e.omega - truth));
  });
  EXPECT_GT(sigma_after, sigma_before);  // alpha was not measured
  EXPECT_LT(worst_after, 0.01);          // and the garbage never got in
}

}  // namespace
}  // namespace omega
