// Pairs from two FIFO streams on clocks 2 % apart, strobed at 200 Hz: every sample of chip 0
// becomes one pair, chip 1 is interpolated to its instant within the 20 us
// the FIFO mode promises, time never runs backwards, and a stream that
// restarts or stops is flagged rather than paired with the wrong samples.
//
// Each frame carries its true sample time in accel x (seconds), so the
// interpolated partner's accel x is the instant its values describe.
#include "omega/fifo_alignment.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <random>
#include <vector>

namespace omega {
namespace {

constexpr double kAlignPeriodNs = 1e6;  // 1 kHz
constexpr MonoNs kStrobeWidthNs = 200'000;
constexpr MonoNs kReadPeriodNs = 5'000'000;
constexpr MonoNs kStartNs = 1'000'000'000;

/// One chip sampling on its own clock into a FIFO, strobed on FSYNC.
struct StreamChip {
  double phase_ns;  ///< after kStartNs
  double period_ns;
  double drift_per_s = 0.0;  ///< relative change of the period per second
  std::int64_t next = 0;     ///< next sample not yet drained
  std::uint64_t drained_upto_ns = 0;
  bool stopped = false;
  bool fsync_wired = true;  ///< false: the FSYNC wire is loose, no strobe is latched
  bool fresh = true;        ///< the FIFO was (re)started: the next frames begin a stream

  [[nodiscard]] double at(std::int64_t n) const {
    // A period that changes linearly in time: t(n) = phase + P n (1 + d P n / 2).
    const double base = period_ns * static_cast<double>(n);
    return static_cast<double>(kStartNs) + phase_ns +
           base * (1.0 + 0.5 * drift_per_s * base * 1e-9);
  }
  /// Frames sampled up to `now`, with the FSYNC latch of each.
  std::vector<FifoFrame> drain(double now, const std::vector<double>& edges) {
    std::vector<FifoFrame> frames;
    if (stopped) return frames;
    while (at(next) <= now) {
      const double t = at(next);
      const double previous = next == 0 ? -1e18 : at(next - 1);
      FifoFrame f;
      f.si.accel_mps2.x() = t * 1e-9;
      // The latch: an edge since the previous sample, or the pin still high.
      for (double edge : edges) {
        const bool rose_since = edge > previous && edge <= t;
        const bool still_high = edge <= t && t < edge + static_cast<double>(kStrobeWidthNs);
        if ((rose_since || still_high) && fsync_wired) f.fsync_tag = 1;
      }
      frames.push_back(f);
      ++next;
    }
    return frames;
  }
};

struct AlignmentRun {
  std::vector<AlignedPair> pairs;
  AlignmentStatus status;
};

/// The chips' nominal sample period, and the reads, each strobing FSYNC.
struct Cadence {
  double sample_period_ns = kAlignPeriodNs;
  MonoNs read_period_ns = kReadPeriodNs;
};

/// Strobes (dithered over a sample period) and drains every read period, for `seconds`.
/// `each_drain` may change the chips between drains.
template <typename Hook>
AlignmentRun align(std::array<StreamChip, 2> chips, double seconds, Hook each_drain,
                   bool shared_clock = false, Cadence cadence = {}) {
  AlignmentConfig config;
  config.nominal_period_ns = cadence.sample_period_ns;
  config.shared_clock = shared_clock;
  FifoAligner aligner(config);
  AlignmentRun result;
  std::vector<double> edges;
  double next_strobe = static_cast<double>(kStartNs) + 7.3e6;
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> jitter(0.0, 300e3);
  std::uniform_real_distribution<double> dither(0.0, cadence.sample_period_ns);
  const auto end = static_cast<MonoNs>(kStartNs + seconds * 1e9);
  for (MonoNs now = kStartNs; now < end; now += cadence.read_period_ns) {
    while (next_strobe <= static_cast<double>(now)) {
      // The strobes are dithered over a sample period, so that their edges
      // fall at every phase of both chips' clocks; the edge is known to
      // within the write call's 2 us.
      const double edge = next_strobe + dither(rng);
      edges.push_back(edge);
      aligner.add_strobe(static_cast<MonoNs>(edge) - 1'000, static_cast<MonoNs>(edge) + 1'000);
      next_strobe += static_cast<double>(cadence.read_period_ns);
    }
    each_drain(now, chips);
    const auto drain_at = static_cast<double>(now) + jitter(rng);  // the reader wakes late
    for (std::size_t c = 0; c < 2; ++c) {
      std::vector<FifoFrame> frames = chips[c].drain(drain_at, edges);
      const bool restarted = chips[c].fresh && !frames.empty();
      if (restarted) chips[c].fresh = false;
      aligner.add_batch({.chip = c,
                         .restarted = restarted,
                         .counted_ns = static_cast<MonoNs>(drain_at) + 50'000,
                         .frames_left = 0,
                         .frames = frames});
    }
    AlignedPair pair;
    while (aligner.next_pair(pair)) result.pairs.push_back(pair);
  }
  result.status = aligner.status();
  return result;
}

AlignmentRun align(std::array<StreamChip, 2> chips, double seconds, bool shared_clock = false) {
  return align(
      chips, seconds, [](MonoNs, std::array<StreamChip, 2>&) {}, shared_clock);
}

double skew_ns(const AlignedPair& p) {
  return (p.imu[1].accel_mps2.x() - p.imu[0].accel_mps2.x()) * 1e9;
}

/// The pairs from `from_ns` on: how many had their timing established, the
/// RMS skew of those, and how many had not.
struct SettledSkew {
  std::size_t pairs = 0;
  double rms_ns = 0.0;
  std::size_t unestablished = 0;
};
SettledSkew settled_skew(const std::vector<AlignedPair>& pairs, MonoNs from_ns) {
  SettledSkew s;
  double sum2 = 0.0;
  for (const AlignedPair& p : pairs) {
    if (p.t_ns < from_ns) continue;
    if (!p.timing_established) {
      ++s.unestablished;
      continue;
    }
    sum2 += skew_ns(p) * skew_ns(p);
    ++s.pairs;
  }
  if (s.pairs > 0) s.rms_ns = std::sqrt(sum2 / static_cast<double>(s.pairs));
  return s;
}

TEST(FifoAlignment, ClocksTwoPercentApartPairWithinTwentyMicroseconds) {
  const AlignmentRun r = align(
      {StreamChip{123'456.0, kAlignPeriodNs * 0.99}, StreamChip{789'012.0, kAlignPeriodNs * 1.01}},
      20.0);
  ASSERT_TRUE(r.status.established[0] && r.status.established[1]);
  const SettledSkew s = settled_skew(r.pairs, kStartNs + 2'000'000'000);
  ASSERT_GT(s.pairs, 15'000u);
  EXPECT_EQ(s.unestablished, 0u);
  EXPECT_LT(s.rms_ns, 20e3) << "RMS skew in ns";
  double worst_time_error = 0.0;
  for (const AlignedPair& p : r.pairs) {
    if (p.t_ns < kStartNs + 2'000'000'000) continue;
    worst_time_error = std::max(
        worst_time_error, std::abs(static_cast<double>(p.t_ns) - p.imu[0].accel_mps2.x() * 1e9));
  }
  EXPECT_LT(worst_time_error, 100e3) << "a pair's time is its sample's instant";
  EXPECT_NEAR(r.status.clock_ratio, 1.01 / 0.99, 1e-5);
  EXPECT_NEAR(r.status.period_ns[0], kAlignPeriodNs * 0.99, 10.0);
  EXPECT_GT(r.status.skew_estimate_ns, 0.0);
  EXPECT_LT(r.status.skew_estimate_ns, 50e3);
}

TEST(FifoAlignment, StrobesTwoSamplePeriodsApartAreEachMatchedToTheirOwnTag) {
  // 200 Hz chips read, and strobed, every 10 ms with the strobes dithered
  // over a sample period: one to three periods from one strobe to the next.
  // A tag lies up to a period after its edge: matched to the strobe nearest
  // its frame's rough time, it takes the next strobe as often as its own and
  // no clock is established (KernelOmegad's FIFO test runs this cadence).
  const Cadence slow{.sample_period_ns = 5e6, .read_period_ns = 10'000'000};
  const AlignmentRun r = align(
      {StreamChip{1'234'567.0, 5e6}, StreamChip{3'456'789.0, 5e6 / 1.005}}, 20.0,
      [](MonoNs, std::array<StreamChip, 2>&) {}, false, slow);
  ASSERT_TRUE(r.status.established[0] && r.status.established[1]);
  // Before a clock is fitted a frame's rough time leaves a tag within a
  // period of two strobes now and then; a fitted clock places it exactly.
  EXPECT_LE(r.status.contradictions[0] + r.status.contradictions[1], 4u);
  // A window of 256 tags spans 2.6 s; one tag matched to the wrong strobe
  // tilts it by about 2e-3.
  EXPECT_NEAR(r.status.clock_ratio, 1.0 / 1.005, 2e-4);
  const SettledSkew s = settled_skew(r.pairs, kStartNs + 4'000'000'000);
  ASSERT_GT(s.pairs, 3'000u);
  EXPECT_EQ(s.unestablished, 0u);
  // A tag matched to the wrong strobe would put a chip's clock a whole
  // period (5 000 us) off.
  EXPECT_LT(s.rms_ns, 100e3) << "RMS skew in ns";
  std::printf("200 Hz, strobes every 10 ms: skew %.1f us RMS, contradictions %llu/%llu\n",
              s.rms_ns / 1e3, static_cast<unsigned long long>(r.status.contradictions[0]),
              static_cast<unsigned long long>(r.status.contradictions[1]));
}

TEST(FifoAlignment, EveryChipZeroSampleIsOnePairInOrder) {
  const AlignmentRun r =
      align({StreamChip{0.0, kAlignPeriodNs * 1.005}, StreamChip{400'000.0, kAlignPeriodNs}}, 5.0);
  ASSERT_GT(r.pairs.size(), 4'900u);
  for (std::size_t i = 1; i < r.pairs.size(); ++i) {
    ASSERT_EQ(r.pairs[i].index, r.pairs[i - 1].index + 1) << "pair " << i;
    ASSERT_GT(r.pairs[i].t_ns, r.pairs[i - 1].t_ns) << "pair " << i;
  }
  EXPECT_TRUE(r.pairs.front().stream_start);
  EXPECT_FALSE(r.pairs.front().timing_established) << "no clock is known at the first sample";
  // Only chip 0's first sample, taken before chip 1's stream began.
  EXPECT_LE(r.status.frames_dropped, 1u);
}

TEST(FifoAlignment, BeforeTheClocksAreFittedPairsAreFlaggedAndWithinAPeriod) {
  const AlignmentRun r = align(
      {StreamChip{0.0, kAlignPeriodNs * 1.01}, StreamChip{300'000.0, kAlignPeriodNs * 0.99}}, 3.0);
  std::size_t unestablished = 0;
  for (const AlignedPair& p : r.pairs) {
    if (p.timing_established) break;
    ++unestablished;
    if (!p.partner_missing) {
      EXPECT_LT(std::abs(skew_ns(p)), 1.5 * kAlignPeriodNs);
    }
  }
  // At least eight tags at 200 Hz (40 ms), and a fit within a quarter period.
  EXPECT_GT(unestablished, 40u);
  EXPECT_LT(unestablished, 500u);
}

TEST(FifoAlignment, AClockThatDriftsStaysAligned) {
  // 1 % fast, and 4 ppm faster each second: a clock that moves by a few
  // per cent over the chip's temperature range (its product specification's
  // electrical characteristics) on a board warming by a degree a minute.
  const AlignmentRun r = align(
      {StreamChip{0.0, kAlignPeriodNs * 0.99, 4e-6}, StreamChip{500'000.0, kAlignPeriodNs}}, 20.0);
  const SettledSkew s = settled_skew(r.pairs, kStartNs + 2'000'000'000);
  ASSERT_GT(s.pairs, 15'000u);
  EXPECT_LT(s.rms_ns, 20e3);
  EXPECT_LT(s.unestablished, 1'000u) << "a drifting clock is refitted, not lost for long";
}

TEST(FifoAlignment, AStreamThatRestartsIsFlaggedUntilItsClockIsFittedAgain) {
  bool restarted = false;
  const AlignmentRun r =
      align({StreamChip{0.0, kAlignPeriodNs}, StreamChip{250'000.0, kAlignPeriodNs * 1.01}}, 9.0,
            [&](MonoNs now, std::array<StreamChip, 2>& chips) {
              if (!restarted && now >= kStartNs + 3'000'000'000) {
                // Chip 1's FIFO reset: a new stream, its phase unrelated.
                chips[1].phase_ns = static_cast<double>(now - kStartNs) + 333'000.0;
                chips[1].next = 0;
                chips[1].fresh = true;
                restarted = true;
              }
            });
  EXPECT_EQ(r.status.restarts[1], 2u);
  bool flagged_after_restart = false;
  for (const AlignedPair& p : r.pairs) {
    if (p.t_ns > kStartNs + 3'000'000'000 && p.t_ns < kStartNs + 3'100'000'000 &&
        !p.timing_established) {
      flagged_after_restart = true;
    }
  }
  EXPECT_TRUE(flagged_after_restart);
  // Once its window is full again (256 tags at 200 Hz: 1.3 s).
  const SettledSkew s = settled_skew(r.pairs, kStartNs + 6'000'000'000);
  ASSERT_GT(s.pairs, 1'000u);
  EXPECT_EQ(s.unestablished, 0u);
  EXPECT_LT(s.rms_ns, 20e3);
}

TEST(FifoAlignment, AChipThatStopsDeliveringDoesNotStallThePairs) {
  const AlignmentRun r =
      align({StreamChip{0.0, kAlignPeriodNs}, StreamChip{250'000.0, kAlignPeriodNs}}, 4.0,
            [](MonoNs now, std::array<StreamChip, 2>& chips) {
              if (now >= kStartNs + 2'000'000'000) chips[1].stopped = true;
            });
  // Chip 0 keeps its cadence: pairs go on, chip 1's values marked missing.
  ASSERT_GT(r.pairs.size(), 3'500u);
  std::size_t missing = 0;
  for (const AlignedPair& p : r.pairs) {
    if (p.partner_missing) {
      ++missing;
      EXPECT_FALSE(p.timing_established);
      EXPECT_EQ(p.imu[1].accel_mps2.x(), 0.0);
    }
  }
  EXPECT_GT(missing, 1'500u);
  EXPECT_EQ(r.status.pairs_without_partner, missing);
}

TEST(FifoAlignment, TagsThatStopAreSaidAndTheirPairsNoLongerProven) {
  // Chip 1's FSYNC wire comes loose from 3 s to 6 s.
  const AlignmentRun r = align(
      {StreamChip{0.0, kAlignPeriodNs}, StreamChip{250'000.0, kAlignPeriodNs * 1.01}}, 9.0,
      [](MonoNs now, std::array<StreamChip, 2>& chips) {
        chips[1].fsync_wired = now < kStartNs + 3'000'000'000 || now >= kStartNs + 6'000'000'000;
      });
  std::size_t proven_while_loose = 0;
  std::size_t lost_while_loose = 0;
  double worst_skew_ns = 0.0;
  for (const AlignedPair& p : r.pairs) {
    const MonoNs t = p.t_ns - kStartNs;
    if (t > 2'000'000'000 && t < 3'900'000'000) {
      // Within max_untagged_ns (1 s) of the last tag the pairs stay proven.
      EXPECT_FALSE(p.tags_lost) << "t " << t;
    }
    if (t > 4'100'000'000 && t < 5'900'000'000) {
      if (p.timing_established) ++proven_while_loose;
      if (p.tags_lost) ++lost_while_loose;
      // The fitted clocks are extrapolated meanwhile: still aligned.
      worst_skew_ns = std::max(worst_skew_ns, std::abs(skew_ns(p)));
    }
  }
  EXPECT_EQ(proven_while_loose, 0u) << "nothing proves the timing without tags";
  EXPECT_GT(lost_while_loose, 1'700u);
  // Extrapolated over the gap the fitted clocks drift apart by tens of
  // microseconds (74 seen over 3 s): far closer than a nearest sample's
  // half period, and flagged.
  EXPECT_LT(worst_skew_ns, 250e3) << "the clocks carry on through the gap";
  EXPECT_EQ(r.status.tag_losses[1], 1u);
  EXPECT_EQ(r.status.tag_losses[0], 0u);
  EXPECT_FALSE(r.status.tags_lost[1]) << "the wire is back at 6 s";
  const SettledSkew after = settled_skew(r.pairs, kStartNs + 7'000'000'000);
  ASSERT_GT(after.pairs, 1'500u);
  // The refits while the window still spans the gap move a sample by tens of
  // microseconds; a partner that moves past its pair's instant is taken as
  // the nearest sample and the pair flagged, not interpolated: one in 2 000
  // has been seen.
  EXPECT_LE(after.unestablished, 5u);
  EXPECT_LT(after.rms_ns, 20e3);
}

TEST(FifoAlignment, NoFsyncWireAtAllIsSaidWithinASecond) {
  std::array<StreamChip, 2> chips = {StreamChip{0.0, kAlignPeriodNs},
                                     StreamChip{250'000.0, kAlignPeriodNs}};
  chips[0].fsync_wired = false;
  chips[1].fsync_wired = false;
  const AlignmentRun r = align(chips, 3.0);
  ASSERT_GT(r.pairs.size(), 2'900u);
  EXPECT_TRUE(r.status.tags_lost[0] && r.status.tags_lost[1]);
  EXPECT_FALSE(r.status.established[0] || r.status.established[1]);
  for (const AlignedPair& p : r.pairs) {
    EXPECT_FALSE(p.timing_established);
    if (p.t_ns > kStartNs + 1'100'000'000) {
      EXPECT_TRUE(p.tags_lost);
    }
  }
}

}  // namespace
}  // namespace omega

namespace omega {
namespace {

// Two chips on one CLKIN reference: one period (the reference's, 0.3 % off
// here), two phases. Fitted as one clock, the period comes from both chips'
// tags and the pairs are tighter than two independent fits make them.
TEST(FifoAlignment, ChipsOnOneClkinAreFittedWithOnePeriodAndPairTighter) {
  const std::array<StreamChip, 2> chips = {StreamChip{123'456.0, kAlignPeriodNs * 1.003},
                                           StreamChip{789'012.0, kAlignPeriodNs * 1.003}};
  const AlignmentRun shared = align(chips, 20.0, true);
  const AlignmentRun apart = align(chips, 20.0, false);
  ASSERT_TRUE(shared.status.established[0] && shared.status.established[1]);
  EXPECT_TRUE(shared.status.shared_clock);
  EXPECT_EQ(shared.status.shared_misses, 0u);
  EXPECT_EQ(shared.status.clock_ratio, 1.0) << "one period, not two that agree";
  EXPECT_NEAR(shared.status.period_ns[0], kAlignPeriodNs * 1.003, 20.0);
  const SettledSkew s = settled_skew(shared.pairs, kStartNs + 2'000'000'000);
  const SettledSkew a = settled_skew(apart.pairs, kStartNs + 2'000'000'000);
  ASSERT_GT(s.pairs, 15'000u);
  EXPECT_EQ(s.unestablished, 0u);
  EXPECT_LT(s.rms_ns, 0.7 * a.rms_ns)
      << "shared " << s.rms_ns << " ns, apart " << a.rms_ns << " ns";
}

// A configuration that says CLKIN is shared while each chip runs on its own
// oscillator (the reference not wired, or the pin grounded): no one period
// meets both chips' tags, so each is fitted alone, counted, and the pairs
// keep the FIFO mode's bound.
TEST(FifoAlignment, ASharedClockThatIsNotSharedFallsBackToTwoFits) {
  const AlignmentRun r = align(
      {StreamChip{123'456.0, kAlignPeriodNs * 0.99}, StreamChip{789'012.0, kAlignPeriodNs * 1.01}},
      20.0, true);
  ASSERT_TRUE(r.status.established[0] && r.status.established[1]);
  EXPECT_GT(r.status.shared_misses, 100u);
  EXPECT_NEAR(r.status.clock_ratio, 1.01 / 0.99, 1e-5);
  const SettledSkew s = settled_skew(r.pairs, kStartNs + 2'000'000'000);
  EXPECT_EQ(s.unestablished, 0u);
  EXPECT_LT(s.rms_ns, 20e3);
}

}  // namespace
}  // namespace omega
