// omegactl calibrate relative, six and plane against the real omegad on
// simulated sensors: chips fresh from the reel (sensor_errors =
// "uncalibrated") on a body held still in a cycle of orientations
// (simulation.profile = "poses"; pose_set = "six" or "plane" for those
// procedures). Enter is read from a file, so the procedure runs unattended;
// the simulated body turns on its own schedule, so some takes land on a turn
// or on the wrong pose and must be refused. The maps written must be the ones
// the simulator's error model implies, and omegad must load them when omegactl asks it to reload.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <string>
#include <vector>

#include "daemon_process.hpp"
#include "omega/calibration.hpp"
#include "omega/calibration_record.hpp"
#include "omega/sim/imu_errors.hpp"

namespace omega {
namespace {

using test::DaemonProcess;
using test::LineClient;
using test::read_file;
using test::SimConfig;
using test::TempDir;
using ::testing::ContainsRegex;
using ::testing::HasSubstr;

/// Runs omegactl with stdin from `stdin_path`, stdout and stderr into
/// `out_path`; returns the exit code (-1 on a time-out or a signal).
int run_with_stdin(const std::vector<std::string>& argv, const std::string& stdin_path,
                   const std::string& out_path, int timeout_ms) {
  const test::ExitStatus status =
      test::run_program(argv, out_path, out_path, timeout_ms, stdin_path);
  return status.exited ? status.code : -1;
}

/// Runs a guided procedure against a simulated daemon whose body cycles
/// through `pose_set` (simulation.pose_set), with chips fresh from the reel;
/// checks the verdict and that omegad loaded the file, and returns the
/// record written. Enter comes from a file, with far more Enters than poses:
/// takes of a moving body or of the wrong pose are refused and retried.
CalibrationRecord run_guided(const TempDir& dir, const std::string& procedure,
                             const std::string& pose_set, std::int64_t seed,
                             const std::vector<std::string>& extra_args, std::string& transcript,
                             double pose_hold_s = 2.0, int pose_count = 8, int samples = 100) {
  const std::string calibration = dir.file("calibration.toml");
  SimConfig config;
  config.set("simulation", "profile", "poses")
      .set("simulation", "pose_set", pose_set)
      .set("simulation", "pose_hold_s", pose_hold_s)
      .set("simulation", "pose_move_s", 0.5)
      .set("simulation", "pose_count", pose_count)
      .set("simulation", "sensor_errors", "uncalibrated")
      .set("simulation", "seed", seed)
      .set("calibration", "file", calibration);
  DaemonProcess daemon(dir, config.text());
  EXPECT_TRUE(daemon.wait_ready()) << daemon.log();
  test::write_file(dir.file("enter.txt"), std::string(400, '\n'));
  const std::string out = dir.file("calibrate.out");
  std::vector<std::string> argv = {
      OMEGACTL_BINARY, "--socket",  daemon.socket(),        "calibrate",
      procedure,       "--samples", std::to_string(samples)};
  argv.insert(argv.end(), extra_args.begin(), extra_args.end());
  const int code = run_with_stdin(argv, dir.file("enter.txt"), out, 120000);
  transcript = read_file(out);
  EXPECT_EQ(code, 0) << transcript << daemon.log();
  EXPECT_THAT(transcript, HasSubstr("verdict: good")) << transcript;
  EXPECT_THAT(transcript, HasSubstr("omegad reloaded: loaded " + calibration));
  EXPECT_THAT(daemon.log(), HasSubstr("reload request: calibration loaded " + calibration));

  // omegad applies it: STATUS says so, and it is still running.
  LineClient client(daemon.socket());
  const nlohmann::json status = client.request(R"({"cmd":"status"})", "STATUS", 3000);
  EXPECT_EQ(status["calibration"]["applied"], true);
  EXPECT_EQ(status["calibration"]["last_reload"]["ok"], true);
  EXPECT_EQ(status["pid"], daemon.pid());
  EXPECT_FALSE(daemon.exited());
  const CalibrationRecord record = parse_calibration_toml(read_file(calibration), calibration);
  EXPECT_EQ(status["calibration"]["method"], std::string(to_string(record.method)));
  return record;
}

TEST(CalibrateGuided, RelativeOnSimulatedPosesRecoversTheChipsMapAndOmegadLoadsIt) {
  TempDir dir;
  constexpr std::int64_t kSeed = 7;
  std::string transcript;
  // Twelve orientations in the cycle: which six the takes land on depends on
  // timing, and six that lean one way leave the offset uncertain, so there
  // must be others for the extra poses the procedure then asks for.
  const CalibrationRecord record =
      run_guided(dir, "relative", "random", kSeed, {"--identity", "simulated poses"}, transcript,
                 /*pose_hold_s=*/2.0, /*pose_count=*/12);
  EXPECT_THAT(transcript, HasSubstr("Pose 6 of 6"));
  EXPECT_THAT(transcript, HasSubstr("pose 6 accepted"));
  // Takes that straddle a turn are refused by the gyro scatter.
  EXPECT_THAT(transcript, HasSubstr("rejected: the body moved: sensor"));
  EXPECT_EQ(record.method, CalibrationMethod::kRelative);
  EXPECT_EQ(record.configuration.identity, "simulated poses");
  ASSERT_TRUE(record.configuration.accel_range.has_value());
  EXPECT_EQ(*record.configuration.accel_range, AccelRange::k4g);  // config/sim.toml
  ASSERT_TRUE(record.configuration.gyro_range.has_value());
  EXPECT_EQ(*record.configuration.gyro_range, GyroRange::k500dps);
  ASSERT_TRUE(record.configuration.baseline_m.has_value());
  EXPECT_NEAR(record.configuration.baseline_m->x(), 0.533, 1e-12);
  EXPECT_TRUE(record.set.accel[0].is_identity());  // no calibration before: sensor 1 is the frame
  ASSERT_EQ(record.accel_fits[1].size(), 1u);
  const std::size_t poses = record.accel_fits[1][0].pose_residuals.size();
  EXPECT_GE(poses, 6u);
  EXPECT_LE(poses, 12u);
  // The offset's standard error the procedure reports, and stopped at.
  // (No std::regex: GCC 14's -O1 sanitizer build warns inside it.)
  const std::string known = "offset known to +-";
  const std::size_t at = transcript.find(known);
  ASSERT_NE(at, std::string::npos) << transcript;
  const double offset_error_g = std::stod(transcript.substr(at + known.size())) * 1e-3;
  EXPECT_THAT(transcript.substr(at),
              ContainsRegex("^offset known to \\+-[0-9.]+ mg \\(1 sigma\\)"));
  EXPECT_LE(offset_error_g, 1e-3) << transcript;
  EXPECT_GT(offset_error_g, 0.05e-3) << transcript;

  // The simulator's chips read G_i f + b_i of the same specific force f at
  // rest, so sensor 2 maps into sensor 1 by K = G1 G2^-1, c = b1 - K b2.
  const auto errors =
      sim::draw_rig_errors(sim::ErrorSigmas::uncalibrated(), static_cast<std::uint64_t>(kSeed));
  const Mat3 g1 = errors[0].accel.gain();
  const Mat3 g2 = errors[1].accel.gain();
  const Mat3 k_true = g1 * g2.inverse();
  const Vec3 c_true = errors[0].accel.bias - k_true * errors[1].accel.bias;
  const AffineMap& fitted = record.set.accel[1];
  // 100 samples of 7 mg noise per pose average to 0.7 mg; six or more poses
  // at a condition number of ~5 leave ~1e-3 on K, and on c the error the
  // procedure reports (at most 1 mg, 1 sigma): 4 sigma is allowed. The chips'
  // errors are 10 to 30 times the limits: an identity or a transposed map
  // fails.
  EXPECT_GT((k_true - Mat3::Identity()).cwiseAbs().maxCoeff(), 0.02);
  EXPECT_GT(c_true.cwiseAbs().maxCoeff(), 0.02 * kStandardGravity);
  EXPECT_LT((fitted.matrix - k_true).cwiseAbs().maxCoeff(), 5e-3) << "fitted\n"
                                                                  << fitted.matrix << "\ntrue\n"
                                                                  << k_true;
  EXPECT_LT((fitted.offset - c_true).cwiseAbs().maxCoeff(), 4.0 * offset_error_g * kStandardGravity)
      << fitted.offset.transpose() << " vs " << c_true.transpose() << "\n"
      << transcript;
  EXPECT_LT(record.accel_fits[1][0].rms_residual, 2e-3 * kStandardGravity);
}

/// The simulated chip's noiseless reading of specific force f (body axes).
Vec3 chip_reading(const sim::TriadErrors& e, const Vec3& f) {
  return e.gain() * f + e.bias;
}

TEST(CalibrateGuided, SixPositionRecoversEachChipsAccelerometerAndGyroBias) {
  TempDir dir;
  constexpr std::int64_t kSeed = 11;
  std::string transcript;
  const CalibrationRecord record = run_guided(dir, "six", "six", kSeed, {}, transcript);
  EXPECT_THAT(transcript, HasSubstr("Pose 6 of 6: set the body on a level surface with its -Z"));
  EXPECT_THAT(transcript, HasSubstr("pose 6 accepted"));
  EXPECT_EQ(record.method, CalibrationMethod::kSixPosition);
  const auto errors =
      sim::draw_rig_errors(sim::ErrorSigmas::uncalibrated(), static_cast<std::uint64_t>(kSeed));
  // Any specific force, not only the six poses: the fitted map must undo the
  // chip's gain, misalignment and bias. 100 samples of 9 mg noise per pose
  // leave about 1 mg; the chips' own errors are 30 to 60 mg at 1 g.
  const std::array<Vec3, 4> forces{Vec3(0.6, -0.5, 0.62), Vec3(-0.9, 0.3, -0.3),
                                   Vec3(0.1, 0.99, 0.05), Vec3(0.0, 0.0, 1.0)};
  for (std::size_t s = 0; s < 2; ++s) {
    for (const Vec3& unit : forces) {
      const Vec3 f = unit.normalized() * kStandardGravity;
      const Vec3 raw = chip_reading(errors[s].accel, f);
      EXPECT_GT((raw - f).norm(), 0.02 * kStandardGravity) << "the chip must need calibrating";
      EXPECT_LT((record.set.accel[s].apply(raw) - f).norm(), 4e-3 * kStandardGravity)
          << "sensor " << s + 1 << " at " << unit.transpose();
    }
    // The gyro bias, from the still poses (3 deg/s drawn; 0.1 deg/s allowed).
    const Vec3 still = record.set.gyro[s].apply(errors[s].gyro.bias);
    EXPECT_GT(errors[s].gyro.bias.norm(), 0.5 * kDegToRad);
    EXPECT_LT(still.norm(), 0.1 * kDegToRad) << "sensor " << s + 1;
    ASSERT_FALSE(record.gyro_fits[s].empty());
    EXPECT_EQ(record.gyro_fits[s].back().method, CalibrationMethod::kStillGyroBias);
  }
}

TEST(CalibrateGuided, InPlaneRecoversTheArmPlaneOfEachChip) {
  TempDir dir;
  constexpr std::int64_t kSeed = 12;
  std::string transcript;
  // Long holds: a take that ends as the body starts to turn passes the
  // stillness test with up to ~2.5 mg of bias, which this design amplifies
  // (below); the rarer such takes, the steadier the check.
  const CalibrationRecord record =
      run_guided(dir, "plane", "plane", kSeed, {}, transcript, /*pose_hold_s=*/6.0);
  EXPECT_THAT(transcript, HasSubstr("Pose 5 of 5: set the arm at -45 degrees"));
  EXPECT_EQ(record.method, CalibrationMethod::kInPlane);
  const auto errors =
      sim::draw_rig_errors(sim::ErrorSigmas::uncalibrated(), static_cast<std::uint64_t>(kSeed));
  // The five angles span the arm's X-Z plane only: the fit must be right for
  // any arm angle in that plane (X and Z) within the span it was taken over,
  // not only at the five it saw. The design is ill-conditioned by
  // construction (X's reading only spans cos 45 to 1 g, so its scale and
  // offset are hard to tell apart): a pose average off by 1-2 mg, as a take
  // on a loaded machine can be, moves the fit by 10 mg and more; the worst
  // of the 16 points checked has come out 14 mg off in a CI run. The chips'
  // own errors are 30-60 mg, so 18 mg still fails an unfitted or wrong map.
  // (More samples a pose would steady it, but 400 took the test past its
  // two minutes under ASan.)
  for (std::size_t s = 0; s < 2; ++s) {
    for (const double angle_deg : {40.0, 15.0, -10.0, -37.0}) {
      const Vec3 f = in_plane_reference_mps2(angle_deg * kDegToRad);
      const Vec3 raw = chip_reading(errors[s].accel, f);
      const Vec3 corrected = record.set.accel[s].apply(raw);
      EXPECT_GT((raw - f).norm(), 0.02 * kStandardGravity);
      EXPECT_LT(std::abs(corrected.x() - f.x()), 18e-3 * kStandardGravity)
          << "sensor " << s + 1 << " at " << angle_deg;
      EXPECT_LT(std::abs(corrected.z() - f.z()), 18e-3 * kStandardGravity)
          << "sensor " << s + 1 << " at " << angle_deg;
    }
  }
}

TEST(CalibrateGuided, ClosedInputStopsWithoutWritingAnything) {
  TempDir dir;
  const std::string calibration = dir.file("calibration.toml");
  SimConfig config;
  config.set("simulation", "profile", "poses").set("calibration", "file", calibration);
  config.set("calibration", "required", false);
  DaemonProcess daemon(dir, config.text());
  ASSERT_TRUE(daemon.wait_ready()) << daemon.log();
  test::write_file(dir.file("enter.txt"), "\n");
  const std::string out = dir.file("calibrate.out");
  const int code = run_with_stdin(
      {OMEGACTL_BINARY, "--socket", daemon.socket(), "calibrate", "relative", "-n", "20"},
      dir.file("enter.txt"), out, 30000);
  EXPECT_EQ(code, 1);
  // Pose 1, or pose 2 if the one take of pose 1 was refused (a busy machine
  // can fault many pairs): either way the input ends first.
  EXPECT_THAT(read_file(out),
              ContainsRegex("input closed before pose [12] was taken; nothing written"));
  EXPECT_FALSE(std::filesystem::exists(calibration));
}

TEST(CalibrateGuided, NoOutputAndNoCalibrationFileIsAnErrorThatSaysWhatToSet) {
  TempDir dir;
  DaemonProcess daemon(dir, SimConfig().text());
  ASSERT_TRUE(daemon.wait_ready()) << daemon.log();
  test::write_file(dir.file("enter.txt"), "\n");
  const std::string out = dir.file("calibrate.out");
  const int code =
      run_with_stdin({OMEGACTL_BINARY, "--socket", daemon.socket(), "calibrate", "six"},
                     dir.file("enter.txt"), out, 30000);
  EXPECT_EQ(code, 1);
  EXPECT_THAT(read_file(out), HasSubstr("omegad has no calibration.file and no --output was "
                                        "given; pass --output FILE"));
}

}  // namespace
}  // namespace omega
