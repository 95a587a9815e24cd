#include "omega/sim/pair_generator.hpp"

#include <gtest/gtest.h>

#include <cstring>
#include <memory>
#include <stdexcept>

#include "omega/sim/pendulum.hpp"
#include "omega/sim/signal_source.hpp"

namespace omega::sim {
namespace {

std::shared_ptr<const MotionProfile> article_swing() {
  PendulumParams p = article_pendulum(30.0, 0.01);
  p.duration_s = 20.0;
  return std::make_shared<PendulumMotion>(p);
}

bool same_bits(const ImuSample& a, const ImuSample& b) {
  return std::memcmp(a.accel_mps2.data(), b.accel_mps2.data(), 3 * sizeof(double)) == 0 &&
         std::memcmp(a.gyro_radps.data(), b.gyro_radps.data(), 3 * sizeof(double)) == 0 &&
         std::memcmp(&a.temperature_c, &b.temperature_c, sizeof(double)) == 0;
}

bool same_pair(const SimPair& a, const SimPair& b) {
  return a.pair.seq == b.pair.seq && a.pair.tick_ns == b.pair.tick_ns &&
         a.pair.raw[0].accel == b.pair.raw[0].accel && a.pair.raw[0].gyro == b.pair.raw[0].gyro &&
         a.pair.raw[1].accel == b.pair.raw[1].accel && a.pair.raw[1].gyro == b.pair.raw[1].gyro &&
         same_bits(a.analog[0], b.analog[0]) && same_bits(a.analog[1], b.analog[1]) &&
         same_bits(a.pair.imu[0], b.pair.imu[0]) && same_bits(a.pair.imu[1], b.pair.imu[1]);
}

PairGeneratorConfig config_1khz(std::uint64_t seed) {
  PairGeneratorConfig c;
  c.sample_rate_hz = 1000.0;
  c.t0_ns = 5'000'000'000;
  c.accel_range = AccelRange::k4g;
  c.gyro_range = GyroRange::k500dps;
  c.noise_seed = seed;
  return c;
}

TEST(PairGenerator, PairsCarryTicksSeqFlagsAndTruth) {
  const auto errors = draw_rig_errors(ErrorSigmas::residual_after_calibration(), 3);
  PairGenerator gen(article_swing(), article_rig(0.533), errors, config_1khz(1));
  EXPECT_EQ(gen.period_ns(), 1'000'000);
  for (std::uint64_t k = 0; k < 50; ++k) {
    const SimPair p = gen.next();
    EXPECT_EQ(p.pair.seq, k);
    EXPECT_EQ(p.pair.tick_ns, 5'000'000'000 + static_cast<MonoNs>(k) * 1'000'000);
    EXPECT_EQ(p.pair.flags, kPairHardwareSync);
    EXPECT_EQ(p.pair.fsync_tag[0], p.pair.fsync_tag[1]);
    EXPECT_DOUBLE_EQ(p.truth.t, static_cast<double>(k) * 1e-3);
    for (std::size_t i = 0; i < 2; ++i) {
      EXPECT_EQ(p.pair.raw[i].accel,
                quantize(p.analog[i], AccelRange::k4g, GyroRange::k500dps).accel);
      const ImuSample si = to_si(p.pair.raw[i], AccelRange::k4g, GyroRange::k500dps);
      EXPECT_TRUE(same_bits(si, p.pair.imu[i]));
      // The analogue output is the truth plus errors: within a few noise sigmas of the mean.
      const Vec3 mean = gen.model(i).accel_mean(p.truth.accel_ideal[i], p.truth.t);
      EXPECT_LT((p.analog[i].accel_mps2 - mean).cwiseAbs().maxCoeff(),
                6.0 * gen.model(i).accel_sigma());
    }
  }
  // At 1 kHz the noise bandwidth defaults to Nyquist, 500 Hz.
  EXPECT_NEAR(gen.model(0).accel_sigma(), noise_sigma(kAccelNoiseDensity, 500.0), 1e-15);
}

TEST(PairGenerator, SameSeedBitIdenticalDifferentSeedDiffers) {
  const auto errors = draw_rig_errors(ErrorSigmas::residual_after_calibration(), 3);
  PairGenerator a(article_swing(), article_rig(0.833), errors, config_1khz(21));
  PairGenerator b(article_swing(), article_rig(0.833), errors, config_1khz(21));
  PairGenerator c(article_swing(), article_rig(0.833), errors, config_1khz(22));
  int differing = 0;
  for (int k = 0; k < 2000; ++k) {
    const SimPair pa = a.next();
    const SimPair pb = b.next();
    const SimPair pc = c.next();
    ASSERT_TRUE(same_pair(pa, pb)) << "pair " << k;
    differing += pa.pair.raw[0].accel != pc.pair.raw[0].accel ? 1 : 0;
  }
  EXPECT_GT(differing, 1800);  // the noise is ~36 counts rms at 4 g
}

TEST(PairGenerator, ResultsDoNotDependOnTheOrderOfRequests) {
  const auto errors = draw_rig_errors(ErrorSigmas::residual_after_calibration(), 3);
  PairGenerator in_order(article_swing(), article_rig(1.133), errors, config_1khz(8));
  const PairGenerator random_access(article_swing(), article_rig(1.133), errors, config_1khz(8));
  std::vector<SimPair> sequence;
  for (int k = 0; k < 500; ++k) sequence.push_back(in_order.next());
  for (const std::uint64_t k : {499u, 0u, 250u, 17u, 17u, 333u}) {
    EXPECT_TRUE(same_pair(random_access.at(k), sequence[k])) << "pair " << k;
  }
}

TEST(PairGenerator, SourceAndGeneratorAgreeSampleForSample) {
  // A fake chip sampling the source at the generator's ticks sees exactly the
  // generator's analogue values.
  const auto motion = article_swing();
  const Rig rig = article_rig(0.533);
  const auto errors = draw_rig_errors(ErrorSigmas::residual_after_calibration(), 9);
  PairGeneratorConfig config = config_1khz(4);
  const PairGenerator gen(motion, rig, errors, config);
  SourceNoise noise;
  noise.seed = 4;
  noise.accel_bandwidth_hz = 500.0;
  noise.gyro_bandwidth_hz = 500.0;
  auto sources = make_sources(motion, rig, errors, noise, config.t0_ns);
  for (const std::uint64_t k : {0u, 1u, 999u, 12345u, 7u}) {  // any order
    const SimPair p = gen.at(k);
    for (std::size_t i = 0; i < 2; ++i) {
      EXPECT_TRUE(same_bits(sources[i]->sample(p.pair.tick_ns), p.analog[i])) << k << "/" << i;
    }
    EXPECT_DOUBLE_EQ(sources[0]->sim_time(p.pair.tick_ns), p.truth.t);
  }
}

TEST(SimulatedImuSource, MapsMonotonicTimeToSimTime) {
  PendulumParams params = article_pendulum(30.0);
  params.release_period_s = 20.0;
  const auto motion = std::make_shared<PendulumMotion>(params);
  const Rig rig = article_rig(0.533);
  const MonoNs t0 = 123'456'789'000;
  SimulatedImuSource source(motion, rig, 0, ImuErrors::ideal(), SourceNoise{}, t0);
  EXPECT_DOUBLE_EQ(source.sim_time(t0 + 1'500'000'000), 1.5);
  // Before t0 the arm is held at the release angle: gravity only, 30 deg.
  const ImuSample held = source.sample(t0 - 1'000'000);
  EXPECT_NEAR(held.accel_mps2.x(), kStandardGravity * std::cos(kPi / 6.0), 1e-12);
  EXPECT_NEAR(held.accel_mps2.z(), kStandardGravity * std::sin(kPi / 6.0), 1e-12);
  EXPECT_EQ(held.gyro_radps.norm(), 0.0);
  // After release, the ideal source reads exactly the truth at the sensor.
  const MonoNs t = t0 + 700'000'000;
  const ImuSample s = source.sample(t);
  const RigTruth truth = source.truth(t);
  EXPECT_LT((s.accel_mps2 - truth.specific_force[0]).norm(), 1e-12);
  EXPECT_LT((s.gyro_radps - truth.state.omega).norm(), 1e-15);
  EXPECT_GT(s.gyro_radps.norm(), 0.5);
  // Days into a periodic run it still answers.
  EXPECT_NO_THROW((void)source.sample(t0 + 3LL * 86400 * kNsPerSecond));
}

TEST(SimulatedImuSource, IsDeterministicWhateverTheCallPattern) {
  const auto motion = article_swing();
  const Rig rig = article_rig(0.533);
  SimulatedImuSource a(motion, rig, 1, ImuErrors::datasheet_noise(), SourceNoise{}, 0);
  SimulatedImuSource b(motion, rig, 1, ImuErrors::datasheet_noise(), SourceNoise{}, 0);
  const ImuSample a2 = a.sample(2'000'125);
  const ImuSample a1 = a.sample(1'000'000);
  const ImuSample b1 = b.sample(1'000'000);
  const ImuSample b2 = b.sample(2'000'125);
  EXPECT_TRUE(same_bits(a1, b1));
  EXPECT_TRUE(same_bits(a2, b2));
  EXPECT_TRUE(same_bits(a.sample(1'000'000), a1));  // asked twice
  EXPECT_FALSE(same_bits(a1, a2));
  // The two sensors' noise streams differ.
  SimulatedImuSource other(motion, rig, 0, ImuErrors::datasheet_noise(), SourceNoise{}, 0);
  const ImuSample o1 = other.sample(1'000'000);
  const RigTruth truth = a.truth(1'000'000);
  EXPECT_NE((a1.accel_mps2 - truth.specific_force[1]).x(),
            (o1.accel_mps2 - truth.specific_force[0]).x());
}

TEST(SimulatedImuSource, HoldsTheBodyOutsideTheProfilesSpan) {
  // A fake chip samples from noexcept code: past the end of a pendulum released
  // once, the source holds the last state and counts it instead of throwing.
  PendulumParams params = article_pendulum(30.0);
  params.duration_s = 1.0;
  const auto motion = std::make_shared<PendulumMotion>(params);
  const Rig rig = article_rig(0.533);
  SimulatedImuSource source(motion, rig, 0, ImuErrors::ideal(), SourceNoise{}, 0);
  const ImuSample inside = source.sample(999'000'000);
  EXPECT_EQ(source.out_of_span_samples(), 0u);
  const ImuSample past = source.sample(2'500'000'000);
  EXPECT_EQ(source.out_of_span_samples(), 1u);
  const RigTruth at_end = rig_truth(*motion, rig, 1.0);
  EXPECT_LT((past.accel_mps2 - at_end.specific_force[0]).norm(), 1e-12);
  EXPECT_GT((inside.accel_mps2 - past.accel_mps2).norm(), 0.0);
  // A tumble is defined from 0 on: before that it is held at its start.
  RandomTumbleParams tumble;
  tumble.duration_s = 2.0;
  const auto tumbling = std::make_shared<RandomTumble>(tumble);
  SimulatedImuSource early(tumbling, rig, 1, ImuErrors::ideal(), SourceNoise{}, 1'000'000'000);
  const ImuSample before = early.sample(0);
  EXPECT_EQ(early.out_of_span_samples(), 1u);
  EXPECT_LT((before.gyro_radps - tumbling->state(0.0).omega).norm(), 1e-15);
}

TEST(SimulatedImuSource, RefusesBadConstruction) {
  const Rig rig = article_rig(0.533);
  EXPECT_THROW(SimulatedImuSource(nullptr, rig, 0, ImuErrors::ideal(), SourceNoise{}, 0),
               std::invalid_argument);
  EXPECT_THROW(SimulatedImuSource(article_swing(), rig, 2, ImuErrors::ideal(), SourceNoise{}, 0),
               std::invalid_argument);
  SourceNoise noise;
  noise.accel_bandwidth_hz = 0.0;
  EXPECT_THROW(SimulatedImuSource(article_swing(), rig, 0, ImuErrors::ideal(), noise, 0),
               std::invalid_argument);
  EXPECT_THROW(PairGenerator(article_swing(), Rig{}, {}, PairGeneratorConfig{}),
               std::invalid_argument);
}

// Quantisation and saturation at every full-scale range, through the
// generator's own path (quantize + to_si, as the chip and driver do).
class RangeTest : public ::testing::TestWithParam<int> {};

TEST_P(RangeTest, QuantisesToHalfAnLsbAndSaturatesBeyondFullScale) {
  const auto accel_range = static_cast<AccelRange>(GetParam());
  const auto gyro_range = static_cast<GyroRange>(GetParam());
  const double accel_fs = accel_full_scale_mps2(accel_range);
  const double gyro_fs = gyro_full_scale_radps(gyro_range);
  const double accel_lsb = kStandardGravity / accel_lsb_per_g(accel_range);
  const double gyro_lsb = kDegToRad / gyro_lsb_per_dps(gyro_range);
  Rig rig;
  rig.sensors[1].position = Vec3(0.5, 0.0, 0.0);  // both sensors near the spin axis
  for (const double fraction : {-1.2, -0.93, -0.31, 0.0, 0.47, 0.999, 1.05}) {
    // Level body spinning about Z; the origin's acceleration sets the X specific force.
    ConstantSpinParams spin;
    spin.axis = Vec3::UnitZ();
    spin.rate_radps = fraction * gyro_fs;
    spin.origin_accel = Vec3(fraction * accel_fs, 0.0, 0.0);
    PairGeneratorConfig config;
    config.accel_range = accel_range;
    config.gyro_range = gyro_range;
    const PairGenerator gen(std::make_shared<ConstantSpin>(spin), rig, {}, config);
    const SimPair p = gen.at(0);
    const ImuSample& si = p.pair.imu[0];
    const RawImu& raw = p.pair.raw[0];
    const double fx = p.analog[0].accel_mps2.x();
    const double wz = p.analog[0].gyro_radps.z();
    if (std::abs(fraction) < 1.0) {
      EXPECT_LE(std::abs(si.accel_mps2.x() - fx), 0.5 * accel_lsb + 1e-12) << fraction;
      EXPECT_LE(std::abs(si.gyro_radps.z() - wz), 0.5 * gyro_lsb + 1e-12) << fraction;
      EXPECT_EQ(raw.accel[0], static_cast<std::int16_t>(std::nearbyint(fx / accel_lsb)));
      EXPECT_FALSE(si.accel_saturated);
      EXPECT_FALSE(si.gyro_saturated);
    } else {
      EXPECT_EQ(raw.accel[0], fraction > 0 ? 32767 : -32768) << fraction;
      EXPECT_EQ(raw.gyro[2], fraction > 0 ? 32767 : -32768) << fraction;
      EXPECT_TRUE(si.accel_saturated);
      EXPECT_TRUE(si.gyro_saturated);
    }
    // Level: Z reads +1 g on every range.
    EXPECT_NEAR(si.accel_mps2.z(), kStandardGravity, 0.5 * accel_lsb + 1e-12);
  }
}

INSTANTIATE_TEST_SUITE_P(AllFourRanges, RangeTest, ::testing::Values(0, 1, 2, 3));

}  // namespace
}  // namespace omega::sim
