// Least-squares affine fits (method.md sections 3 and 4) and the checks that
// refuse pose sets they cannot honestly fit.
#include <Eigen/LU>
#include <Eigen/SVD>
#include <array>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <vector>

#include "omega/calibration.hpp"
#include "pose_spread.hpp"

namespace omega {

std::string_view to_string(CalibrationMethod method) {
  switch (method) {
    case CalibrationMethod::kGeneralSensorModel: return "general-sensor-model";
    case CalibrationMethod::kGeneralCorrectionModel: return "general-correction-model";
    case CalibrationMethod::kSixPosition: return "six-position";
    case CalibrationMethod::kInPlane: return "in-plane";
    case CalibrationMethod::kRelative: return "relative";
    case CalibrationMethod::kStillGyroBias: return "still-gyro-bias";
  }
  return "unknown";
}

namespace {

using calibration_detail::analyse_spread;
using calibration_detail::format_direction;
using calibration_detail::format_percent;
using calibration_detail::PoseSpread;

// Readings of the in-plane method only have to be "not coplanar" (see the
// header): 1 ppm is far below any real scatter and far above rounding.
constexpr double kInPlaneMinReadingSpread = 1e-6;
// A fitted sensor matrix V with a smaller singular-value ratio has no usable
// inverse. The spread checks make this unreachable for sane data.
constexpr double kMinSensorMatrixRcond = 1e-9;

// What a set of vectors is called in messages, and what to do about it: `add`
// when there are too few poses, `fix_line` when they lie on a line (or are
// all the same), `fix_plane` when they lie in a plane. "@" stands for the
// direction(s) in question.
struct Role {
  std::string_view subject;   // "the references", "sensor 2's readings"
  std::string_view counted;   // "references", "readings of sensor 2" (after a number)
  std::string_view singular;  // "the reference", "sensor 2's reading"
  std::string_view add;
  std::string_view fix_line;
  std::string_view fix_plane;
};

constexpr std::string_view kAddReferencePose =
    "Add a pose whose reference has a large component along @ (for gravity poses: that "
    "direction of the sensor pointing up or down).";
constexpr std::string_view kAddReadingPose =
    "Add a pose whose reading varies along @ (for gravity poses: that direction of the sensor "
    "pointing up or down).";
constexpr std::string_view kAddArmAngle =
    "Take at least four arm angles spread over the plane, e.g. the article's 45, 30, 0, -30 and "
    "-45 degrees.";
constexpr std::string_view kAddRelativePose =
    "Add a pose with the body turned so that @ points up or down.";
constexpr std::string_view kDeadChannel =
    "The references do vary there, so the sensor does not respond along @: a channel is dead, "
    "stuck or saturated. Check the sensor and its full-scale range, then measure again.";

constexpr Role kReferencesRole{"the references",  "references",      "the reference",
                               kAddReferencePose, kAddReferencePose, kAddReferencePose};
constexpr Role kSensorReadingsRole{"the readings",  "readings",   "the reading",
                                   kAddReadingPose, kDeadChannel, kDeadChannel};
constexpr Role kCorrectionReadingsRole{"the readings",  "readings",      "the reading",
                                       kAddReadingPose, kAddReadingPose, kAddReadingPose};
constexpr Role kInPlaneReadingsRole{
    "the readings",
    "readings",
    "the reading",
    kAddArmAngle,
    kDeadChannel,
    "The in-plane method fits the coefficient of the reading along @ from the poses' small "
    "scatter out of the arm's plane, and these have none, so eq. 32's (A A^T) is singular. "
    "Use the six-position or the relative calibration, which observe all three axes."};
constexpr Role kInPlaneReferencesRole{"the references", "references", "the reference",
                                      kAddArmAngle,     kAddArmAngle, kAddArmAngle};
constexpr Role kRelativeSensor1Role{
    "sensor 1's readings",
    "readings of sensor 1",
    "sensor 1's reading",
    kAddRelativePose,
    kAddRelativePose,
    "All poses are rotations about that axis (sensor 1's axes), so the map along it is not "
    "observed: add a pose with the body turned so that @ points up or down."};
constexpr Role kRelativeSensor2Role{
    "sensor 2's readings",
    "readings of sensor 2",
    "sensor 2's reading",
    kAddRelativePose,
    kAddRelativePose,
    "All poses are rotations about that axis (sensor 2's axes), so the map along it is not "
    "observed: add a pose with the body turned so that @ points up or down."};

struct FitSpec {
  CalibrationMethod method;
  FitModel model;
  Role reference_role;
  Role reading_role;
  // Required spread of each set; the number of directions that must reach it
  // is 3, except for the in-plane references (2: they lie in the X-Z plane).
  double min_reference_spread;
  int reference_dimensions;
  double min_reading_spread;
};

std::string with_direction(std::string_view text, const std::string& dirs) {
  std::string out(text);
  for (std::size_t at = out.find('@'); at != std::string::npos; at = out.find('@', at + 1)) {
    out.replace(at, 1, dirs);
    at += dirs.size() - 1;
  }
  return out;
}

std::string prefix(const FitSpec& spec) {
  return std::string(to_string(spec.method)) + " fit: ";
}

std::string format_vector(const Vec3& v) {
  char buf[128];
  // + 0.0 turns -0 into 0.
  std::snprintf(buf, sizeof buf, "(%g, %g, %g)", v.x() + 0.0, v.y() + 0.0, v.z() + 0.0);
  return buf;
}

[[noreturn]] void refuse(const FitSpec& spec, const std::string& why) {
  throw CalibrationError(prefix(spec) + why);
}

void check_finite(const FitSpec& spec, std::span<const Vec3> poses, const Role& role) {
  for (std::size_t i = 0; i < poses.size(); ++i) {
    if (!poses[i].allFinite()) {
      refuse(spec, "pose " + std::to_string(i + 1) + ": " + std::string(role.singular) + " " +
                       format_vector(poses[i]) + " is not finite. Measure pose " +
                       std::to_string(i + 1) +
                       " again (a non-finite average usually means a failed read).");
    }
  }
}

// Refuses a pose set whose vectors do not fill `dimensions` directions with
// at least min_fraction spread, naming the missing directions.
void check_spread(const FitSpec& spec, std::span<const Vec3> poses, const Role& role,
                  double min_fraction, int dimensions) {
  const PoseSpread spread = analyse_spread(poses);
  const int rank = spread.rank(min_fraction);
  if (rank >= dimensions) return;
  const std::string n = std::to_string(poses.size());
  const std::string need =
      " of their magnitude (at least " + format_percent(min_fraction) + " is needed)";
  const auto dir = [&](int k) { return format_direction(spread.directions.col(k)); };
  if (rank == 0) {
    refuse(spec, "in all " + n + " poses, " + std::string(role.subject) +
                     " are the same to within " + format_percent(spread.fraction(0)) + need +
                     ": the poses do not differ. " +
                     with_direction(role.fix_line, "each of X, Y and Z in turn"));
  }
  if (rank == 1) {
    refuse(spec, "in the " + n + " poses, " + std::string(role.subject) + " lie on a line along " +
                     dir(0) + ": across it they vary by only " +
                     format_percent(spread.fraction(1)) + " and " +
                     format_percent(spread.fraction(2)) + need +
                     ", so the map across that line is not observed. " +
                     with_direction(role.fix_line, dir(1) + " and " + dir(2)));
  }
  // rank 2 with 3 required; the in-plane references (2 required) cannot get here.
  refuse(spec, "in the " + n + " poses, " + std::string(role.subject) + " lie in a plane: along " +
                   dir(2) + " they vary by only " + format_percent(spread.fraction(2)) + need +
                   ", so the map's response along that direction cannot be told from its "
                   "offset. " +
                   with_direction(role.fix_plane, dir(2)));
}

void check_inputs(const FitSpec& spec, std::span<const Vec3> references,
                  std::span<const Vec3> readings) {
  if (references.size() != readings.size()) {
    refuse(spec, std::to_string(references.size()) + " " +
                     std::string(spec.reference_role.counted) + " but " +
                     std::to_string(readings.size()) + " " +
                     std::string(spec.reading_role.counted) +
                     ". Give exactly one of each per pose, in the same order.");
  }
  if (references.empty()) {
    refuse(spec, "no poses given. A fit needs at least " + std::to_string(kMinPoses) +
                     " poses spanning 3-D, e.g. the six with +X, -X, +Y, -Y, +Z and -Z up.");
  }
  check_finite(spec, references, spec.reference_role);
  check_finite(spec, readings, spec.reading_role);
  if (references.size() < kMinPoses) {
    // Say which directions the poses so far leave out, so that the poses to
    // add are the useful ones.
    const Role& regressors =
        spec.model == FitModel::kSensorModel ? spec.reference_role : spec.reading_role;
    const PoseSpread spread =
        analyse_spread(spec.model == FitModel::kSensorModel ? references : readings);
    const int covered = spread.rank(kMinPoseSpreadFraction);
    std::string dirs;
    for (int k = std::max(covered, 1); k < 3; ++k) {
      if (!dirs.empty()) dirs += " and ";
      dirs += format_direction(spread.directions.col(k));
    }
    refuse(spec, std::to_string(references.size()) + " poses given, at least " +
                     std::to_string(kMinPoses) +
                     " are needed (an affine map in 3-D has 12 unknowns and each pose gives 3 "
                     "equations); " +
                     std::string(regressors.subject) + " so far do not vary along " + dirs + ". " +
                     with_direction(regressors.add, dirs));
  }
  // The regressors first: without them there is no fit at all.
  const auto check_references = [&] {
    check_spread(spec, references, spec.reference_role, spec.min_reference_spread,
                 spec.reference_dimensions);
  };
  const auto check_readings = [&] {
    check_spread(spec, readings, spec.reading_role, spec.min_reading_spread, 3);
  };
  if (spec.model == FitModel::kSensorModel) {
    check_references();
    check_readings();
  } else {
    check_readings();
    check_references();
  }
}

struct AffineSolution {
  Mat3 linear;
  Vec3 offset;
  double condition_number;
  double offset_noise_gain;
};

// The RMS magnitude of the regressors, which scales the design to unit-free.
double rms_magnitude(std::span<const Vec3> x) {
  double sum_sq = 0.0;
  for (const Vec3& v : x) sum_sq += v.squaredNorm();
  return std::sqrt(sum_sq / static_cast<double>(x.size()));
}

Eigen::MatrixXd scaled_design(std::span<const Vec3> x, double scale) {
  Eigen::MatrixXd design(static_cast<Eigen::Index>(x.size()), 4);
  for (std::size_t i = 0; i < x.size(); ++i) {
    design.row(static_cast<Eigen::Index>(i)) << x[i].transpose() / scale, 1.0;
  }
  return design;
}

// sqrt([(D^T D)^-1]_33) from D's SVD D = U S V^T: (D^T D)^-1 = V S^-2 V^T.
// Scaling the first three columns leaves the offset's entry unchanged.
double offset_gain(const Eigen::JacobiSVD<Eigen::MatrixXd>& svd) {
  const Eigen::VectorXd& s = svd.singularValues();
  double sum = 0.0;
  for (Eigen::Index k = 0; k < s.size(); ++k) {
    const double v = svd.matrixV()(3, k);
    sum += v * v / (s(k) * s(k));
  }
  return std::sqrt(sum);
}

// Least squares t_i = linear * x_i + offset over all poses, through an SVD of
// the scaled design [x_i / s, 1] (never the normal equations, which would
// square its condition number).
AffineSolution solve_affine(std::span<const Vec3> x, std::span<const Vec3> t) {
  const double scale = rms_magnitude(x);  // > 0 after check_spread
  const Eigen::MatrixXd design = scaled_design(x, scale);
  Eigen::MatrixXd target(design.rows(), 3);
  for (std::size_t i = 0; i < t.size(); ++i) {
    target.row(static_cast<Eigen::Index>(i)) = t[i].transpose();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(design, Eigen::ComputeThinU | Eigen::ComputeThinV);
  const Eigen::MatrixXd solution = svd.solve(target);  // 4 x 3
  AffineSolution out;
  out.linear = solution.topRows(3).transpose() / scale;
  out.offset = solution.row(3).transpose();
  out.condition_number = svd.singularValues()(0) / svd.singularValues()(3);
  out.offset_noise_gain = offset_gain(svd);
  return out;
}

CalibrationFit fit(const FitSpec& spec, std::span<const Vec3> references,
                   std::span<const Vec3> readings) {
  check_inputs(spec, references, readings);
  CalibrationFit out;
  if (spec.model == FitModel::kSensorModel) {
    // eq. 25: W = [V | b0], corrected = V^-1 (reading - b0).
    const AffineSolution w = solve_affine(references, readings);
    const Vec3 v_singular = calibration_detail::singular_values(w.linear);
    if (!(v_singular(2) > kMinSensorMatrixRcond * v_singular(0))) {
      refuse(spec, "the fitted sensor matrix V has no usable inverse (singular values " +
                       format_vector(v_singular) +
                       "). Check that every channel of the sensor responds, then measure again.");
    }
    out.map.matrix = w.linear.inverse();
    out.map.offset = -out.map.matrix * w.offset;
    out.report.condition_number = w.condition_number;
    // The sensor model's offset is -V^-1 b0: b0's error, mapped by V^-1 ~ I.
    out.report.offset_noise_gain = w.offset_noise_gain;
  } else {
    // eq. 32: M = U A^T (A A^T)^-1 maps readings to references directly.
    const AffineSolution m = solve_affine(readings, references);
    out.map.matrix = m.linear;
    out.map.offset = m.offset;
    out.report.condition_number = m.condition_number;
    out.report.offset_noise_gain = m.offset_noise_gain;
  }
  out.report.method = spec.method;
  out.report.pose_residuals.reserve(references.size());
  double sum_sq = 0.0;
  for (std::size_t i = 0; i < references.size(); ++i) {
    const Vec3 r = out.map.apply(readings[i]) - references[i];
    out.report.pose_residuals.push_back(r);
    sum_sq += r.squaredNorm();
  }
  out.report.rms_residual = std::sqrt(sum_sq / static_cast<double>(references.size()));
  return out;
}

std::array<Vec3, 6> six_position_references(double magnitude) {
  return {Vec3::UnitX() * magnitude,  -Vec3::UnitX() * magnitude, Vec3::UnitY() * magnitude,
          -Vec3::UnitY() * magnitude, Vec3::UnitZ() * magnitude,  -Vec3::UnitZ() * magnitude};
}

std::array<Vec3, 6> six_position_readings(const SixPositionReadings& r) {
  return {r.plus_x, r.minus_x, r.plus_y, r.minus_y, r.plus_z, r.minus_z};
}

CalibrationFit fit_six_position(const SixPositionReadings& readings, double magnitude) {
  const FitSpec spec{CalibrationMethod::kSixPosition,
                     FitModel::kSensorModel,
                     kReferencesRole,
                     kSensorReadingsRole,
                     kMinPoseSpreadFraction,
                     3,
                     kMinPoseSpreadFraction};
  const auto refs = six_position_references(magnitude);
  const auto reads = six_position_readings(readings);
  return fit(spec, refs, reads);
}

}  // namespace

Vec3 most_informative_pose_direction(std::span<const Vec3> regressors) {
  std::vector<Vec3> poses(regressors.begin(), regressors.end());
  const double magnitude = poses.empty() ? 0.0 : rms_magnitude(poses);
  if (!(magnitude > 0.0) || !std::isfinite(magnitude)) return Vec3::UnitZ();
  poses.push_back(Vec3::Zero());
  Vec3 best = Vec3::UnitZ();
  double best_gain = std::numeric_limits<double>::infinity();
  for (int i = -1; i <= 1; ++i) {
    for (int j = -1; j <= 1; ++j) {
      for (int k = -1; k <= 1; ++k) {
        if (i == 0 && j == 0 && k == 0) continue;
        const Vec3 u = Vec3(i, j, k).normalized();
        poses.back() = u * magnitude;
        // A candidate that leaves the design rank-deficient (too few poses,
        // or all in one plane) leaves the offset unobserved: never the best.
        const Eigen::JacobiSVD<Eigen::MatrixXd> svd(scaled_design(poses, magnitude),
                                                    Eigen::ComputeThinU | Eigen::ComputeThinV);
        const Eigen::VectorXd& s = svd.singularValues();
        if (s.size() < 4 || !(s(3) > 1e-9 * s(0))) continue;
        const double gain = offset_gain(svd);
        if (gain < best_gain) {
          best_gain = gain;
          best = u;
        }
      }
    }
  }
  return best;
}

CalibrationFit fit_affine(std::span<const Vec3> references, std::span<const Vec3> readings,
                          FitModel model) {
  const bool sensor = model == FitModel::kSensorModel;
  const FitSpec spec{
      sensor ? CalibrationMethod::kGeneralSensorModel : CalibrationMethod::kGeneralCorrectionModel,
      model,
      kReferencesRole,
      sensor ? kSensorReadingsRole : kCorrectionReadingsRole,
      kMinPoseSpreadFraction,
      3,
      kMinPoseSpreadFraction};
  return fit(spec, references, readings);
}

CalibrationFit fit_six_position_accel(const SixPositionReadings& readings_mps2,
                                      double gravity_mps2) {
  if (!(std::isfinite(gravity_mps2) && gravity_mps2 > 0.0)) {
    throw CalibrationError(
        "six-position fit: gravity must be a positive finite value in m/s^2 "
        "(standard gravity is 9.80665), got " +
        std::to_string(gravity_mps2) + ".");
  }
  return fit_six_position(readings_mps2, gravity_mps2);
}

CalibrationFit fit_six_position_gyro(const SixPositionReadings& readings_radps,
                                     double table_rate_radps) {
  if (!(std::isfinite(table_rate_radps) && table_rate_radps > 0.0)) {
    throw CalibrationError(
        "six-position fit: the turntable rate must be a positive finite "
        "value in rad/s, got " +
        std::to_string(table_rate_radps) +
        ". Give its magnitude; the six positions supply the signs.");
  }
  return fit_six_position(readings_radps, table_rate_radps);
}

Vec3 in_plane_reference_mps2(double arm_angle_rad, double gravity_mps2) {
  return Vec3(std::cos(arm_angle_rad), 0.0, std::sin(arm_angle_rad)) * gravity_mps2;
}

CalibrationFit fit_in_plane(std::span<const Vec3> references_mps2,
                            std::span<const Vec3> readings_mps2) {
  const FitSpec spec{CalibrationMethod::kInPlane, FitModel::kCorrectionModel,
                     kInPlaneReferencesRole,      kInPlaneReadingsRole,
                     kMinPoseSpreadFraction,      2,
                     kInPlaneMinReadingSpread};
  std::vector<Vec3> in_plane(references_mps2.begin(), references_mps2.end());
  for (std::size_t i = 0; i < in_plane.size(); ++i) {
    Vec3& r = in_plane[i];
    if (std::isfinite(r.norm()) && std::abs(r.y()) > 1e-9 * r.norm()) {
      refuse(spec, "pose " + std::to_string(i + 1) + "'s reference " + format_vector(r) +
                       " m/s^2 has a Y component, but the in-plane method takes references in "
                       "the sensor's X-Z plane (Y = 0, see in_plane_reference_mps2). For other "
                       "references use fit_affine.");
    }
    // Rounding-level Y (cos/sin products) must not leak into K's Y row, which
    // then comes out exactly zero: the Y column of the targets is zero.
    r.y() = 0.0;
  }
  return fit(spec, in_plane, readings_mps2);
}

CalibrationFit fit_relative_accel(std::span<const Vec3> sensor1_mps2,
                                  std::span<const Vec3> sensor2_mps2) {
  // Sensor 1's readings play the references, sensor 2's the readings: the
  // correction model maps sensor 2 onto sensor 1 directly.
  const FitSpec spec{CalibrationMethod::kRelative, FitModel::kCorrectionModel, kRelativeSensor1Role,
                     kRelativeSensor2Role,         kMinPoseSpreadFraction,     3,
                     kMinPoseSpreadFraction};
  return fit(spec, sensor1_mps2, sensor2_mps2);
}

CalibrationSet compose_relative_accel(const CalibrationSet& own, const AffineMap& relative) {
  CalibrationSet out = own;
  out.accel[1] = relative.after(own.accel[1]);
  return out;
}

}  // namespace omega
