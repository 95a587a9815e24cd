// Measures an accelerometer pair's white noise from the data, so that a board
// noisier than its datasheet (on a vibrating structure, with a poor supply)
// widens the estimators' noise instead of making them overconfident.
//
// The statistic is the second difference d2 = a[k] - 2 a[k-1] + a[k-2] of
// the unfiltered readings: it removes a constant and a ramp, and the motion
// this instrument measures (below a few Hz) leaves a[k]'' dt^2 in it, tiny at
// any useful sample rate; white noise of per-sample sigma s gives
// var(d2) = 6 s^2. The scale is the mean |d2| (Gaussian: E|x| = sqrt(2/pi)
// sd), pooled over the six channels of both sensors, over a running window
// of window_s. Fast vibration inflates it, as it should: it is noise to a
// rate estimate. A chip whose own low-pass correlates its samples shows less
// than its per-sample sigma; the estimators then keep the datasheet figure
// (they use max(1, scale())).
#pragma once

#include <array>

#include "omega/types.hpp"

namespace omega {

class NoiseMeter {
 public:
  /// model_sigma_mps2: the per-sample sigma the estimators assume (> 0).
  NoiseMeter(double model_sigma_mps2, double sample_rate_hz, double window_s = 5.0);
  /// One pair of unfiltered readings at consecutive ticks.
  void add(const std::array<Vec3, 2>& accel_mps2) noexcept;
  /// The readings are not consecutive (a gap, a restart, saturation): the
  /// difference history starts again; the measured level is kept.
  void break_sequence() noexcept { history_ = 0; }
  /// Forgets everything, as at start.
  void reset() noexcept;
  /// Measured per-sample sigma over the model's; 1 until enough samples.
  [[nodiscard]] double scale() const noexcept;
  [[nodiscard]] double measured_sigma_mps2() const noexcept;

 private:
  double model_sigma_;
  double window_samples_;
  std::array<Vec3, 2> previous_{};
  std::array<Vec3, 2> before_previous_{};
  int history_ = 0;
  double mean_abs_ = 0.0;  ///< running mean of |d2| per channel
  double samples_ = 0.0;   ///< differences seen, capped at window_samples_
};

}  // namespace omega
