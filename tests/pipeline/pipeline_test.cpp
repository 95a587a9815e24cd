// The pipeline's mechanics: configuration checks, start-up, determinism,
// faulty and missing pairs, saturation and calibration.
#include "omega/pipeline.hpp"

#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "sim_runs.hpp"

namespace omega {
namespace {

using testing::config_for;
using testing::make_swing;
using testing::SwingSpec;

PipelineConfig valid_config() {
  PipelineConfig c;
  c.baseline_m = Vec3(0.533, 0.0, 0.0);
  return c;
}

void expect_refused(const PipelineConfig& c, const std::string& mention) {
  try {
    Pipeline p(c);
    FAIL() << "accepted a config that should name " << mention;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(mention), std::string::npos) << e.what();
  }
}

TEST(PipelineConfig, RefusesBadSettingsNamingThem) {
  EXPECT_NO_THROW(Pipeline{valid_config()});
  PipelineConfig c = valid_config();
  c.sample_rate_hz = 0.0;
  expect_refused(c, "sample_rate_hz");
  c = valid_config();
  c.filter_order = 9;
  expect_refused(c, "filter_order");
  c = valid_config();
  c.filter_cutoff_hz = 600.0;
  expect_refused(c, "filter_cutoff_hz");
  c = valid_config();
  c.baseline_m = Vec3::Zero();
  expect_refused(c, "baseline");
  c = valid_config();
  c.sign_axis = Vec3::UnitX();
  expect_refused(c, "sign axis");
  c = valid_config();
  c.calibration.accel[1].offset.x() = NAN;
  expect_refused(c, "accelerometer map of sensor 2");
  c = valid_config();
  c.max_gap_s = 0.0;
  expect_refused(c, "max_gap_s");
  c = valid_config();
  c.estimators.fused.converged_sigma_radps = -1.0;
  expect_refused(c, "converged_sigma_radps");
  c = valid_config();
  c.estimators.centripetal.gate_radps = -0.5;
  expect_refused(c, "gate");
}

TEST(Pipeline, WaitsForTheFilterToSettleBeforeEstimating) {
  const sim::PairGenerator gen = make_swing(SwingSpec{});
  Pipeline p(config_for(gen));
  const auto settle = static_cast<long>(std::lround(p.settle_s() * 1000.0));
  EXPECT_GT(settle, 50);  // a 10 Hz low-pass remembers for ~0.1 s
  EXPECT_LT(settle, 400);
  for (long k = 0; k < settle + 5; ++k) {
    const PipelineOutput out = p.process(gen.at(static_cast<std::uint64_t>(k)).pair);
    EXPECT_EQ((out.pipeline_flags & kPipelineRestarted) != 0, k == 0);
    if (k < settle) {
      EXPECT_TRUE(out.pipeline_flags & kPipelineSettling) << k;
      EXPECT_TRUE(std::isnan(out.fused.omega));
      EXPECT_TRUE(std::isnan(out.fused.sigma));
      EXPECT_TRUE(out.fused.flags & kEstNotConverged);
      EXPECT_TRUE(out.accel_mps2[0].allFinite());  // the signals themselves are there
    } else {
      EXPECT_FALSE(out.pipeline_flags & kPipelineSettling) << k;
      EXPECT_TRUE(std::isfinite(out.fused.omega));
      EXPECT_TRUE(std::isfinite(out.centripetal.omega));
      EXPECT_TRUE(std::isfinite(out.tangential.omega));
    }
  }
  EXPECT_GT(p.filter_delay_s(), 0.04);  // order 4 at 10 Hz: about 51 ms
  EXPECT_LT(p.filter_delay_s(), 0.06);
}

// Bitwise equality of every number in two outputs (NaN included).
bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}
bool same_bits(const Vec3& a, const Vec3& b) {
  return same_bits(a.x(), b.x()) && same_bits(a.y(), b.y()) && same_bits(a.z(), b.z());
}
bool same_bits(const Estimate& a, const Estimate& b) {
  return same_bits(a.omega_perp, b.omega_perp) && same_bits(a.omega, b.omega) &&
         same_bits(a.alpha_perp, b.alpha_perp) && same_bits(a.alpha, b.alpha) &&
         same_bits(a.sigma, b.sigma) && a.flags == b.flags;
}
bool same_estimates(const PipelineOutput& a, const PipelineOutput& b) {
  return same_bits(a.fused, b.fused) && same_bits(a.centripetal, b.centripetal) &&
         same_bits(a.tangential, b.tangential) && same_bits(a.accel_mps2[0], b.accel_mps2[0]) &&
         same_bits(a.accel_mps2[1], b.accel_mps2[1]) &&
         same_bits(a.gyro_radps[0], b.gyro_radps[0]) && same_bits(a.gyro_radps[1], b.gyro_radps[1]);
}
bool same(const PipelineOutput& a, const PipelineOutput& b) {
  return same_estimates(a, b) && a.seq == b.seq && a.t_ns == b.t_ns &&
         a.pair_flags == b.pair_flags && a.pipeline_flags == b.pipeline_flags &&
         same_bits(a.dt_s, b.dt_s);
}

TEST(Pipeline, IsDeterministicBitForBit) {
  SwingSpec spec;
  spec.release_deg = 45.0;
  const sim::PairGenerator gen = make_swing(spec);
  std::vector<SamplePair> pairs;
  for (std::uint64_t k = 0; k < 6000; ++k) pairs.push_back(gen.at(k).pair);
  Pipeline a(config_for(gen));
  Pipeline b(config_for(gen));
  std::vector<PipelineOutput> first;
  for (const SamplePair& pair : pairs) first.push_back(a.process(pair));
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    ASSERT_TRUE(same(first[k], b.process(pairs[k]))) << "pair " << k;
  }
  a.reset();
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    ASSERT_TRUE(same(first[k], a.process(pairs[k]))) << "after reset, pair " << k;
  }
}

TEST(Pipeline, HoldsFaultyPairsWithoutTouchingItsState) {
  const sim::PairGenerator gen = make_swing(SwingSpec{});
  Pipeline faulty(config_for(gen));
  Pipeline missing(config_for(gen));  // never sees the faulty pairs at all
  PipelineOutput last_good;
  int held = 0;
  for (std::uint64_t k = 0; k < 5000; ++k) {
    SamplePair pair = gen.at(k).pair;
    const bool fault = k >= 2000 && k % 97 < 3;  // runs of three bad reads
    if (fault) {
      pair.flags |= kPairSensorFault;
      pair.imu[1].accel_mps2 = Vec3::Constant(NAN);  // what a failed read leaves
      const PipelineOutput out = faulty.process(pair);
      EXPECT_TRUE(out.pipeline_flags & kPipelineHeld);
      EXPECT_TRUE(out.fused.flags & kEstInvalidInput);
      EXPECT_TRUE(out.centripetal.flags & kEstInvalidInput);
      EXPECT_TRUE(out.tangential.flags & kEstInvalidInput);
      EXPECT_EQ(out.seq, k);
      EXPECT_TRUE(same_bits(out.fused.omega, last_good.fused.omega));  // held, not invented
      EXPECT_TRUE(same_bits(out.fused.sigma, last_good.fused.sigma));
      ++held;
      continue;
    }
    last_good = faulty.process(pair);
    const PipelineOutput reference = missing.process(pair);
    // Exactly as if the faulty pairs had never arrived.
    ASSERT_TRUE(same(last_good, reference)) << "pair " << k;
  }
  EXPECT_GT(held, 50);
}

TEST(Pipeline, HoldsPairsWhoseTagsDisagreeUnlessToldOtherwise) {
  const sim::PairGenerator gen = make_swing(SwingSpec{});
  PipelineConfig config = config_for(gen);
  Pipeline holding(config);
  config.hold_on_tag_mismatch = false;
  Pipeline passing(config);
  for (std::uint64_t k = 0; k < 500; ++k) {
    SamplePair pair = gen.at(k).pair;
    if (k == 400) pair.flags |= kPairTagMismatch;
    const PipelineOutput h = holding.process(pair);
    const PipelineOutput p = passing.process(pair);
    EXPECT_EQ((h.pipeline_flags & kPipelineHeld) != 0, k == 400);
    EXPECT_FALSE(p.pipeline_flags & kPipelineHeld);
    EXPECT_EQ(p.pair_flags, pair.flags);  // passed through either way
  }
}

TEST(Pipeline, BridgesMissedTicksAndRestartsAfterLongGaps) {
  SwingSpec spec;
  const sim::PairGenerator gen = make_swing(spec);
  Pipeline full(config_for(gen));
  Pipeline gappy(config_for(gen));
  testing::Reference ref(config_for(gen));
  testing::ErrorStats full_errors;
  testing::ErrorStats gappy_errors;
  bool restarted_after_gap = false;
  for (std::uint64_t k = 0; k < 8000; ++k) {
    const sim::SimPair sp = gen.at(k);
    const double r = ref.next(sp);
    const PipelineOutput a = full.process(sp.pair);
    const bool dropped = (k > 2000 && k < 6000 && k % 50 == 0) || (k >= 6000 && k < 6400);
    if (dropped) continue;
    const PipelineOutput b = gappy.process(sp.pair);
    if (k > 2050 && k < 6000 && k % 50 == 1) {
      EXPECT_TRUE(b.pipeline_flags & kPipelineGap) << k;
      EXPECT_NEAR(b.dt_s, 0.002, 1e-12);
      EXPECT_FALSE(b.pipeline_flags & kPipelineRestarted);
    }
    if (k > 2000 && k < 6000) {
      full_errors.add(a.fused, r);
      gappy_errors.add(b.fused, r);
    }
    if (k == 6400) {
      // 0.4 s missing is more than max_gap_s: everything starts again.
      EXPECT_TRUE(b.pipeline_flags & kPipelineRestarted);
      EXPECT_TRUE(b.pipeline_flags & kPipelineSettling);
      restarted_after_gap = true;
    }
  }
  EXPECT_TRUE(restarted_after_gap);
  // One missing pair in fifty costs (almost) no accuracy.
  EXPECT_LT(gappy_errors.rms(), 1.2 * full_errors.rms());
  EXPECT_EQ(gappy_errors.sign_errors, 0);
}

TEST(Pipeline, RestartsWhenTheTickDoesNotAdvance) {
  const sim::PairGenerator gen = make_swing(SwingSpec{});
  Pipeline p(config_for(gen));
  for (std::uint64_t k = 0; k < 300; ++k) p.process(gen.at(k).pair);
  SamplePair again = gen.at(299).pair;
  again.seq = 300;
  EXPECT_TRUE(p.process(again).pipeline_flags & kPipelineRestarted);
}

TEST(Pipeline, FlagsSaturationForAsLongAsTheFilterRemembersIt) {
  const sim::PairGenerator gen = make_swing(SwingSpec{});
  Pipeline p(config_for(gen));
  const auto hold = static_cast<std::uint64_t>(std::lround(p.settle_s() * 1000.0));
  std::uint64_t flagged = 0;
  for (std::uint64_t k = 0; k < 3000; ++k) {
    SamplePair pair = gen.at(k).pair;
    if (k == 1500) pair.imu[0].accel_saturated = true;
    if (k == 2500) pair.imu[1].gyro_saturated = true;
    const PipelineOutput out = p.process(pair);
    const bool expect = k >= 1500 && k <= 1500 + hold;
    EXPECT_EQ((out.fused.flags & kEstSaturatedInput) != 0, expect) << k;
    EXPECT_EQ((out.centripetal.flags & kEstSaturatedInput) != 0, expect) << k;
    if (expect) ++flagged;
    // A saturated gyro does not touch the accelerometer estimates.
    EXPECT_EQ((out.pipeline_flags & kPipelineGyroSaturated) != 0, k >= 2500 && k <= 2500 + hold);
  }
  EXPECT_EQ(flagged, hold + 1);
}

TEST(Pipeline, AppliesTheCalibrationAtOnceWithoutRestarting) {
  // Sensor 2 with known errors; the pipeline given their exact inverse must
  // see the true specific force (no noise here, only quantisation).
  SwingSpec spec;
  spec.with_errors = false;
  spec.with_noise = false;
  sim::ImuErrors bad = sim::ImuErrors::ideal();
  bad.accel.scale = Vec3(1.01, 0.98, 1.02);
  bad.accel.misalignment = sim::misalignment_matrix(Vec3(0.01, -0.02, 0.015), Vec3(0.005, 0, 0));
  bad.accel.bias = Vec3(0.2, -0.1, 0.3);
  const sim::PairGenerator clean = make_swing(spec);
  const sim::PairGenerator gen(testing::make_swing_motion(spec), clean.rig(),
                               {sim::ImuErrors::ideal(), bad}, clean.config());

  CalibrationSet exact;
  const Mat3 gain = bad.accel.gain();
  exact.accel[1].matrix = gain.inverse();
  exact.accel[1].offset = -gain.inverse() * bad.accel.bias;
  ASSERT_EQ(validate_calibration(exact), "");

  PipelineConfig config = config_for(gen);
  Pipeline p(config);
  Pipeline truth(config);  // fed the error-free pairs
  for (std::uint64_t k = 0; k < 3000; ++k) {
    if (k == 1500) {
      EXPECT_TRUE(p.set_calibration(exact));
      CalibrationSet broken = exact;
      broken.accel[0].matrix(1, 1) = INFINITY;
      EXPECT_FALSE(p.set_calibration(broken));  // refused, the exact one stays
      EXPECT_NE(validate_calibration(broken).find("sensor 1"), std::string::npos);
    }
    const PipelineOutput out = p.process(gen.at(k).pair);
    const PipelineOutput expected = truth.process(clean.at(k).pair);
    if (k >= 1500) {
      EXPECT_FALSE(out.pipeline_flags & kPipelineRestarted);
      EXPECT_NEAR((out.accel_mps2[1] - expected.accel_mps2[1]).norm(), 0.0, 2e-3) << k;
    } else if (k > 200) {
      EXPECT_GT((out.accel_mps2[1] - expected.accel_mps2[1]).norm(), 0.1);
    }
  }
  EXPECT_TRUE(p.config().calibration.accel[1].matrix.isApprox(exact.accel[1].matrix));
}

}  // namespace
}  // namespace omega
