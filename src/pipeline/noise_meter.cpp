#include "omega/noise_meter.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace omega {
namespace {

/// Differences before the measured level is used: with six channels, the
/// mean |d2| is then within ~5 % (1 sigma).
constexpr double kMinSamples = 50.0;
/// sd of white noise per unit mean |d2|: sqrt(pi / 2) / sqrt(6).
const double kSigmaPerMeanAbs = std::sqrt(kPi / 2.0) / std::sqrt(6.0);

std::string describe_bad_settings(double sigma, double rate, double window) {
  return "noise meter: model sigma " + std::to_string(sigma) + " m/s^2, sample rate " +
         std::to_string(rate) + " Hz and window " + std::to_string(window) +
         " s must all be positive: give the accelerometer noise density and the pair rate "
         "of the configuration";
}

}  // namespace

NoiseMeter::NoiseMeter(double model_sigma_mps2, double sample_rate_hz, double window_s)
    : model_sigma_(model_sigma_mps2), window_samples_(window_s * sample_rate_hz) {
  if (!(model_sigma_mps2 > 0.0) || !(sample_rate_hz > 0.0) || !(window_s > 0.0)) {
    throw std::invalid_argument(describe_bad_settings(model_sigma_mps2, sample_rate_hz, window_s));
  }
}

void NoiseMeter::reset() noexcept {
  history_ = 0;
  mean_abs_ = 0.0;
  samples_ = 0.0;
}

void NoiseMeter::add(const std::array<Vec3, 2>& accel_mps2) noexcept {
  if (history_ >= 2) {
    double sum = 0.0;
    for (std::size_t i = 0; i < 2; ++i) {
      sum += (accel_mps2[i] - 2.0 * previous_[i] + before_previous_[i]).cwiseAbs().sum();
    }
    samples_ = std::min(samples_ + 1.0, window_samples_);
    mean_abs_ += (sum / 6.0 - mean_abs_) / samples_;
  }
  before_previous_ = previous_;
  previous_ = accel_mps2;
  history_ = std::min(history_ + 1, 2);
}

double NoiseMeter::measured_sigma_mps2() const noexcept {
  return mean_abs_ * kSigmaPerMeanAbs;
}

double NoiseMeter::scale() const noexcept {
  if (samples_ < kMinSamples) return 1.0;
  return measured_sigma_mps2() / model_sigma_;
}

}  // namespace omega
