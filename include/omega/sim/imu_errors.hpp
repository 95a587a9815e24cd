// MPU-9150 error model: what one chip adds to the truth before its ADC.
//
// Per triad (accelerometer, gyro), the article's eq. (16)-(18) plus noise and
// a temperature term:
//   out = S M x + b + k_T (T(t) - T_ref) + sigma n,   n ~ N(0, 1) per axis
// S = diag(scale), M the misalignment (rows: the sensitive axes in the
// sensor's case axes), b the bias, k_T the bias temperature coefficient.
//
// Noise density to per-sample sigma: white noise of one-sided density N
// (units/sqrt(Hz)) seen through a noise bandwidth B (Hz) has
//   sigma = N * sqrt(B).
// A chip sampled at fs whose filter passes everything up to Nyquist has
// B = fs / 2 (the pair generator's default); behind a low-pass use that
// filter's equivalent noise bandwidth (pi/2 x the -3 dB cut-off for one pole).
// The datasheet densities (PS-MPU-9150A sections 6.1, 6.2) are
// 400 ug/sqrt(Hz) and 0.005 deg/s/sqrt(Hz): at fs = 1 kHz (B = 500 Hz) that
// is 8.94 mg and 0.112 deg/s per sample; at 100 Hz (B = 50 Hz), 2.83 mg and
// 0.0354 deg/s. Samples at distinct instants are independent.
#pragma once

#include <array>
#include <cstdint>

#include "omega/types.hpp"

namespace omega::sim {

/// 400 ug/sqrt(Hz) in m/s^2/sqrt(Hz) (PS-MPU-9150A section 6.2).
inline constexpr double kAccelNoiseDensity = 400e-6 * kStandardGravity;
/// 0.005 deg/s/sqrt(Hz) in rad/s/sqrt(Hz) (PS-MPU-9150A section 6.1).
inline constexpr double kGyroNoiseDensity = 0.005 * kDegToRad;

/// sigma = density * sqrt(bandwidth_hz).
[[nodiscard]] double noise_sigma(double density, double bandwidth_hz);

/// The noise bandwidth to give a source feeding a chip model that does not
/// filter (the fake MPU-9150 does not model its DLPF): the equivalent noise
/// bandwidth of the DLPF's -3 dB bandwidth taken as one pole, pi/2 x
/// dlpf_bandwidth_hz, but no more than the Nyquist band of the output rate.
/// For DLPF_CFG 1 (184 Hz) at 1 kHz: 289 Hz; DLPF_CFG 3 (44 Hz): 69 Hz.
[[nodiscard]] double dlpf_noise_bandwidth_hz(double dlpf_bandwidth_hz, double sample_rate_hz);

/// M from a small rotation of the sensitive triad (rotation vector, rad) and
/// its non-orthogonality: (y tilted towards x, z towards x, z towards y), rad.
/// Rows are unit vectors, so scale stays entirely in S.
[[nodiscard]] Mat3 misalignment_matrix(const Vec3& rotation_rad, const Vec3& nonorthogonality_rad);

struct TriadErrors {
  Vec3 scale = Vec3::Ones();             ///< S, 1 = ideal
  Mat3 misalignment = Mat3::Identity();  ///< M
  Vec3 bias = Vec3::Zero();              ///< b, SI (m/s^2 or rad/s)
  Vec3 bias_per_degc = Vec3::Zero();     ///< k_T, SI per deg C
  double noise_density = 0.0;            ///< SI per sqrt(Hz); 0 = noiseless
  /// S M.
  [[nodiscard]] Mat3 gain() const { return scale.asDiagonal() * misalignment; }
};

/// The die temperature: an exponential approach from start_c to settled_c
/// (warm-up) with time constant tau; tau <= 0 holds start_c.
struct TemperatureModel {
  double start_c = 25.0;
  double settled_c = 25.0;
  double time_constant_s = 0.0;
  double reference_c = 25.0;  ///< temperature at which the bias equals b
  [[nodiscard]] double at(double t) const noexcept;
};

struct ImuErrors {
  TriadErrors accel;
  TriadErrors gyro;
  TemperatureModel temperature;

  /// A perfect, noiseless chip.
  [[nodiscard]] static ImuErrors ideal() { return {}; }
  /// A perfect chip with the datasheet's noise densities.
  [[nodiscard]] static ImuErrors datasheet_noise();
};

/// 1-sigma figures from which an error set is drawn.
struct TriadSigmas {
  double bias = 0.0;                  ///< SI, per axis
  double scale = 0.0;                 ///< fraction (0.005 = 0.5 %), per axis
  double misalignment_rad = 0.0;      ///< per rotation-vector component
  double nonorthogonality_rad = 0.0;  ///< per non-orthogonality angle
  double bias_per_degc = 0.0;         ///< SI per deg C, per axis
};

struct ErrorSigmas {
  TriadSigmas accel;
  TriadSigmas gyro;
  double accel_noise_density = kAccelNoiseDensity;  ///< copied, not drawn
  double gyro_noise_density = kGyroNoiseDensity;
  TemperatureModel temperature;  ///< copied, not drawn

  /// What remains after calibration in the accuracy benchmark (issue 2):
  /// accelerometer 5 mg bias, 0.5 % scale, 0.3 deg misalignment (each rotation
  /// component and each non-orthogonality angle); gyro 0.05 deg/s bias, 0.5 %
  /// scale, 0.3 deg misalignment; datasheet noise.
  [[nodiscard]] static ErrorSigmas residual_after_calibration();
  /// An uncalibrated chip, for calibration tests: accelerometer 60 mg bias,
  /// 3 % scale, 2 deg rotation, 0.5 deg non-orthogonality; gyro 3 deg/s bias,
  /// 3 % scale, 2 deg rotation, 0.5 deg non-orthogonality; datasheet noise.
  [[nodiscard]] static ErrorSigmas uncalibrated();
};

/// Draws one chip's errors: every figure N(0, sigma) (scale = 1 + N(0, sigma)),
/// from std::mt19937_64(seed). Use a different seed for each chip.
[[nodiscard]] ImuErrors draw_imu_errors(const ErrorSigmas& sigmas, std::uint64_t seed);
/// Both chips of a rig, from seed (chip i uses mix_seed(seed, i)).
[[nodiscard]] std::array<ImuErrors, 2> draw_rig_errors(const ErrorSigmas& sigmas,
                                                       std::uint64_t seed);

/// One chip's analogue output given the truth in its own axes.
class ImuErrorModel {
 public:
  /// Bandwidths are the noise bandwidths B of the formula above (> 0). Throws
  /// std::invalid_argument for a non-positive bandwidth or negative density.
  ImuErrorModel(const ImuErrors& errors, std::uint64_t noise_seed, double accel_bandwidth_hz,
                double gyro_bandwidth_hz);

  /// The reading at time t (s) for sample key noise_index (the sample instant
  /// in ns since sim time 0, for both the pair generator and the source).
  [[nodiscard]] ImuSample output(const Vec3& specific_force, const Vec3& rate, double t,
                                 std::uint64_t noise_index) const;
  /// The same without noise: the expected reading.
  [[nodiscard]] Vec3 accel_mean(const Vec3& specific_force, double t) const;
  [[nodiscard]] Vec3 gyro_mean(const Vec3& rate, double t) const;

  [[nodiscard]] double accel_sigma() const noexcept { return accel_sigma_; }
  [[nodiscard]] double gyro_sigma() const noexcept { return gyro_sigma_; }
  [[nodiscard]] const ImuErrors& errors() const noexcept { return errors_; }

 private:
  ImuErrors errors_;
  Mat3 accel_gain_;
  Mat3 gyro_gain_;
  std::uint64_t seed_;
  double accel_sigma_;
  double gyro_sigma_;
};

}  // namespace omega::sim
