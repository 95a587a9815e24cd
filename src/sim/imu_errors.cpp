#include "omega/sim/imu_errors.hpp"

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "detail.hpp"
#include "omega/sim/noise.hpp"

namespace omega::sim {

double noise_sigma(double density, double bandwidth_hz) {
  detail::require(std::isfinite(density) && density >= 0.0, "noise_sigma", "density", density,
                  "give a noise density >= 0 (SI per sqrt(Hz))");
  detail::require(std::isfinite(bandwidth_hz) && bandwidth_hz > 0.0, "noise_sigma", "bandwidth_hz",
                  bandwidth_hz,
                  "give the noise bandwidth in Hz, > 0 (fs / 2 for an unfiltered chip)");
  return density * std::sqrt(bandwidth_hz);
}

double dlpf_noise_bandwidth_hz(double dlpf_bandwidth_hz, double sample_rate_hz) {
  detail::require(std::isfinite(dlpf_bandwidth_hz) && dlpf_bandwidth_hz > 0.0,
                  "dlpf_noise_bandwidth_hz", "dlpf_bandwidth_hz", dlpf_bandwidth_hz,
                  "give the DLPF's -3 dB bandwidth in Hz (PS-MPU-9150A table: 260 ... 5 Hz)");
  detail::require(std::isfinite(sample_rate_hz) && sample_rate_hz > 0.0, "dlpf_noise_bandwidth_hz",
                  "sample_rate_hz", sample_rate_hz, "give the output rate in Hz, > 0");
  return std::min(kPi / 2.0 * dlpf_bandwidth_hz, sample_rate_hz / 2.0);
}

Mat3 misalignment_matrix(const Vec3& rotation_rad, const Vec3& nonorthogonality_rad) {
  const double angle = rotation_rad.norm();
  const Mat3 rotation = angle > 0.0
                            ? Eigen::AngleAxisd(angle, rotation_rad / angle).toRotationMatrix()
                            : Mat3::Identity();
  // Sensitive axes in the rotated triad: x kept, y tilted towards x, z tilted
  // towards x and y; each a unit vector.
  const double sa = std::sin(nonorthogonality_rad[0]);
  const double sb = std::sin(nonorthogonality_rad[1]);
  const double sc = std::sin(nonorthogonality_rad[2]);
  Mat3 skew;
  skew << 1.0, 0.0, 0.0,                  //
      sa, std::sqrt(1.0 - sa * sa), 0.0,  //
      sb, sc, std::sqrt(std::max(0.0, 1.0 - sb * sb - sc * sc));
  // Reading i = s_i . x with s_i = R t_i, so M = T R^T.
  return skew * rotation.transpose();
}

double TemperatureModel::at(double t) const noexcept {
  if (time_constant_s <= 0.0 || t <= 0.0) return start_c;
  return settled_c + (start_c - settled_c) * std::exp(-t / time_constant_s);
}

ImuErrors ImuErrors::datasheet_noise() {
  ImuErrors e;
  e.accel.noise_density = kAccelNoiseDensity;
  e.gyro.noise_density = kGyroNoiseDensity;
  return e;
}

ErrorSigmas ErrorSigmas::residual_after_calibration() {
  ErrorSigmas s;
  s.accel.bias = 5e-3 * kStandardGravity;
  s.accel.scale = 0.005;
  s.accel.misalignment_rad = 0.3 * kDegToRad;
  s.accel.nonorthogonality_rad = 0.3 * kDegToRad;
  s.gyro.bias = 0.05 * kDegToRad;
  s.gyro.scale = 0.005;
  s.gyro.misalignment_rad = 0.3 * kDegToRad;
  s.gyro.nonorthogonality_rad = 0.3 * kDegToRad;
  return s;
}

ErrorSigmas ErrorSigmas::uncalibrated() {
  ErrorSigmas s;
  s.accel.bias = 60e-3 * kStandardGravity;
  s.accel.scale = 0.03;
  s.accel.misalignment_rad = 2.0 * kDegToRad;
  s.accel.nonorthogonality_rad = 0.5 * kDegToRad;
  s.gyro.bias = 3.0 * kDegToRad;
  s.gyro.scale = 0.03;
  s.gyro.misalignment_rad = 2.0 * kDegToRad;
  s.gyro.nonorthogonality_rad = 0.5 * kDegToRad;
  return s;
}

namespace {

Vec3 normal3(std::mt19937_64& engine, double sigma) {
  Vec3 v;
  for (int i = 0; i < 3; ++i) v[i] = sigma * detail::standard_normal(engine);
  return v;
}

TriadErrors draw_triad(const TriadSigmas& sigmas, double density, std::mt19937_64& engine) {
  for (const double s : {sigmas.bias, sigmas.scale, sigmas.misalignment_rad,
                         sigmas.nonorthogonality_rad, sigmas.bias_per_degc}) {
    detail::require(std::isfinite(s) && s >= 0.0, "draw_imu_errors", "sigma", s,
                    "give finite 1-sigma figures >= 0");
  }
  // Always draw every figure, so changing one sigma leaves the others' draws alone.
  TriadErrors e;
  e.bias = normal3(engine, sigmas.bias);
  e.scale = Vec3::Ones() + normal3(engine, sigmas.scale);
  const Vec3 rotation = normal3(engine, sigmas.misalignment_rad);
  const Vec3 nonorthogonality = normal3(engine, sigmas.nonorthogonality_rad);
  e.misalignment = misalignment_matrix(rotation, nonorthogonality);
  e.bias_per_degc = normal3(engine, sigmas.bias_per_degc);
  e.noise_density = density;
  return e;
}

}  // namespace

ImuErrors draw_imu_errors(const ErrorSigmas& sigmas, std::uint64_t seed) {
  std::mt19937_64 engine(seed);
  ImuErrors e;
  e.accel = draw_triad(sigmas.accel, sigmas.accel_noise_density, engine);
  e.gyro = draw_triad(sigmas.gyro, sigmas.gyro_noise_density, engine);
  e.temperature = sigmas.temperature;
  return e;
}

std::array<ImuErrors, 2> draw_rig_errors(const ErrorSigmas& sigmas, std::uint64_t seed) {
  return {draw_imu_errors(sigmas, mix_seed(seed, 0)), draw_imu_errors(sigmas, mix_seed(seed, 1))};
}

ImuErrorModel::ImuErrorModel(const ImuErrors& errors, std::uint64_t noise_seed,
                             double accel_bandwidth_hz, double gyro_bandwidth_hz)
    : errors_(errors),
      accel_gain_(errors.accel.gain()),
      gyro_gain_(errors.gyro.gain()),
      seed_(noise_seed),
      accel_sigma_(noise_sigma(errors.accel.noise_density, accel_bandwidth_hz)),
      gyro_sigma_(noise_sigma(errors.gyro.noise_density, gyro_bandwidth_hz)) {
  detail::require(accel_gain_.allFinite() && errors.accel.bias.allFinite() &&
                      errors.accel.bias_per_degc.allFinite(),
                  "ImuErrorModel", "accel errors finite", 0.0,
                  "give finite scale, misalignment and bias");
  detail::require(gyro_gain_.allFinite() && errors.gyro.bias.allFinite() &&
                      errors.gyro.bias_per_degc.allFinite(),
                  "ImuErrorModel", "gyro errors finite", 0.0,
                  "give finite scale, misalignment and bias");
}

Vec3 ImuErrorModel::accel_mean(const Vec3& specific_force, double t) const {
  const double dt = errors_.temperature.at(t) - errors_.temperature.reference_c;
  return accel_gain_ * specific_force + errors_.accel.bias + errors_.accel.bias_per_degc * dt;
}

Vec3 ImuErrorModel::gyro_mean(const Vec3& rate, double t) const {
  const double dt = errors_.temperature.at(t) - errors_.temperature.reference_c;
  return gyro_gain_ * rate + errors_.gyro.bias + errors_.gyro.bias_per_degc * dt;
}

ImuSample ImuErrorModel::output(const Vec3& specific_force, const Vec3& rate, double t,
                                std::uint64_t noise_index) const {
  ImuSample s;
  s.accel_mps2 = accel_mean(specific_force, t);
  s.gyro_radps = gyro_mean(rate, t);
  s.temperature_c = errors_.temperature.at(t);
  if (accel_sigma_ > 0.0 || gyro_sigma_ > 0.0) {
    const std::array<double, 6> n = standard_normals(seed_, noise_index);
    s.accel_mps2 += accel_sigma_ * Vec3(n[0], n[1], n[2]);
    s.gyro_radps += gyro_sigma_ * Vec3(n[3], n[4], n[5]);
  }
  return s;
}

}  // namespace omega::sim
