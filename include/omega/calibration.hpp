// Calibration fits: from averaged static (or turntable) poses to the applied
// form omega::AffineMap (corrected = K * reading + c), with a fit report.
//
// Two directions of fit, one routine.
//   The article uses least squares in two opposite directions (method.md
//   sections 3 and 4). fit_affine() does both, chosen by FitModel:
//   - kSensorModel, eq. (25): fit the sensor, reading = V * reference + b0,
//     W = [V | b0] = U P^T (P P^T)^-1, then correct with V^-1 (reading - b0),
//     i.e. K = V^-1, c = -V^-1 b0 (never the article's wrong eq. 26). The
//     references are the regressors, so they must span 3-D affinely; the
//     readings must too, or V has no inverse. Six-position is this model.
//   - kCorrectionModel, eq. (32)-(34): fit the correction itself,
//     reference = M * [reading; 1], M = U A^T (A A^T)^-1, so K = M[:, 0:3],
//     c = M[:, 3] and nothing is inverted. The readings are the regressors.
//     The relative calibration is this model (sensor 2 -> sensor 1).
//   The article's five-angle in-plane method (fit_in_plane) is the correction
//   model with references confined to the sensor's X-Z plane. There the
//   sensor model is impossible: P P^T is singular because every reference has
//   Y = 0. The correction model still solves, and K's Y row comes out exactly
//   zero: the calibration discards the Y axis (no alpha about Z from it).
//   fit_affine() itself refuses references that do not span 3-D; the in-plane
//   method is the one documented exception, reached only through
//   fit_in_plane().
//
// Degenerate pose sets are refused, with a message that says why and which
// pose to add (CalibrationError). A set is degenerate when, along some
// direction, its vectors vary by less than kMinPoseSpreadFraction of their RMS
// magnitude: the fit could not tell the map's response along that direction
// from its offset, and would be fitting noise. The in-plane method relaxes
// this for its readings to "not coplanar to 1 ppm": by construction its poses
// only vary out of the plane through noise and setting error (the article's
// data: by 0.007-0.08 % of g, condition numbers 1.6e3-2.0e4), so the Y column
// of its M is fitted to that scatter. Judge it by its condition number.
//
// Condition number: of the least-squares design matrix whose rows are
// [x_i / s, 1], x_i the regressor vectors and s their RMS magnitude. Scaling
// by s makes it unit-free (the same in g or m/s^2); a perfect six-position set
// gives sqrt(3). Parameter errors are roughly noise / |pose| times it.
//
// Units: the core is SI. References and readings of one fit share one unit,
// m/s^2 for accelerometers and rad/s for gyros; the map's offset, the residuals
// and the report come out in that same unit. Tables in g are converted at the
// edges with kStandardGravity. Poses are numbered from 1 in messages.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <stdexcept>
#include <string_view>
#include <vector>

#include "omega/affine.hpp"
#include "omega/types.hpp"

namespace omega {

/// A refused fit or an unusable calibration record. what() says what is wrong
/// and what to do about it.
class CalibrationError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// How a map was fitted. Also the "method" of a calibration record.
enum class CalibrationMethod : std::uint8_t {
  kGeneralSensorModel,      ///< fit_affine(..., kSensorModel): "general-sensor-model"
  kGeneralCorrectionModel,  ///< fit_affine(..., kCorrectionModel): "general-correction-model"
  kSixPosition,             ///< eq. 25, accelerometer or gyro: "six-position"
  kInPlane,                 ///< the article's five-angle method, eq. 32-34: "in-plane"
  kRelative,                ///< sensor 2 into sensor 1's axes, reference-free: "relative"
  kStillGyroBias,           ///< a gyro's bias from still poses (true rate zero): "still-gyro-bias"
};
/// The names quoted above, as written in calibration records.
std::string_view to_string(CalibrationMethod method);

enum class FitModel : std::uint8_t {
  kSensorModel,      ///< eq. 25: reading = V * reference + b0, K = V^-1
  kCorrectionModel,  ///< eq. 32: reference = K * reading + c
};

/// Fewest poses any fit accepts: an affine map in 3-D has 12 unknowns, and
/// each pose gives 3 equations. With exactly 4 the fit is exact and the
/// residual is 0 by construction; take 6 or more to have a check.
inline constexpr std::size_t kMinPoses = 4;
/// Smallest spread of a pose set along any direction, as a fraction of the
/// RMS pose magnitude (1 % of g is about 10 mg, a 0.6 degree tilt).
inline constexpr double kMinPoseSpreadFraction = 0.01;

struct FitReport {
  CalibrationMethod method = CalibrationMethod::kGeneralSensorModel;
  /// RMS over poses of |corrected - reference|, in the readings' unit
  /// (m/s^2 or rad/s). For kRelative: |mapped sensor 2 - sensor 1|.
  double rms_residual = 0.0;
  /// Unit-free condition number of the design (see the header comment), >= 1.
  double condition_number = 1.0;
  /// The offset's standard error per unit of noise on one pose's average:
  /// sqrt of the offset's diagonal entry of (X^T X)^-1 for the design rows
  /// [x_i, 1]. Six poses at +-X, +-Y, +-Z give 1/sqrt(6) = 0.41; poses that all
  /// lean one way leave the offset and the matrix hard to tell apart and give
  /// ten or more, whatever the condition number says. Times the pose noise (in
  /// the readings' unit), it is how far the fitted offset may be off. 0 when
  /// not computed (a report read back from a file).
  double offset_noise_gain = 0.0;
  /// corrected - reference for each pose, in input order, same unit.
  std::vector<Vec3> pose_residuals;
};

struct CalibrationFit {
  AffineMap map;
  FitReport report;
};

/// The unit direction u for the regressor of one more pose (a reading of
/// magnitude RMS |x_i| along u) that would most reduce the offset's standard
/// error of an affine fit with regressors `regressors`, among the 26
/// directions of a cube's faces, edges and corners: where the poses so far
/// are missing. Returns +Z when no candidate makes the offset observable
/// (fewer than three poses, or none non-zero).
[[nodiscard]] Vec3 most_informative_pose_direction(std::span<const Vec3> regressors);

/// The general least-squares fit from N >= 4 known poses. references[i] is
/// the true specific force (m/s^2) or rate (rad/s) in pose i, readings[i] the
/// sensor's average there, in the same unit. Throws CalibrationError for
/// mismatched sizes, fewer than 4 poses, non-finite input, or references or
/// readings that do not span 3-D affinely.
CalibrationFit fit_affine(std::span<const Vec3> references, std::span<const Vec3> readings,
                          FitModel model);

/// Averages at the six positions. plus_x is the reading with the reference
/// along the sensor's +X: for an accelerometer, +X pointing up (reads +g); for
/// a gyro, the table turning at +rate about the sensor's +X (right hand).
struct SixPositionReadings {
  Vec3 plus_x = Vec3::Zero();
  Vec3 minus_x = Vec3::Zero();
  Vec3 plus_y = Vec3::Zero();
  Vec3 minus_y = Vec3::Zero();
  Vec3 plus_z = Vec3::Zero();
  Vec3 minus_z = Vec3::Zero();
};

/// Six-position accelerometer calibration (eq. 25). readings_mps2 in m/s^2;
/// gravity_mps2 is the local gravity (standard gravity unless measured).
CalibrationFit fit_six_position_accel(const SixPositionReadings& readings_mps2,
                                      double gravity_mps2 = kStandardGravity);
/// Six-position gyro calibration (eq. 25) on a turntable at table_rate_radps
/// (> 0, rad/s); readings_radps in rad/s. The Earth's rate (7.3e-5 rad/s) is
/// not modelled.
CalibrationFit fit_six_position_gyro(const SixPositionReadings& readings_radps,
                                     double table_rate_radps);

/// The article's arm angles for the in-plane method, in its column order.
inline constexpr std::array<double, 5> kArticleArmAnglesDeg{45.0, 30.0, 0.0, -30.0, -45.0};
/// Reference specific force (m/s^2) with the arm at arm_angle_rad in the
/// sensor's X-Z plane: gravity * (cos a, 0, sin a), as the article's U.
Vec3 in_plane_reference_mps2(double arm_angle_rad, double gravity_mps2 = kStandardGravity);
/// The article's in-plane method (eq. 32-34) for N >= 4 poses.
/// references_mps2 must lie in the sensor's X-Z plane (Y = 0, e.g. from
/// in_plane_reference_mps2); readings_mps2 in m/s^2. K's Y row is zero.
CalibrationFit fit_in_plane(std::span<const Vec3> references_mps2,
                            std::span<const Vec3> readings_mps2);

/// Relative calibration: the map taking sensor 2's accelerometer readings into
/// sensor 1's axes, from K >= 4 static poses in arbitrary, unknown
/// orientations, using only that at rest both sensors see the same specific
/// force. sensor1_mps2[k] and sensor2_mps2[k] are the two sensors' averages in
/// pose k (m/s^2), each already corrected by that sensor's own map
/// (CalibrationSet::accel[0] and [1]; identity if it has none). Poses that are
/// all rotations about one axis leave that axis unobserved and are refused.
CalibrationFit fit_relative_accel(std::span<const Vec3> sensor1_mps2,
                                  std::span<const Vec3> sensor2_mps2);
/// own with accel[1] = relative ∘ own.accel[1]: sensor 2 then ends in sensor
/// 1's axes. Everything else is copied unchanged.
CalibrationSet compose_relative_accel(const CalibrationSet& own, const AffineMap& relative);

}  // namespace omega
