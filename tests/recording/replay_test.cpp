// Replay runs the same pipeline: its estimates equal the pipeline's on the
// same pairs bit for bit, up to a cut-off last line, and its summary equals
// what the simulator and the pipeline give directly.
#include <gtest/gtest.h>

#include <filesystem>
#include <vector>

#include "../pipeline/sim_runs.hpp"
#include "recording/reader.hpp"
#include "recording/replay.hpp"
#include "recording/simulate.hpp"
#include "recording/writer.hpp"
#include "recording_test_support.hpp"

namespace omega::recording {
namespace {

using testing::same_bits;
using testing::same_estimate;
using testing::same_vec;
using testing::TempFile;

SimulateOptions short_swing() {
  SimulateOptions options;
  options.seconds = 6.0;
  options.hold_s = 1.0;
  options.rate_hz = 500.0;
  options.release_deg = 30.0;
  options.seed = 3;
  return options;
}

void write_simulation(const std::string& path, const SimulateOptions& options) {
  const sim::PairGenerator generator = make_simulation(options);
  const RecordingHeader header = simulation_header(options, generator);
  RecordingWriter writer(path, header, false);
  for (std::uint64_t k = 0; k < simulation_pairs(options); ++k) {
    writer.append(simulated_row(generator, k, header.sign_axis));
  }
  writer.close();
}

struct Direct {
  std::vector<PipelineOutput> outputs;
  std::vector<double> truth;
};

Direct run_directly(const SimulateOptions& options, const PipelineConfig& config) {
  const sim::PairGenerator generator = make_simulation(options);
  Pipeline pipeline(config);
  Direct d;
  for (std::uint64_t k = 0; k < simulation_pairs(options); ++k) {
    const sim::SimPair sp = generator.at(k);
    d.outputs.push_back(pipeline.process(sp.pair));
    d.truth.push_back(sp.truth.state.omega.y());
  }
  return d;
}

std::vector<ReplayStep> replay_all(const std::string& path, const ReplayOverrides& overrides,
                                   ReplayResult* result = nullptr) {
  RecordingReader reader(path);
  std::vector<ReplayStep> steps;
  const ReplayResult r = replay(reader, overrides, [&](const ReplayStep& s) {
    steps.push_back(s);
    steps.back().row = nullptr;
  });
  if (result != nullptr) *result = r;
  return steps;
}

void expect_same_output(const PipelineOutput& a, const PipelineOutput& b) {
  EXPECT_EQ(a.seq, b.seq);
  EXPECT_EQ(a.t_ns, b.t_ns);
  EXPECT_EQ(a.pipeline_flags, b.pipeline_flags);
  EXPECT_TRUE(same_estimate(a.fused, b.fused)) << "seq " << a.seq;
  EXPECT_TRUE(same_estimate(a.centripetal, b.centripetal)) << "seq " << a.seq;
  EXPECT_TRUE(same_estimate(a.tangential, b.tangential)) << "seq " << a.seq;
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_TRUE(same_vec(a.gyro_radps[i], b.gyro_radps[i]));
    EXPECT_TRUE(same_vec(a.accel_mps2[i], b.accel_mps2[i]));
  }
}

TEST(Replay, EstimatesEqualThePipelineOnTheSamePairsBitForBit) {
  TempFile file("swing.csv");
  const SimulateOptions options = short_swing();
  write_simulation(file.path(), options);
  ReplayResult result;
  const std::vector<ReplayStep> steps = replay_all(file.path(), {}, &result);
  const Direct direct = run_directly(options, result.config);
  ASSERT_EQ(steps.size(), direct.outputs.size());
  ASSERT_EQ(result.pairs, simulation_pairs(options));
  EXPECT_FALSE(result.truncated);
  std::size_t estimated = 0;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    expect_same_output(steps[k].output, direct.outputs[k]);
    if (std::isfinite(direct.outputs[k].fused.omega)) ++estimated;
    if (::testing::Test::HasFailure()) break;
  }
  // Not a comparison of NaN with NaN: nearly every pair carries an estimate.
  EXPECT_GT(estimated, steps.size() * 9 / 10);
}

TEST(Replay, TheRecordingsSettingsAreUsedAndFlagsOverrideThem) {
  TempFile file("swing.csv");
  const SimulateOptions options = short_swing();
  write_simulation(file.path(), options);
  ReplayResult result;
  ReplayOverrides overrides;
  overrides.filter_order = 2;
  overrides.filter_cutoff_hz = 5.0;
  overrides.estimator_kind = "centripetal";
  const std::vector<ReplayStep> steps = replay_all(file.path(), overrides, &result);
  EXPECT_EQ(result.config.filter_order, 2);
  EXPECT_EQ(result.config.filter_cutoff_hz, 5.0);
  EXPECT_EQ(result.estimator_kind, "centripetal");
  EXPECT_EQ(result.config.sample_rate_hz, 500.0);
  EXPECT_TRUE(same_vec(result.config.baseline_m, make_simulation(options).rig().baseline()));
  const Direct direct = run_directly(options, result.config);
  std::size_t published = 0;
  for (std::size_t k = 0; k < steps.size(); ++k) {
    const PublishedValues& v = steps[k].values;
    const PipelineOutput& out = direct.outputs[k];
    // The centripetal kind publishes omega_c as omega, and alpha from the tangential estimator.
    if ((out.centripetal.flags & kEstNotConverged) != 0) continue;
    ++published;
    ASSERT_TRUE(same_bits(v.omega, out.centripetal.omega)) << k;
    ASSERT_TRUE(same_bits(v.alpha, out.tangential.alpha)) << k;
  }
  EXPECT_GT(published, steps.size() / 2);
  overrides.estimator_kind = "gyro";
  EXPECT_THROW(replay_all(file.path(), overrides), RecordingError);
}

TEST(Replay, ACutOffRecordingReplaysUpToItsLastWholeLine) {
  TempFile file("swing.csv");
  const SimulateOptions options = short_swing();
  write_simulation(file.path(), options);
  const std::vector<ReplayStep> full = replay_all(file.path(), {});
  std::filesystem::resize_file(file.path(), std::filesystem::file_size(file.path()) - 100);
  ReplayResult result;
  const std::vector<ReplayStep> cut = replay_all(file.path(), {}, &result);
  EXPECT_TRUE(result.truncated);
  // Each row is 200-400 bytes: 100 bytes cut lose exactly the last one.
  ASSERT_EQ(cut.size(), full.size() - 1);
  for (std::size_t k = 0; k < cut.size(); ++k) expect_same_output(cut[k].output, full[k].output);
}

TEST(Replay, SimulatedSummaryMatchesThePipelineAgainstTheFilteredTruth) {
  TempFile file("swing.csv");
  SimulateOptions options = short_swing();
  options.rate_hz = 1000.0;
  options.seconds = 10.0;
  options.seed = 1;
  write_simulation(file.path(), options);
  ReplayResult result;
  replay_all(file.path(), {}, &result);
  ASSERT_TRUE(result.summary.has_value());

  // Directly: the pipeline on the generator's pairs, the truth through the
  // same Bessel filter (tests/pipeline/sim_runs.hpp), errors summed here.
  const Direct direct = run_directly(options, result.config);
  testing::Reference reference(result.config);
  const sim::PairGenerator generator = make_simulation(options);
  testing::ErrorStats fused;
  testing::ErrorStats centripetal;
  for (std::size_t k = 0; k < direct.outputs.size(); ++k) {
    const double ref = reference.next(generator.at(k));
    const PipelineOutput& out = direct.outputs[k];
    const auto trusted = [](const Estimate& e) {
      return std::isfinite(e.omega) && (e.flags & kEstNotConverged) == 0;
    };
    if (trusted(out.fused)) fused.add(out.fused, ref);
    if (trusted(out.centripetal)) centripetal.add(out.centripetal, ref);
  }
  const ReplaySummary& s = *result.summary;
  EXPECT_EQ(s.estimators[0].run_n, fused.count);
  EXPECT_NEAR(s.estimators[0].run_rms(), fused.rms(), 1e-9 * fused.rms());
  EXPECT_NEAR(s.estimators[1].run_rms(), centripetal.rms(), 1e-9 * centripetal.rms());
  EXPECT_EQ(s.estimators[0].sign_errors, fused.sign_errors);
  EXPECT_NEAR(s.estimators[0].coverage(), fused.coverage(), 1e-12);
  // What docs/accuracy.md promises for this run (fused, 1 kHz): under 1 deg/s
  // over the run, no sign errors; and the window metrics exist and are sane.
  EXPECT_LT(s.estimators[0].run_rms() * kRadToDeg, 1.0);
  EXPECT_GT(s.estimators[0].run_rms() * kRadToDeg, 0.005) << "errors and noise are simulated";
  EXPECT_EQ(s.estimators[0].sign_errors, 0);
  // The article's arm swings from 30 deg with a period of about 2.5 s: eight
  // zero crossings in 10 s, and a peak between each two (the last span has none).
  EXPECT_EQ(s.turning_points, 8u);
  EXPECT_EQ(s.peaks, 7u);
  EXPECT_GT(s.estimators[0].skipped, 0) << "the settling and converging start is left out";
  // Settling (~0.1 s), the stillness test (0.3 s), a consistency window (1 s).
  EXPECT_LT(s.estimators[0].skipped, 2000);
  EXPECT_GT(s.estimators[0].min_n, 0);
  EXPECT_GT(s.estimators[0].max_n, 0);
  EXPECT_LT(s.estimators[0].min_rms() * kRadToDeg, 2.0);

  const std::string text = format_summary(result, "swing.csv");
  EXPECT_NE(text.find("fused"), std::string::npos);
  const std::string json = format_summary_json(result, "swing.csv");
  EXPECT_NE(json.find("\"run_rms_degps\":"), std::string::npos);
}

TEST(Replay, EstimatesCsvUsesTheProtocolsNamesAndLeavesMissingValuesEmpty) {
  PublishedValues v;
  v.seq = 12;
  v.t_mono_ns = 3'000'000'001;
  v.omega = 0.1 + 0.2;
  v.sigma = 0.002;
  v.alpha = -1.5;
  v.gyro = {Vec3(0.0, 0.30000000000000004, -1e-9), Vec3(1.0, 2.0, 3.0)};
  v.flags = kFlagSynced | kFlagConverged | kFlagGated | kFlagSimulated;
  EXPECT_EQ(estimates_csv_header(true),
            "seq,t_mono_ns,omega,sigma,omega_c,omega_t,alpha,gyro_1_x,gyro_1_y,gyro_1_z,gyro_2_x,"
            "gyro_2_y,gyro_2_z,flags,ref_omega\n");
  std::string row;
  append_estimates_row(row, v, true, 0.25);
  EXPECT_EQ(row,
            "12,3000000001,0.30000000000000004,0.002,,,-1.5,0,0.30000000000000004,-1e-09,1,2,3,"
            "synced|converged|gated|simulated,0.25\n");
}

}  // namespace
}  // namespace omega::recording
