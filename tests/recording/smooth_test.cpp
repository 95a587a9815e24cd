// replay --smooth: the two-filter smoother beats the causal fused estimate on
// simulated swings, and where its backward pass went wrong it falls back to
// the causal estimate instead of making things worse.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "recording/reader.hpp"
#include "recording/replay.hpp"
#include "recording/simulate.hpp"
#include "recording/smooth.hpp"
#include "recording/writer.hpp"
#include "recording_test_support.hpp"

namespace omega::recording {
namespace {

using testing::TempFile;

ReplayResult smoothed_run(const SimulateOptions& options, std::vector<double>* smoothed = nullptr,
                          std::vector<double>* causal = nullptr) {
  TempFile file("swing.csv");
  const sim::PairGenerator generator = make_simulation(options);
  const RecordingHeader header = simulation_header(options, generator);
  {
    RecordingWriter writer(file.path(), header, false);
    for (std::uint64_t k = 0; k < simulation_pairs(options); ++k) {
      writer.append(simulated_row(generator, k, header.sign_axis));
    }
  }
  RecordingReader reader(file.path());
  return replay_smoothed(reader, {}, [&](const ReplayStep& step, double s, double) {
    if (smoothed != nullptr) smoothed->push_back(s);
    if (causal != nullptr) causal->push_back(step.output.fused.omega);
  });
}

SimulateOptions swing(std::uint64_t seed, double rate_hz) {
  SimulateOptions options;
  options.seconds = 10.0;
  options.hold_s = 1.0;
  options.rate_hz = rate_hz;
  options.seed = seed;
  return options;
}

TEST(Smoother, BeatsTheCausalEstimateOnSimulatedSwings) {
  // Measured (docs/accuracy.md): 40 to 55 % lower run RMS on these seeds at 500 Hz.
  metrics::ErrorSums causal;
  metrics::ErrorSums smooth;
  for (const std::uint64_t seed : {2u, 3u, 5u}) {
    const ReplayResult r = smoothed_run(swing(seed, 500.0));
    ASSERT_TRUE(r.summary && r.summary->smoothed);
    const metrics::ErrorSums& c = r.summary->estimators[0];
    const metrics::ErrorSums& s = *r.summary->smoothed;
    EXPECT_LT(s.run_rms(), 0.75 * c.run_rms()) << "seed " << seed;
    EXPECT_LT(s.min_rms(), 0.75 * c.min_rms()) << "seed " << seed;
    EXPECT_EQ(s.run_n, c.run_n) << "the smoother has a value wherever the causal one has";
    EXPECT_EQ(s.sign_errors, 0);
    // Its sigma is a lower bound (both passes share the calibration errors),
    // but not a wild one: most errors are within 2 sigma.
    EXPECT_GT(s.coverage(), 0.85) << "seed " << seed;
    causal += c;
    smooth += s;
  }
  EXPECT_LT(smooth.run_rms(), 0.6 * causal.run_rms());
}

TEST(Smoother, ItsBackwardPassStartedMidSwingFindsTheRightBranch) {
  // Seed 1 at 1 kHz ends mid-swing where the backward pass once locked onto
  // a wrong rate for the whole run, so the smoother kept the causal
  // estimate throughout. Started there now, it waits for the motion to tell
  // the sign, and the two passes agree.
  std::vector<double> smoothed;
  std::vector<double> causal;
  const ReplayResult r = smoothed_run(swing(1, 1000.0), &smoothed, &causal);
  ASSERT_TRUE(r.summary && r.summary->smoothed);
  EXPECT_LT(r.summary->smoothed->run_rms(), 0.75 * r.summary->estimators[0].run_rms());
  EXPECT_EQ(r.summary->smoothed->sign_errors, 0);
  std::size_t changed = 0;
  for (std::size_t k = 0; k < smoothed.size(); ++k) {
    if (std::isfinite(smoothed[k]) && smoothed[k] != causal[k]) ++changed;
  }
  EXPECT_GT(changed, smoothed.size() * 6 / 10);
}

/// Seed 2's swing at 200 Hz for 6 s through the pipeline, as the smoother
/// is given it: the pairs, and the converged fused estimates (NaN where not
/// converged) with `offset` rad/s added, and their sigmas.
struct CausalRun {
  PipelineConfig config;
  std::vector<SamplePair> pairs;
  std::vector<double> omega;
  std::vector<double> sigma;
};
CausalRun causal_run(double offset) {
  SimulateOptions options = swing(2, 200.0);
  options.seconds = 6.0;
  const sim::PairGenerator generator = make_simulation(options);
  CausalRun run;
  run.config = pipeline_config(simulation_header(options, generator));
  Pipeline pipeline(run.config);
  for (std::uint64_t k = 0; k < simulation_pairs(options); ++k) {
    run.pairs.push_back(generator.at(k).pair);
    const PipelineOutput out = pipeline.process(run.pairs.back());
    const bool trusted = (out.fused.flags & kEstNotConverged) == 0;
    run.omega.push_back(trusted ? out.fused.omega + offset : std::nan(""));
    run.sigma.push_back(out.fused.sigma);
  }
  return run;
}

TEST(Smoother, KeepsTheCausalEstimateWhereTheBackwardPassDisagrees) {
  // A causal estimate 0.5 rad/s off with a small sigma (as a forward pass on
  // a wrong branch would be): every combination fails the 4 sigma gate, and
  // the smoother keeps what it was given rather than average the two.
  const CausalRun run = causal_run(0.5);
  const std::vector<SamplePair>& pairs = run.pairs;
  const std::vector<double>& omega = run.omega;
  const SmoothedSeries s = smooth_two_filter(pairs, run.config, omega, run.sigma);
  EXPECT_EQ(s.combined, 0u);
  EXPECT_GT(s.inconsistent, pairs.size() * 5 / 10);
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    if (std::isfinite(omega[k])) {
      EXPECT_EQ(s.omega[k], omega[k]) << k;
    }
  }
}

TEST(Smoother, CombinesByInverseVarianceWhereBothPassesAgree) {
  // Where the backward estimate is used, the smoothed sigma is the
  // inverse-variance combination of two: below the causal sigma.
  const CausalRun run = causal_run(0.0);
  const std::vector<SamplePair>& pairs = run.pairs;
  const std::vector<double>& omega = run.omega;
  const std::vector<double>& sigma = run.sigma;
  const SmoothedSeries s = smooth_two_filter(pairs, run.config, omega, sigma);
  // Each pass needs ~1.5 s to settle, test stillness or tell the sign, and
  // see a consistency window: the first and last of the 7 s have one pass.
  EXPECT_GT(s.combined, pairs.size() * 5 / 10);
  EXPECT_EQ(s.inconsistent, 0u);
  std::size_t checked = 0;
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    if (!std::isfinite(omega[k]) || s.sigma[k] == sigma[k]) continue;
    EXPECT_LT(s.sigma[k], sigma[k]);
    ++checked;
  }
  EXPECT_EQ(checked, s.combined);
  EXPECT_THROW((void)smooth_two_filter(pairs, run.config, omega, {}), std::invalid_argument);
}

}  // namespace
}  // namespace omega::recording
