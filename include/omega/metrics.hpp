// Accuracy metrics of a rate estimate against a reference, laid out like the
// article's Table 1 (docs/method.md section 5), shared by the accuracy bench
// and `omegactl replay`:
//   min rate: RMS error over +-window around each turning point, where the
//             reference's |omega| is at a local minimum (a zero crossing);
//   max rate: the same around each |omega| peak between two crossings;
//   run:      RMS error over every sample;
//   sign:     samples whose estimate claims a sign (|omega| > 3 sigma) while
//             the reference has the other sign.
// Samples whose estimate or reference is not finite (no estimate yet, a held
// pair) are left out of every sum and counted apart. Pure: no I/O.
#pragma once

#include <cstddef>
#include <span>
#include <vector>

namespace omega::metrics {

/// The article's window: +-25 ms around each extremum.
inline constexpr double kArticleWindowS = 0.025;

/// Samples each side of an extremum for a window of `window_s` at `rate_hz`.
[[nodiscard]] std::size_t half_window(double rate_hz, double window_s = kArticleWindowS);

/// Indices of the reference's |omega| minima (the sample nearer zero at each
/// sign change) and maxima (the largest |omega| between consecutive sign
/// changes, the first span from the start), keeping only those whose whole
/// +-half window lies inside the series. Non-finite samples never make a
/// crossing.
struct Extrema {
  std::vector<std::size_t> minima;
  std::vector<std::size_t> maxima;
};
[[nodiscard]] Extrema find_extrema(std::span<const double> reference, std::size_t half);

/// Squared-error sums of one estimate series; sums of several runs add.
struct ErrorSums {
  double min_sq = 0.0;  ///< (rad/s)^2
  long min_n = 0;
  double max_sq = 0.0;
  long max_n = 0;
  double run_sq = 0.0;
  long run_n = 0;
  long sign_errors = 0;
  long within_2sigma = 0;  ///< |error| <= 2 sigma, of run_n
  long skipped = 0;        ///< samples without a finite estimate or reference

  ErrorSums& operator+=(const ErrorSums& other);
  /// RMS in rad/s; NaN when there was no sample.
  [[nodiscard]] double min_rms() const;
  [[nodiscard]] double max_rms() const;
  [[nodiscard]] double run_rms() const;
  /// Fraction of run samples within 2 sigma; NaN without samples.
  [[nodiscard]] double coverage() const;
};

/// Errors of `estimate` (with its 1-sigma `sigma`, NaN or 0 when the
/// estimator gives none) against `reference`, all the same length (throws
/// std::invalid_argument otherwise), windows around `extrema`.
[[nodiscard]] ErrorSums accumulate_errors(std::span<const double> estimate,
                                          std::span<const double> sigma,
                                          std::span<const double> reference, const Extrema& extrema,
                                          std::size_t half);

}  // namespace omega::metrics
