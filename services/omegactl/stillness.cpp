// Whether a pose was held still, and its means.
#include <fmt/format.h>

#include <array>
#include <cmath>
#include <string>

#include "omega/units.hpp"
#include "omegactl/calibrate.hpp"
#include "omegactl/calibrate_detail.hpp"

namespace omega::ctl {

Stillness judge_stillness(const PoseSamples& samples) {
  Stillness out;
  std::string moving;
  static constexpr std::array<char, 3> kAxis{'x', 'y', 'z'};
  for (std::size_t s = 0; s < 2; ++s) {
    const std::vector<Vec3>& accel = samples.accel[s];
    const std::vector<Vec3>& gyro = samples.gyro[s];
    if (accel.size() < 2 || gyro.size() != accel.size()) {
      out.reason = fmt::format("too few samples from sensor {} ({})", s + 1, accel.size());
      return out;
    }
    const auto n = static_cast<double>(accel.size());
    Vec3 mean_a = Vec3::Zero();
    Vec3 mean_g = Vec3::Zero();
    Vec3 first_half = Vec3::Zero();
    const std::size_t half = accel.size() / 2;
    for (std::size_t i = 0; i < accel.size(); ++i) {
      mean_a += accel[i];
      mean_g += gyro[i];
      if (i < half) first_half += accel[i];
    }
    mean_a /= n;
    mean_g /= n;
    first_half /= static_cast<double>(half);
    const Vec3 second_half = (mean_a * n - first_half * static_cast<double>(half)) /
                             static_cast<double>(accel.size() - half);
    Vec3 var_a = Vec3::Zero();
    Vec3 var_g = Vec3::Zero();
    for (std::size_t i = 0; i < accel.size(); ++i) {
      var_a += (accel[i] - mean_a).cwiseAbs2();
      var_g += (gyro[i] - mean_g).cwiseAbs2();
    }
    const Vec3 std_a = (var_a / (n - 1.0)).cwiseSqrt() / kG;
    const Vec3 std_g = (var_g / (n - 1.0)).cwiseSqrt() * kRadToDeg;
    const Vec3 drift = (second_half - first_half).cwiseAbs() / kG;
    for (int a = 0; a < 3; ++a) {
      out.accel_std_g = std::max(out.accel_std_g, std_a(a));
      out.gyro_std_degps = std::max(out.gyro_std_degps, std_g(a));
      out.accel_drift_g = std::max(out.accel_drift_g, drift(a));
      if (!moving.empty()) continue;
      const char axis = kAxis[static_cast<std::size_t>(a)];
      if (std_g(a) > kStillGyroStdDegps) {
        moving = fmt::format("sensor {} gyro {} scatters by {:.2f} deg/s (limit {:.2f})", s + 1,
                             axis, std_g(a), kStillGyroStdDegps);
      } else if (std_a(a) > kStillAccelStdG) {
        moving = fmt::format("sensor {} accelerometer {} scatters by {:.1f} mg (limit {:.0f})",
                             s + 1, axis, std_a(a) * 1e3, kStillAccelStdG * 1e3);
      } else if (drift(a) > kStillDriftG) {
        moving = fmt::format(
            "sensor {} accelerometer {} drifted by {:.1f} mg during the pose "
            "(limit {:.0f}): the body was tilting",
            s + 1, axis, drift(a) * 1e3, kStillDriftG * 1e3);
      }
    }
  }
  // A faulted pair carries no estimate and is left out of the averages; a
  // few are harmless to a still pose, many mean the rig is not healthy.
  if (samples.faults * 10 > samples.accel[0].size()) {
    out.reason = fmt::format(
        "{} pairs were faulted (failed reads or misaligned strobes) against {} good ones; check "
        "the wiring and omegactl status",
        samples.faults, samples.accel[0].size());
    return out;
  }
  out.accel_mean_noise_g =
      out.accel_std_g / std::sqrt(static_cast<double>(samples.accel[0].size()));
  out.still = moving.empty();
  out.reason = out.still ? "still" : "the body moved: " + moving;
  return out;
}

PoseMeans average_pose(const PoseSamples& samples) {
  PoseMeans means;
  for (std::size_t s = 0; s < 2; ++s) {
    for (const Vec3& v : samples.accel[s]) means.accel[s] += v;
    for (const Vec3& v : samples.gyro[s]) means.gyro[s] += v;
    if (!samples.accel[s].empty()) means.accel[s] /= static_cast<double>(samples.accel[s].size());
    if (!samples.gyro[s].empty()) means.gyro[s] /= static_cast<double>(samples.gyro[s].size());
  }
  return means;
}

}  // namespace omega::ctl
