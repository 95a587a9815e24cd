#include "stillness_detector.hpp"

#include <algorithm>
#include <cmath>

namespace omega::fused_detail {

StillnessDetector::StillnessDetector(int block_samples, int blocks_for_rest, double sample_rate_hz)
    : block_samples_(std::max(2, block_samples)),
      blocks_for_rest_(blocks_for_rest),
      sample_rate_hz_(sample_rate_hz) {}

void StillnessDetector::reset() noexcept {
  *this = StillnessDetector(block_samples_, blocks_for_rest_, sample_rate_hz_);
}

bool StillnessDetector::add(const Vec3& y, const Row& u, const Vec3& accel1) noexcept {
  if (count_ == 0) {
    y_min_ = y_max_ = y;
    a_min_ = a_max_ = accel1;
    y_sum_.setZero();
    u_sum_.setZero();
  }
  y_min_ = y_min_.cwiseMin(y);
  y_max_ = y_max_.cwiseMax(y);
  a_min_ = a_min_.cwiseMin(accel1);
  a_max_ = a_max_.cwiseMax(accel1);
  y_sum_ += y;
  u_sum_ += u;
  return ++count_ >= block_samples_;
}

Verdict StillnessDetector::judge(const StillnessNoise& noise) noexcept {
  const double block_s = count_ / sample_rate_hz_;
  const Vec3 y_mean = y_sum_ / count_;
  const Row u_mean = u_sum_ / count_;
  count_ = 0;
  const double sy_mean = std::sqrt(noise.y_psd / block_s);
  const double sa_mean = std::sqrt(noise.accel_psd / block_s);
  const double s_alpha = std::sqrt(noise.systematic_variance + sy_mean * sy_mean);
  const bool block_still = (y_max_ - y_min_).maxCoeff() < kStillRange * noise.y_sigma &&
                           (a_max_ - a_min_).maxCoeff() < kStillRange * noise.accel_sigma &&
                           std::abs(y_mean(1)) < kStillShift * s_alpha &&
                           std::abs(y_mean(2)) < kStillShift * s_alpha &&
                           -y_mean(0) < noise.rest_rate * noise.rest_rate;
  if (!block_still) {
    blocks_ = 0;
    return Verdict::kMoving;
  }
  const double shift = kStillShift * std::sqrt(2.0);  // difference of two means
  const bool agrees = blocks_ > 0 &&
                      (y_mean - reference_y_).cwiseAbs().maxCoeff() < shift * sy_mean &&
                      ((u_mean - reference_u_).head<3>() * kStandardGravity).cwiseAbs().maxCoeff() <
                          shift * sa_mean;
  if (!agrees) {
    // A still block that differs from the run before it: the body moved
    // between them. It starts a new run.
    const bool moved = blocks_ > 0;
    blocks_ = 1;
    reference_y_ = y_mean;
    reference_u_ = u_mean;
    if (moved) return Verdict::kMoving;
    return blocks_for_rest_ <= 1 ? Verdict::kRest : Verdict::kStill;
  }
  ++blocks_;
  return blocks_ >= blocks_for_rest_ ? Verdict::kRest : Verdict::kStill;
}

}  // namespace omega::fused_detail
