// Why the relative calibration is the default: with chips fresh from the reel
// the difference of the two accelerometers is dominated by their unequal
// biases and gains, not by the centripetal term, and omega from it is
// useless. A relative calibration from eight still poses nobody measured
// (sensor 2 into sensor 1's axes) removes that, and the fused estimate on the
// swinging arm comes within what sensor 1's own, common, errors leave.
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <vector>

#include "omega/calibration.hpp"
#include "omega/pipeline.hpp"
#include "omega/sim/poses.hpp"
#include "sim_runs.hpp"

namespace omega {
namespace {

using testing::ErrorStats;
using testing::Reference;

constexpr double kRateHz = 200.0;
constexpr std::size_t kPoses = 8;
constexpr std::size_t kSamplesPerPose = 500;  // as in the article

struct Run {
  ErrorStats fused;
};

Run swing(const sim::PairGenerator& generator, const CalibrationSet& calibration) {
  PipelineConfig config = testing::config_for(generator);
  config.calibration = calibration;
  Pipeline pipeline(config);
  Reference reference(pipeline.config());
  Run run;
  const auto hold = static_cast<std::uint64_t>(kRateHz);  // 1 s at rest before the release
  for (std::uint64_t k = 0; k < hold + static_cast<std::uint64_t>(20.0 * kRateHz); ++k) {
    const sim::SimPair sp = generator.at(k);
    const double r = reference.next(sp);
    const PipelineOutput out = pipeline.process(sp.pair);
    if (k >= hold + static_cast<std::uint64_t>(2.0 * kRateHz)) run.fused.add(out.fused, r);
  }
  return run;
}

TEST(RelativeCalibrationInUse, FusedErrorFallsToWhatSensor1sOwnErrorsLeave) {
  double raw_sq = 0.0;
  double fit_sq = 0.0;
  for (std::uint64_t seed = 1; seed <= 3; ++seed) {
    const auto errors = sim::draw_rig_errors(sim::ErrorSigmas::uncalibrated(), 300 + seed);
    const sim::Rig rig = sim::article_rig(0.533);

    sim::PairGeneratorConfig pose_config;
    pose_config.sample_rate_hz = kRateHz;
    pose_config.noise_seed = seed;
    std::vector<Vec3> s1;
    std::vector<Vec3> s2;
    const std::vector<sim::Quat> orientations = sim::random_orientations(kPoses, seed);
    for (std::size_t k = 0; k < kPoses; ++k) {
      const sim::PoseAverage avg =
          sim::average_static_pose(rig, errors, orientations[k], kSamplesPerPose, pose_config, k);
      s1.push_back(avg.accel[0]);
      s2.push_back(avg.accel[1]);
    }
    const CalibrationSet fitted =
        compose_relative_accel(CalibrationSet{}, fit_relative_accel(s1, s2).map);
    // The exact relative map the error model implies: K = G1 G2^-1, c = b1 - K b2.
    CalibrationSet exact;
    exact.accel[1].matrix = errors[0].accel.gain() * errors[1].accel.gain().inverse();
    exact.accel[1].offset = errors[0].accel.bias - exact.accel[1].matrix * errors[1].accel.bias;

    sim::PairGeneratorConfig swing_config;
    swing_config.sample_rate_hz = kRateHz;
    swing_config.accel_range = AccelRange::k4g;
    swing_config.noise_seed = 1000 + seed;
    testing::SwingSpec spec;
    spec.seed = seed;
    const sim::PairGenerator generator(testing::make_swing_motion(spec), rig, errors, swing_config);

    const double raw = swing(generator, CalibrationSet{}).fused.rms() * kRadToDeg;
    const double with_fit = swing(generator, fitted).fused.rms() * kRadToDeg;
    const double with_exact = swing(generator, exact).fused.rms() * kRadToDeg;
    SCOPED_TRACE(::testing::Message() << "seed " << seed << ": uncalibrated " << raw
                                      << " deg/s, fitted " << with_fit << ", exact " << with_exact);
    RecordProperty("rms_deg_s_seed_" + std::to_string(seed), std::to_string(raw) + " / " +
                                                                 std::to_string(with_fit) + " / " +
                                                                 std::to_string(with_exact));
    // Uncalibrated: tens of mg of bias difference against a centripetal term
    // of 0.533 m x (1.2 rad/s)^2 = 80 mg at most; the fused estimator's own
    // error states absorb some of it, never all.
    EXPECT_GT(raw, 5.0);
    EXPECT_LT(with_fit, 0.6 * raw);
    // What is left is sensor 1's own error (3 % scale, 2 degree rotation),
    // common to both sensors after the relative map and so applied to the
    // difference; the poses' noise (500 samples of 9 mg each) adds almost
    // nothing to it: the fitted map does as well as the exact one.
    EXPECT_LT(with_fit, 4.0);
    EXPECT_LT(with_fit, 1.05 * with_exact + 0.05);
    raw_sq += raw * raw;
    fit_sq += with_fit * with_fit;
  }
  // Over the seeds (measured: 20.8 deg/s uncalibrated, 2.2 calibrated).
  EXPECT_LT(std::sqrt(fit_sq / raw_sq), 0.2);
}

}  // namespace
}  // namespace omega
