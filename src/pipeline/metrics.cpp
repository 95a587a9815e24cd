#include "omega/metrics.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

namespace omega::metrics {
namespace {

double rms(double sum_sq, long n) {
  return n > 0 ? std::sqrt(sum_sq / static_cast<double>(n))
               : std::numeric_limits<double>::quiet_NaN();
}

bool usable(double estimate, double reference) {
  return std::isfinite(estimate) && std::isfinite(reference);
}

}  // namespace

std::size_t half_window(double rate_hz, double window_s) {
  return static_cast<std::size_t>(std::llround(window_s * rate_hz));
}

Extrema find_extrema(std::span<const double> ref, std::size_t half) {
  Extrema out;
  std::vector<std::size_t> crossings;
  for (std::size_t k = 1; k < ref.size(); ++k) {
    if (!std::isfinite(ref[k - 1]) || !std::isfinite(ref[k])) continue;
    if ((ref[k - 1] < 0.0) != (ref[k] < 0.0)) {
      crossings.push_back(std::abs(ref[k - 1]) < std::abs(ref[k]) ? k - 1 : k);
    }
  }
  const auto inside = [&](std::size_t k) { return k >= half && k + half < ref.size(); };
  for (const std::size_t c : crossings) {
    if (inside(c)) out.minima.push_back(c);
  }
  std::size_t begin = 0;
  for (const std::size_t c : crossings) {
    std::size_t best = begin;
    for (std::size_t k = begin; k < c; ++k) {
      if (std::isfinite(ref[k]) && !(std::abs(ref[k]) <= std::abs(ref[best]))) best = k;
    }
    if (begin < c && inside(best)) out.maxima.push_back(best);
    begin = c;
  }
  return out;
}

ErrorSums& ErrorSums::operator+=(const ErrorSums& o) {
  min_sq += o.min_sq;
  min_n += o.min_n;
  max_sq += o.max_sq;
  max_n += o.max_n;
  run_sq += o.run_sq;
  run_n += o.run_n;
  sign_errors += o.sign_errors;
  within_2sigma += o.within_2sigma;
  skipped += o.skipped;
  return *this;
}

double ErrorSums::min_rms() const {
  return rms(min_sq, min_n);
}
double ErrorSums::max_rms() const {
  return rms(max_sq, max_n);
}
double ErrorSums::run_rms() const {
  return rms(run_sq, run_n);
}
double ErrorSums::coverage() const {
  return run_n > 0 ? static_cast<double>(within_2sigma) / static_cast<double>(run_n)
                   : std::numeric_limits<double>::quiet_NaN();
}

ErrorSums accumulate_errors(std::span<const double> w, std::span<const double> sigma,
                            std::span<const double> ref, const Extrema& extrema, std::size_t half) {
  if (w.size() != ref.size() || sigma.size() != ref.size()) {
    throw std::invalid_argument(
        "accumulate_errors: estimate, sigma and reference differ in length");
  }
  ErrorSums a;
  const auto window = [&](std::size_t centre, double& sum_sq, long& n) {
    for (std::size_t k = centre - half; k <= centre + half; ++k) {
      if (!usable(w[k], ref[k])) continue;
      const double err = w[k] - ref[k];
      sum_sq += err * err;
      ++n;
    }
  };
  for (const std::size_t m : extrema.minima) window(m, a.min_sq, a.min_n);
  for (const std::size_t m : extrema.maxima) window(m, a.max_sq, a.max_n);
  for (std::size_t k = 0; k < w.size(); ++k) {
    if (!usable(w[k], ref[k])) {
      ++a.skipped;
      continue;
    }
    const double err = w[k] - ref[k];
    a.run_sq += err * err;
    ++a.run_n;
    const double s = sigma[k];
    if (std::abs(err) <= 2.0 * s) ++a.within_2sigma;
    if (std::abs(w[k]) > 3.0 * s && w[k] * ref[k] < 0.0) ++a.sign_errors;
  }
  return a;
}

}  // namespace omega::metrics
