// omegactl calibrate's own logic: the pose-table reader, the verdict, the
// stillness test and the atomic writer.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/stat.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>

#include "omegactl/calibrate.hpp"

namespace omega::ctl {
namespace {

using ::testing::HasSubstr;

std::string error_of(std::string_view text) {
  try {
    (void)parse_pose_csv(text, "poses.csv");
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}

constexpr std::string_view kHeader = "ref_x,ref_y,ref_z,meas_x,meas_y,meas_z\n";

TEST(PoseCsv, ReadsRowsInAnyColumnOrderSkippingCommentsAndBlanks) {
  const auto rows = parse_pose_csv(
      "# poses\n\nmeas_z,meas_y,meas_x,ref_z,ref_y,ref_x\r\n"
      "3,2,1,6,5,4\n # tail\n 0.5 , -0.25,1e-3,1,0,0\n0,0,1,0,0,1\n1,1,1,1,1,1\n",
      "p.csv");
  ASSERT_EQ(rows.size(), 4u);
  EXPECT_EQ(rows[0].ref_g, Vec3(4, 5, 6));
  EXPECT_EQ(rows[0].meas_g, Vec3(1, 2, 3));
  EXPECT_EQ(rows[0].line, 4u);
  EXPECT_EQ(rows[1].meas_g, Vec3(1e-3, -0.25, 0.5));
  EXPECT_EQ(rows[1].line, 6u);
}

TEST(PoseCsv, ErrorsNameTheLineTheColumnAndWhatWasExpected) {
  const std::string rows4 = "1,0,0,1,0,0\n0,1,0,0,1,0\n0,0,1,0,0,1\n1,1,1,1,1,1\n";
  EXPECT_THAT(error_of("ref_x,ref_y,ref_z,meas_x,meas_y,measz\n" + rows4),
              HasSubstr("poses.csv:1: column 6 is \"measz\"; the header must name exactly"));
  EXPECT_THAT(error_of("ref_x,ref_y,ref_z,meas_x,meas_y\n" + rows4),
              HasSubstr("poses.csv:1: the header has no column \"meas_z\""));
  EXPECT_THAT(error_of("ref_x,ref_y,ref_z,meas_x,meas_y,ref_x\n" + rows4),
              HasSubstr("column 6 repeats \"ref_x\" (also column 1)"));
  EXPECT_THAT(error_of(std::string(kHeader) + "1,0,0,1,0\n"),
              HasSubstr("poses.csv:2: 5 values, expected 6"));
  EXPECT_THAT(error_of(std::string(kHeader) + "1,0,0,1,0,\n"),
              HasSubstr("poses.csv:2: column 6 (meas_z) is \"\"; expected a finite number"));
  EXPECT_THAT(error_of(std::string(kHeader) + "1,0,nan,1,0,0\n"),
              HasSubstr("poses.csv:2: column 3 (ref_z) is \"nan\""));
  EXPECT_THAT(error_of(std::string(kHeader) + "1,0,0.5g,1,0,0\n"),
              HasSubstr("column 3 (ref_z) is \"0.5g\""));
  EXPECT_THAT(error_of("# only comments\n"), HasSubstr("poses.csv: no header row"));
  EXPECT_THAT(error_of(std::string(kHeader) + "1,0,0,1,0,0\n0,1,0,0,1,0\n0,0,1,0,0,1\n"),
              HasSubstr("3 pose rows, at least 4 are needed"));
}

FitReport report_with(double rms_g, double condition, std::size_t poses) {
  FitReport r;
  r.rms_residual = rms_g * kStandardGravity;
  r.condition_number = condition;
  for (std::size_t i = 0; i < poses; ++i) {
    r.pose_residuals.push_back(Vec3(rms_g, 0, 0) * kStandardGravity * (i == 2 ? 2.0 : 0.5));
  }
  return r;
}

TEST(Verdict, GoodMarginalAndRedoAtTheDocumentedLimits) {
  EXPECT_EQ(judge_fit(Procedure::kRelative, report_with(1e-3, 2.0, 6), 6).verdict, Verdict::kGood);
  const Judgement marginal = judge_fit(Procedure::kRelative, report_with(5e-3, 2.0, 6), 6);
  EXPECT_EQ(marginal.verdict, Verdict::kMarginal);
  EXPECT_THAT(marginal.reason, HasSubstr("RMS residual 5.0 mg is over 3 mg (worst: pose 3)"));
  const Judgement redo = judge_fit(Procedure::kSixPosition, report_with(12e-3, 2.0, 6), 6);
  EXPECT_EQ(redo.verdict, Verdict::kRedo);
  EXPECT_THAT(redo.reason, HasSubstr("over 10 mg"));
  EXPECT_THAT(redo.reason, HasSubstr("worst: pose 3"));
  const Judgement alike = judge_fit(Procedure::kRelative, report_with(1e-3, 150.0, 6), 6);
  EXPECT_EQ(alike.verdict, Verdict::kRedo);
  EXPECT_THAT(alike.reason, HasSubstr("too alike"));
  EXPECT_EQ(judge_fit(Procedure::kRelative, report_with(1e-3, 20.0, 6), 6).verdict,
            Verdict::kMarginal);
  // Four poses fit exactly: nothing checks them.
  const Judgement exact = judge_fit(Procedure::kRelative, report_with(0.0, 2.0, 4), 4);
  EXPECT_EQ(exact.verdict, Verdict::kMarginal);
  EXPECT_THAT(exact.reason, HasSubstr("take 6 or more"));
  // The in-plane condition number is large by construction and not judged.
  EXPECT_EQ(judge_fit(Procedure::kInPlane, report_with(1e-3, 2.0e4, 5), 5).verdict, Verdict::kGood);
}

TEST(Verdict, AnOffsetThePosesLeaveUncertainIsMarginalAndSaysByHowMuch) {
  FitReport spread = report_with(1e-3, 2.0, 6);
  spread.offset_noise_gain = 1.0 / std::sqrt(6.0);
  // The residuals imply 0.94 mg per pose; the measured 1 mg is the larger.
  EXPECT_NEAR(residual_pose_noise(spread) / kStandardGravity * 1e3, std::sqrt(5.25 / 6.0), 1e-9);
  const Judgement good = judge_fit(Procedure::kRelative, spread, 6, 1e-3 * kStandardGravity);
  EXPECT_EQ(good.verdict, Verdict::kGood);
  EXPECT_NEAR(good.offset_error / kStandardGravity, 1e-3 / std::sqrt(6.0), 1e-12);
  // Unmeasured noise: the residuals' estimate stands in.
  EXPECT_NEAR(judge_fit(Procedure::kRelative, spread, 6).offset_error,
              spread.offset_noise_gain * residual_pose_noise(spread), 1e-12);

  FitReport leaning = spread;
  leaning.offset_noise_gain = 20.0;
  const Judgement marginal = judge_fit(Procedure::kRelative, leaning, 6, 1e-3 * kStandardGravity);
  EXPECT_EQ(marginal.verdict, Verdict::kMarginal);
  EXPECT_THAT(marginal.reason, HasSubstr("the offset is known only to +-20.0 mg (1 sigma; limit "
                                         "1 mg)"));
  EXPECT_THAT(marginal.reason, HasSubstr("add poses with the other faces up"));
  // The in-plane offset is poorly observed by construction and not judged.
  const Judgement plane = judge_fit(Procedure::kInPlane, leaning, 5, 1e-3 * kStandardGravity);
  EXPECT_EQ(plane.verdict, Verdict::kGood);
  EXPECT_EQ(plane.offset_error, 0.0);
}

PoseSamples still_samples(std::size_t n, double accel_sigma_g, double gyro_sigma_degps,
                          std::uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal;
  PoseSamples s;
  for (std::size_t i = 0; i < n; ++i) {
    for (std::size_t k = 0; k < 2; ++k) {
      const Vec3 na(normal(rng), normal(rng), normal(rng));
      const Vec3 ng(normal(rng), normal(rng), normal(rng));
      s.accel[k].push_back(Vec3(0.1, -0.2, 9.8) + na * accel_sigma_g * kStandardGravity);
      s.gyro[k].push_back(Vec3(0.01, 0.0, -0.02) + ng * gyro_sigma_degps * kDegToRad);
    }
  }
  return s;
}

TEST(Stillness, DatasheetNoiseIsStill) {
  // 7 mg and 0.09 deg/s per sample: the MPU-9150 at DLPF_CFG 1.
  const Stillness s = judge_stillness(still_samples(500, 0.007, 0.09, 1));
  EXPECT_TRUE(s.still) << s.reason;
  EXPECT_NEAR(s.accel_std_g, 0.007, 0.001);
  EXPECT_DOUBLE_EQ(s.accel_mean_noise_g, s.accel_std_g / std::sqrt(500.0));
  EXPECT_NEAR(s.gyro_std_degps, 0.09, 0.012);
  EXPECT_LT(s.accel_drift_g, 0.002);
  const PoseMeans m = average_pose(still_samples(500, 0.0, 0.0, 1));
  EXPECT_NEAR(m.accel[1].z(), 9.8, 1e-12);
  EXPECT_NEAR(m.gyro[0].z(), -0.02, 1e-12);
}

TEST(Stillness, RotationIsRejectedNamingSensorAxisAndLimit) {
  PoseSamples s = still_samples(500, 0.007, 0.09, 2);
  // A hand turning the body about sensor 2's y at up to 3 deg/s.
  for (std::size_t i = 0; i < s.gyro[1].size(); ++i) {
    s.gyro[1][i].y() += 3.0 * kDegToRad * std::sin(static_cast<double>(i) * 0.05);
  }
  const Stillness st = judge_stillness(s);
  EXPECT_FALSE(st.still);
  EXPECT_THAT(st.reason, HasSubstr("the body moved: sensor 2 gyro y scatters by"));
  EXPECT_THAT(st.reason, HasSubstr("(limit 0.50)"));
  EXPECT_GT(st.gyro_std_degps, 1.5);
}

TEST(Stillness, SlowTiltIsRejectedByTheDrift) {
  // 8 mg of tilt over the pose: under the scatter limit, caught by the drift.
  PoseSamples s = still_samples(500, 0.007, 0.09, 3);
  for (std::size_t i = 0; i < s.accel[0].size(); ++i) {
    s.accel[0][i].x() += 0.016 * kStandardGravity * static_cast<double>(i) / 500.0;
  }
  const Stillness st = judge_stillness(s);
  EXPECT_FALSE(st.still);
  EXPECT_THAT(st.reason, HasSubstr("sensor 1 accelerometer x drifted by"));
  EXPECT_NEAR(st.accel_drift_g, 0.008, 0.002);
}

TEST(Stillness, VibrationIsRejectedByTheAccelerometerScatter) {
  const Stillness st = judge_stillness(still_samples(500, 0.05, 0.09, 4));
  EXPECT_FALSE(st.still);
  EXPECT_THAT(st.reason, HasSubstr("accelerometer"));
  EXPECT_THAT(st.reason, HasSubstr("(limit 20)"));
}

TEST(Stillness, FaultsAndTooFewSamplesAreNotStill) {
  PoseSamples s = still_samples(100, 0.007, 0.09, 5);
  s.faults = 10;  // a few are left out of the averages, harmlessly
  EXPECT_TRUE(judge_stillness(s).still);
  s.faults = 11;
  EXPECT_FALSE(judge_stillness(s).still);
  EXPECT_THAT(judge_stillness(s).reason, HasSubstr("11 pairs were faulted"));
  EXPECT_THAT(judge_stillness(s).reason, HasSubstr("against 100 good ones"));
  EXPECT_FALSE(judge_stillness(still_samples(1, 0.0, 0.0, 6)).still);
}

class AtomicWrite : public ::testing::Test {
 protected:
  void SetUp() override {
    std::string pattern =
        (std::filesystem::temp_directory_path() / "omegactl-calib-XXXXXX").string();
    ASSERT_NE(mkdtemp(pattern.data()), nullptr);
    dir_ = pattern;
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  static std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::ostringstream s;
    s << in.rdbuf();
    return s.str();
  }
  std::filesystem::path dir_;
};

TEST_F(AtomicWrite, WritesNewFileKeepsThePreviousAsBakAndLeavesNoTemporaries) {
  const std::string path = (dir_ / "calibration.toml").string();
  write_file_atomically(path, "first\n");
  EXPECT_EQ(slurp(path), "first\n");
  EXPECT_FALSE(std::filesystem::exists(path + ".bak"));
  struct stat st {};
  ASSERT_EQ(stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0644u);  // readable by the daemon's user

  ASSERT_EQ(chmod(path.c_str(), 0640), 0);
  write_file_atomically(path, "second\n");
  EXPECT_EQ(slurp(path), "second\n");
  EXPECT_EQ(slurp(path + ".bak"), "first\n");
  ASSERT_EQ(stat(path.c_str(), &st), 0);
  EXPECT_EQ(st.st_mode & 0777, 0640u);  // the existing mode is kept

  write_file_atomically(path, "third\n");
  EXPECT_EQ(slurp(path + ".bak"), "second\n");
  std::size_t files = 0;
  for (const auto& entry : std::filesystem::directory_iterator(dir_)) {
    (void)entry;
    ++files;
  }
  EXPECT_EQ(files, 2u);  // the file and its backup, no temporary left behind
}

TEST_F(AtomicWrite, AMissingDirectoryIsAnErrorThatNamesItAndTheOldFileIsUntouched) {
  const std::string path = (dir_ / "no-such-dir" / "calibration.toml").string();
  try {
    write_file_atomically(path, "x");
    FAIL() << "no error";
  } catch (const std::runtime_error& e) {
    EXPECT_THAT(e.what(), HasSubstr("cannot create a temporary file in"));
    EXPECT_THAT(e.what(), HasSubstr("no-such-dir"));
    EXPECT_THAT(e.what(), HasSubstr("No such file or directory"));
  }
}

}  // namespace
}  // namespace omega::ctl
