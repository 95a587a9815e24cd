// omegactl calibrate: the offline solver (`calibrate solve`) and the guided
// procedures against a running omegad (`calibrate relative|six|plane`).
//
// The maths is the core's (omega/calibration.hpp); this layer reads pose
// tables, judges a fit for a person (good / marginal / redo and why), builds
// the calibration record and writes it atomically.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include <nlohmann/json.hpp>

#include "omega/calibration.hpp"
#include "omega/calibration_record.hpp"
#include "omega/types.hpp"
#include "subcommand.hpp"

namespace omega::ctl {

/// A pose table or an option that cannot be used; what() names the file,
/// the line, the column and what was expected.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// The procedures `calibrate solve` and the guided commands know.
enum class Procedure : std::uint8_t {
  kSixPosition,  ///< "six": eq. 25, references along +-X, +-Y, +-Z
  kInPlane,      ///< "plane": the article's five-angle method, eq. 32-34
  kRelative,     ///< "relative": sensor 2 into sensor 1's axes, no reference needed
};
std::optional<Procedure> parse_procedure(std::string_view name);
std::string_view procedure_name(Procedure procedure);
CalibrationMethod method_of(Procedure procedure);

/// One row of a pose table, in g. For kRelative, ref is sensor 1's average
/// and meas sensor 2's.
struct PoseRow {
  Vec3 ref_g = Vec3::Zero();
  Vec3 meas_g = Vec3::Zero();
  std::size_t line = 0;  ///< 1-based line in the file
};

/// The column names of a pose table, in the order `calibrate solve` writes
/// them; a file may order them differently.
inline constexpr std::array<std::string_view, 6> kPoseColumns{"ref_x",  "ref_y",  "ref_z",
                                                              "meas_x", "meas_y", "meas_z"};

/// Parses a pose table: '#' comment lines and blank lines anywhere, one
/// header row naming exactly the six columns, then one row of six finite
/// numbers per pose. source_name starts every message. Throws InputError.
std::vector<PoseRow> parse_pose_csv(std::string_view text, std::string_view source_name);

/// Runs the procedure's fit on rows in g (converted to m/s^2 for the core).
/// Throws CalibrationError from the core with its reason.
CalibrationFit solve_poses(Procedure procedure, const std::vector<PoseRow>& rows);

enum class Verdict : std::uint8_t { kGood, kMarginal, kRedo };
std::string_view to_string(Verdict verdict);

struct Judgement {
  Verdict verdict = Verdict::kGood;
  std::string reason;  ///< why, and for marginal/redo what to do
  /// The fitted offset's standard error (m/s^2, 1 sigma per axis); 0 when
  /// unknown (too few poses to tell the noise, or the in-plane fit).
  double offset_error = 0.0;
};

/// RMS residual (g) above which a fit is marginal, and above which it must be
/// redone. Averages of 500 samples of an MPU-9150 scatter by ~0.3 mg; a few
/// mg means poses that were not what they claim (moving, misplaced, wrong
/// reference), 10 mg is a 0.6 degree error.
inline constexpr double kGoodResidualG = 3e-3;
inline constexpr double kRedoResidualG = 10e-3;
/// Condition numbers (unit-free, see calibration.hpp) for the six-position and
/// relative fits. A perfect six-position set has sqrt(3).
inline constexpr double kGoodCondition = 10.0;
inline constexpr double kRedoCondition = 100.0;

/// The fitted offset's standard error (1 sigma per axis, g) above which a fit
/// is marginal. The estimator's error model assumes 5 mg left by calibration
/// (estimator.residual_bias_mg); a fit should leave well under that.
inline constexpr double kGoodOffsetErrorG = 1e-3;

/// One pose average's noise (1 sigma per axis, the readings' unit) as the
/// fit's residuals show it, sqrt(sum |r_i|^2 / (3 (N - 4))); 0 for N <= 4
/// poses, whose residuals are zero by construction.
double residual_pose_noise(const FitReport& report);

/// The fitted offset's standard error: the design's offset_noise_gain times
/// the larger of `measured_pose_noise` (from the takes' scatter, the
/// readings' unit; 0 = not measured) and residual_pose_noise(). Poses that
/// all lean one way make it large whatever the residual. 0 when unknown.
double offset_standard_error(const FitReport& report, double measured_pose_noise);

/// The verdict on a fit of `poses` poses by `procedure`. The in-plane fit's
/// condition number and offset error are large by construction (its poses
/// vary out of the plane only by noise) and are not judged.
/// `measured_pose_noise` as for offset_standard_error().
Judgement judge_fit(Procedure procedure, const FitReport& report, std::size_t poses,
                    double measured_pose_noise = 0.0);

/// The fit as a person reads it (matrix, offset in g, residuals in mg,
/// condition number, verdict).
std::string format_fit(Procedure procedure, const CalibrationFit& fit, const Judgement& judgement,
                       std::string_view label);
/// The same for scripts: matrix, offset_g, rms_residual_g, condition_number,
/// offset_error_g (null when unknown),
/// pose_residuals_g, verdict, reason.
nlohmann::json fit_json(Procedure procedure, const CalibrationFit& fit, const Judgement& judgement);

/// Writes `text` to `path` so that a crash leaves either the old file or the
/// new one, never a mix: a temporary file in the same directory, fsync,
/// rename over the file, fsync of the directory. An existing file is first
/// kept as `path`.bak (written the same way). Throws std::runtime_error
/// naming the file, the errno text and the fix.
void write_file_atomically(const std::string& path, std::string_view text);

/// The samples of one pose as the raw watch stream delivered them, each
/// sensor in its own axes (m/s^2, rad/s).
struct PoseSamples {
  std::array<std::vector<Vec3>, 2> accel;
  std::array<std::vector<Vec3>, 2> gyro;
  /// Pairs flagged "fault", not in the vectors; more than a tenth of the
  /// good ones make the pose unusable.
  std::size_t faults = 0;
};

/// Stillness limits. The MPU-9150 at its widest DLPF scatters by ~7 mg and
/// ~0.09 deg/s per sample (400 ug/sqrt(Hz), 0.005 deg/s/sqrt(Hz), RM-MPU-9150A
/// section 6.2, over ~300 Hz); a hand on the body or a swing is many times
/// more. Drift: the means of the pose's two halves, which catches a slow
/// tilt that the per-sample scatter hides.
inline constexpr double kStillAccelStdG = 0.02;
inline constexpr double kStillGyroStdDegps = 0.5;
inline constexpr double kStillDriftG = 0.005;

struct Stillness {
  bool still = false;
  std::string reason;           ///< for a moving pose: which sensor, axis, value and limit
  double accel_std_g = 0.0;     ///< largest over both sensors and axes
  double gyro_std_degps = 0.0;  ///< largest over both sensors and axes
  double accel_drift_g = 0.0;   ///< largest |second-half mean - first-half mean|
  /// The noise on one accelerometer mean (g, 1 sigma per axis): accel_std_g
  /// over the square root of the sample count.
  double accel_mean_noise_g = 0.0;
};
/// The stillness test on a pose's samples (at least 2 per sensor).
Stillness judge_stillness(const PoseSamples& samples);

struct PoseMeans {
  std::array<Vec3, 2> accel{Vec3::Zero(), Vec3::Zero()};
  std::array<Vec3, 2> gyro{Vec3::Zero(), Vec3::Zero()};
};
PoseMeans average_pose(const PoseSamples& samples);

/// Options of `calibrate solve`.
struct SolveOptions {
  Procedure procedure = Procedure::kRelative;
  std::string file;
  bool json = false;
  std::string output;  ///< empty: no calibration file
  int sensor = 1;      ///< six/plane: the sensor the map is for (1 or 2)
  CalibrationConfig configuration;
  std::array<std::uint8_t, 2> addresses = kDefaultSensorAddresses;
};
int command_calibrate_solve(const SolveOptions& options);

/// Options of the guided `calibrate relative|six|plane`.
struct GuidedOptions {
  Procedure procedure = Procedure::kRelative;
  std::size_t samples = 500;  ///< per pose
  std::size_t poses = 6;      ///< relative only: how many (>= 4)
  std::string output;         ///< empty: the daemon's calibration.file
  std::string identity;       ///< configuration.identity of the record
  bool reload = true;         ///< SIGHUP omegad after writing
  int timeout_ms = 10000;     ///< a pose's samples must arrive within this
};
int command_calibrate_guided(const std::string& socket, const GuidedOptions& options);

/// `omegactl calibrate ...` on the command line: registers its subcommands
/// and options on construction; run() after parsing.
class CalibrateCommand final : public Subcommand {
 public:
  explicit CalibrateCommand(CLI::App& app);
  /// Exit status: 0 done, 1 error, 2 the fit must be redone (nothing written).
  int run(const std::string& socket) override;

 private:
  CLI::App* solve_ = nullptr;
  std::array<CLI::App*, 3> guided_{};  ///< relative, six, plane
  std::string solve_method_;
  SolveOptions solve_options_;
  std::string accel_range_;
  std::string gyro_range_;
  std::vector<double> baseline_;
  GuidedOptions guided_options_;
  bool no_reload_ = false;
};

}  // namespace omega::ctl
