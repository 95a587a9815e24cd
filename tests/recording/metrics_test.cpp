// The Table 1 metrics (omega/metrics.hpp, used by replay and the accuracy
// bench) on a synthetic signal whose extrema and errors are known in closed form.
#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "omega/metrics.hpp"
#include "omega/types.hpp"
#include "recording/replay.hpp"

namespace omega::metrics {
namespace {

constexpr double kRate = 1000.0;
constexpr double kAmplitude = 2.0;  // rad/s
constexpr double kFrequency = 1.0;  // Hz
constexpr double kPhase = 0.3;      // rad: crossings fall between samples
constexpr double kMinError = 0.1;   // rad/s at |ref| = 0, falling to 0 at the peaks
constexpr double kSigma = 0.001;

double reference_at(std::size_t k) {
  return kAmplitude * std::sin(2.0 * kPi * kFrequency * static_cast<double>(k) / kRate + kPhase);
}
double error_at(std::size_t k) {
  return kMinError * (1.0 - std::abs(reference_at(k)) / kAmplitude);
}

struct Synthetic {
  std::vector<double> reference, estimate, sigma;
};

Synthetic make(std::size_t n) {
  Synthetic s;
  for (std::size_t k = 0; k < n; ++k) {
    s.reference.push_back(reference_at(k));
    s.estimate.push_back(reference_at(k) + error_at(k));
    s.sigma.push_back(kSigma);
  }
  return s;
}

/// The nearest sample to t.
std::size_t sample_at(double t) {
  return static_cast<std::size_t>(std::llround(t * kRate));
}

double window_rms(const std::vector<std::size_t>& centres, std::size_t half) {
  double sum = 0.0;
  long n = 0;
  for (const std::size_t c : centres) {
    for (std::size_t k = c - half; k <= c + half; ++k) {
      sum += error_at(k) * error_at(k);
      ++n;
    }
  }
  return std::sqrt(sum / static_cast<double>(n));
}

TEST(Metrics, ExtremaOfASineAreWhereTheAlgebraPutsThem) {
  const Synthetic s = make(2000);  // 2 s
  const std::size_t half = half_window(kRate);
  EXPECT_EQ(half, 25u);
  const Extrema e = find_extrema(s.reference, half);
  // sin(2 pi t + 0.3) = 0 at t = (j pi - 0.3) / (2 pi): 0.452, 0.952, 1.452, 1.952 s.
  std::vector<std::size_t> minima;
  for (int j = 1; j <= 4; ++j) minima.push_back(sample_at((j * kPi - kPhase) / (2.0 * kPi)));
  EXPECT_EQ(e.minima, minima);
  // |sin| = 1 at t = ((j + 1/2) pi - 0.3) / (2 pi): 0.202, 0.702, 1.202, 1.702 s (the
  // last span, after 1.952 s, ends with the data and has no peak).
  std::vector<std::size_t> maxima;
  for (int j = 0; j <= 3; ++j)
    maxima.push_back(sample_at(((j + 0.5) * kPi - kPhase) / (2.0 * kPi)));
  EXPECT_EQ(e.maxima, maxima);
}

TEST(Metrics, ErrorsAtMinimumAndMaximumRateRunRmsAndSignErrors) {
  const Synthetic s = make(2000);
  const std::size_t half = half_window(kRate);
  const Extrema e = find_extrema(s.reference, half);
  const ErrorSums m = accumulate_errors(s.estimate, s.sigma, s.reference, e, half);

  // Near a crossing |ref| ~ 2 * 2 pi * |t - tc|: over +-25 ms it averages about 0.16 rad/s,
  // so the error is about 0.1 * (1 - 0.08): just over 0.09 rad/s.
  EXPECT_NEAR(m.min_rms(), window_rms(e.minima, half), 1e-15);
  EXPECT_GT(m.min_rms(), 0.09);
  EXPECT_LT(m.min_rms(), 0.1);
  // Near a peak |ref| = 2 cos(2 pi (t - tp)) >= 2 cos(0.157) = 1.975: error under 1.3e-3.
  EXPECT_NEAR(m.max_rms(), window_rms(e.maxima, half), 1e-15);
  EXPECT_LT(m.max_rms(), 1.3e-3);
  EXPECT_GT(m.max_rms(), 1e-4);
  // Over whole periods the mean of (1 - |sin|)^2 is 3/2 - 4/pi.
  EXPECT_NEAR(m.run_rms(), kMinError * std::sqrt(1.5 - 4.0 / kPi), 1e-4);
  EXPECT_EQ(m.run_n, 2000);
  EXPECT_EQ(m.min_n, 4 * 51);
  EXPECT_EQ(m.max_n, 4 * 51);

  // Sign errors: the reference is negative and the estimate above 3 sigma:
  // -ref < 0.1 (1 - |ref|/2) - 0.003, i.e. |ref| < 0.097 / 1.05, on the negative side of
  // each of the four crossings. The slope is 4 pi rad/s^2 there, so each lasts
  // 0.0924 / (4 pi) = 7.35 ms: 7 or 8 samples.
  EXPECT_GE(m.sign_errors, 28);
  EXPECT_LE(m.sign_errors, 32);
  long expected_signs = 0;
  long expected_within = 0;
  for (std::size_t k = 0; k < 2000; ++k) {
    const double w = s.estimate[k];
    if (std::abs(w) > 3.0 * kSigma && w * s.reference[k] < 0.0) ++expected_signs;
    if (error_at(k) <= 2.0 * kSigma) ++expected_within;
  }
  EXPECT_EQ(m.sign_errors, expected_signs);
  EXPECT_NEAR(m.coverage(), static_cast<double>(expected_within) / 2000.0, 1e-15);
}

TEST(Metrics, SamplesWithoutAnEstimateAreLeftOutAndCounted) {
  Synthetic s = make(2000);
  const std::size_t half = half_window(kRate);
  const Extrema e = find_extrema(s.reference, half);
  const ErrorSums all = accumulate_errors(s.estimate, s.sigma, s.reference, e, half);
  for (std::size_t k = 0; k < 100; ++k) s.estimate[k] = std::nan("");
  const ErrorSums some = accumulate_errors(s.estimate, s.sigma, s.reference, e, half);
  EXPECT_EQ(some.run_n, 1900);
  EXPECT_EQ(some.skipped, 100);
  EXPECT_TRUE(std::isfinite(some.run_rms()));
  EXPECT_NE(some.run_rms(), all.run_rms());
  ErrorSums pooled = all;
  pooled += some;
  EXPECT_EQ(pooled.run_n, 3900);
  EXPECT_TRUE(std::isnan(ErrorSums{}.run_rms())) << "no sample: no number, not 0";
  EXPECT_THROW((void)accumulate_errors(s.estimate, std::vector<double>(5), s.reference, e, half),
               std::invalid_argument);
}

TEST(Metrics, ReplaySummaryIsTheSameMetricsForEachEstimator) {
  const Synthetic s = make(2000);
  const std::array<std::vector<double>, 3> omega = {s.estimate, s.reference, s.estimate};
  const std::array<std::vector<double>, 3> sigma = {s.sigma, s.sigma, s.sigma};
  const recording::ReplaySummary summary = recording::summarize(s.reference, omega, sigma, kRate);
  EXPECT_EQ(summary.turning_points, 4u);
  EXPECT_EQ(summary.peaks, 4u);
  const ErrorSums direct =
      accumulate_errors(s.estimate, s.sigma, s.reference, find_extrema(s.reference, 25), 25);
  EXPECT_EQ(summary.estimators[0].min_rms(), direct.min_rms());
  EXPECT_EQ(summary.estimators[1].run_rms(), 0.0);
  EXPECT_EQ(summary.estimators[2].sign_errors, direct.sign_errors);
}

}  // namespace
}  // namespace omega::metrics
