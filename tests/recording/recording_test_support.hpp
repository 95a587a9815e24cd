// Shared by the recording tests: temporary files and exact comparisons.
#pragma once

#include <gtest/gtest.h>
#include <unistd.h>

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "omega/estimate.hpp"
#include "omega/types.hpp"

namespace omega::testing {

/// A file name in a fresh temporary directory, removed at the end.
class TempFile {
 public:
  explicit TempFile(const std::string& name) {
    std::string pattern =
        (std::filesystem::temp_directory_path() / "omega-recording-XXXXXX").string();
    if (mkdtemp(pattern.data()) == nullptr) throw std::runtime_error("mkdtemp failed");
    dir_ = pattern;
    path_ = (dir_ / name).string();
  }
  ~TempFile() {
    std::error_code ignored;
    std::filesystem::remove_all(dir_, ignored);
  }
  TempFile(const TempFile&) = delete;
  TempFile& operator=(const TempFile&) = delete;
  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] std::string sibling(const std::string& name) const {
    return (dir_ / name).string();
  }

 private:
  std::filesystem::path dir_;
  std::string path_;
};

/// Same bits (so NaN equals NaN, and 0 differs from -0).
inline bool same_bits(double a, double b) {
  return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b);
}

inline ::testing::AssertionResult same_vec(const Vec3& a, const Vec3& b) {
  for (int i = 0; i < 3; ++i) {
    if (!same_bits(a(i), b(i))) {
      return ::testing::AssertionFailure() << "component " << i << ": " << a(i) << " vs " << b(i);
    }
  }
  return ::testing::AssertionSuccess();
}

inline ::testing::AssertionResult same_estimate(const Estimate& a, const Estimate& b) {
  if (!same_bits(a.omega, b.omega) || !same_bits(a.sigma, b.sigma) ||
      !same_bits(a.alpha, b.alpha) || a.flags != b.flags || !same_vec(a.omega_perp, b.omega_perp) ||
      !same_vec(a.alpha_perp, b.alpha_perp)) {
    return ::testing::AssertionFailure()
           << "omega " << a.omega << " vs " << b.omega << ", sigma " << a.sigma << " vs " << b.sigma
           << ", alpha " << a.alpha << " vs " << b.alpha << ", flags " << a.flags << " vs "
           << b.flags;
  }
  return ::testing::AssertionSuccess();
}

/// Every field of two pairs, doubles by their bits.
inline ::testing::AssertionResult same_pair(const SamplePair& a, const SamplePair& b) {
  const auto differ = [&](const char* what) {
    return ::testing::AssertionFailure() << "seq " << a.seq << ": " << what << " differs";
  };
  if (a.seq != b.seq) return differ("seq");
  if (a.tick_ns != b.tick_ns) return differ("tick_ns");
  if (a.read_done_ns != b.read_done_ns) return differ("read_done_ns");
  if (a.fsync_tag != b.fsync_tag) return differ("fsync_tag");
  if (a.flags != b.flags) return differ("flags");
  for (std::size_t i = 0; i < 2; ++i) {
    if (a.raw[i].accel != b.raw[i].accel || a.raw[i].gyro != b.raw[i].gyro ||
        a.raw[i].temperature != b.raw[i].temperature) {
      return differ("a raw count");
    }
    const ImuSample& x = a.imu[i];
    const ImuSample& y = b.imu[i];
    if (!same_vec(x.accel_mps2, y.accel_mps2) || !same_vec(x.gyro_radps, y.gyro_radps) ||
        !same_bits(x.temperature_c, y.temperature_c) || x.accel_saturated != y.accel_saturated ||
        x.gyro_saturated != y.gyro_saturated) {
      return differ("an SI value");
    }
  }
  return ::testing::AssertionSuccess();
}

}  // namespace omega::testing
