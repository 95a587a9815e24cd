// Bessel low-pass design, following SciPy's chain step by step so that each
// coefficient can be compared with scipy.signal.bessel(..., norm='phase',
// output='sos'): analog prototype poles, pre-warped cut-off, low-pass scaling,
// bilinear transform, then SciPy's 'nearest' pairing into sections.
#include <algorithm>
#include <cmath>
#include <complex>
#include <cstddef>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <string>
#include <vector>

#include "omega/bessel.hpp"

namespace omega {
namespace {

using LongComplex = std::complex<long double>;

// A pole set as SciPy's zpk2sos sees it after splitting: one member of each
// conjugate pair (positive imaginary part) plus the real poles.
struct PoleSet {
  std::vector<std::complex<double>> complex_upper;
  std::vector<double> real;
};

std::string format_number(double value) {
  std::ostringstream out;
  out.precision(12);
  out << value;
  return out.str();
}

void validate_design(int order, double cutoff_hz, double sample_rate_hz) {
  if (order < kBesselMinOrder || order > kBesselMaxOrder) {
    throw std::invalid_argument(
        "Bessel filter order " + std::to_string(order) + " is out of range: choose an order from " +
        std::to_string(kBesselMinOrder) + " to " + std::to_string(kBesselMaxOrder));
  }
  if (!std::isfinite(sample_rate_hz) || sample_rate_hz <= 0.0) {
    throw std::invalid_argument("Bessel filter sample rate " + format_number(sample_rate_hz) +
                                " Hz is invalid: it must be a finite number greater than 0 Hz");
  }
  const double lowest_hz = kBesselMinCutoffRatio * sample_rate_hz;
  const double nyquist_hz = 0.5 * sample_rate_hz;
  if (!std::isfinite(cutoff_hz) || cutoff_hz < lowest_hz || cutoff_hz >= nyquist_hz) {
    throw std::invalid_argument(
        "Bessel filter cut-off " + format_number(cutoff_hz) +
        " Hz is out of range for a sample rate of " + format_number(sample_rate_hz) +
        " Hz: it must be finite, at least " + format_number(lowest_hz) + " Hz (" +
        format_number(kBesselMinCutoffRatio) + " x sample rate) and below " +
        format_number(nyquist_hz) +
        " Hz (half the sample rate); choose a cut-off in that range or change the sample rate");
  }
}

// Coefficients, lowest power first, of the reverse Bessel polynomial
// theta_n(s) = sum_k (2n-k)! / (2^(n-k) k! (n-k)!) s^k, whose roots are the
// poles of the delay-normalised Bessel filter. Exact in long double for n <= 8
// (the largest, the constant term of theta_8, is 2027025).
std::vector<long double> reverse_bessel_polynomial(int n) {
  auto factorial = [](int k) {
    long double f = 1.0L;
    for (int i = 2; i <= k; ++i) f *= static_cast<long double>(i);
    return f;
  };
  std::vector<long double> c(static_cast<std::size_t>(n) + 1);
  for (int k = 0; k <= n; ++k) {
    c[static_cast<std::size_t>(k)] =
        factorial(2 * n - k) / (std::ldexp(1.0L, n - k) * factorial(k) * factorial(n - k));
  }
  return c;
}

// Value and derivative of the polynomial at z (Horner).
void evaluate(const std::vector<long double>& c, LongComplex z, LongComplex& value,
              LongComplex& derivative) {
  value = c.back();
  derivative = 0.0L;
  for (std::size_t i = c.size() - 1; i-- > 0;) {
    derivative = derivative * z + value;
    value = value * z + c[i];
  }
}

// All roots of a polynomial by simultaneous Aberth-Ehrlich iteration, then
// Newton steps on each root to polish it to the precision of long double.
// Start points lie on a circle whose radius is the geometric mean of the root
// magnitudes, rotated off the real axis so that no start point is symmetric to
// another.
std::vector<LongComplex> polynomial_roots(const std::vector<long double>& c) {
  const int n = static_cast<int>(c.size()) - 1;
  const long double radius =
      std::pow(std::fabs(c.front() / c.back()), 1.0L / static_cast<long double>(n));
  std::vector<LongComplex> z(static_cast<std::size_t>(n));
  const long double two_pi = 2.0L * static_cast<long double>(kPi);
  for (int k = 0; k < n; ++k) {
    z[static_cast<std::size_t>(k)] = std::polar(radius, two_pi * k / n + 0.4L);
  }
  // Aberth converges cubically, so once steps are this small the next one is
  // at the level of rounding; Newton then polishes each root.
  constexpr long double kAberthTolerance = 1e-12L;
  constexpr int kMaxIterations = 200;
  bool converged = false;
  for (int iteration = 0; iteration < kMaxIterations && !converged; ++iteration) {
    converged = true;
    for (std::size_t k = 0; k < z.size(); ++k) {
      LongComplex value;
      LongComplex derivative;
      evaluate(c, z[k], value, derivative);
      if (value == 0.0L) continue;
      const LongComplex newton = value / derivative;
      LongComplex repulsion = 0.0L;
      for (std::size_t j = 0; j < z.size(); ++j) {
        if (j != k) repulsion += 1.0L / (z[k] - z[j]);
      }
      const LongComplex step = newton / (1.0L - newton * repulsion);
      z[k] -= step;
      if (std::abs(step) > kAberthTolerance * std::abs(z[k])) converged = false;
    }
  }
  if (!converged) {
    throw std::logic_error("Bessel design: root finding did not converge for order " +
                           std::to_string(n));
  }
  // Newton steps until the residual stops shrinking.
  for (LongComplex& root : z) {
    LongComplex value;
    LongComplex derivative;
    evaluate(c, root, value, derivative);
    for (int i = 0; i < 8 && value != 0.0L; ++i) {
      const LongComplex candidate = root - value / derivative;
      LongComplex candidate_value;
      LongComplex candidate_derivative;
      evaluate(c, candidate, candidate_value, candidate_derivative);
      if (std::abs(candidate_value) >= std::abs(value)) break;
      root = candidate;
      value = candidate_value;
      derivative = candidate_derivative;
    }
  }
  return z;
}

// Poles of SciPy's besselap(order, norm='phase'): roots of theta_n scaled by
// theta_n(0)^(-1/n), so that the phase is -n*45 degrees at 1 rad/s. Conjugate
// partners are averaged so that the pairs are exactly symmetric.
PoleSet analog_prototype_poles(int order) {
  const std::vector<long double> c = reverse_bessel_polynomial(order);
  std::vector<LongComplex> roots = polynomial_roots(c);
  const long double scale = std::pow(c.front(), -1.0L / static_cast<long double>(order));

  PoleSet poles;
  if (order % 2 == 1) {
    auto most_real = std::min_element(roots.begin(), roots.end(), [](auto a, auto b) {
      return std::fabs(a.imag()) < std::fabs(b.imag());
    });
    poles.real.push_back(static_cast<double>(most_real->real() * scale));
    roots.erase(most_real);
  }
  std::vector<LongComplex> upper;
  std::vector<LongComplex> lower;
  for (const LongComplex& r : roots) (r.imag() > 0.0L ? upper : lower).push_back(r);
  if (upper.size() != lower.size()) {
    throw std::logic_error("Bessel design: roots of order " + std::to_string(order) +
                           " are not in conjugate pairs");
  }
  for (const LongComplex& u : upper) {
    auto partner = std::min_element(lower.begin(), lower.end(), [&u](auto a, auto b) {
      return std::abs(a - std::conj(u)) < std::abs(b - std::conj(u));
    });
    const LongComplex symmetric = 0.5L * (u + std::conj(*partner)) * scale;
    lower.erase(partner);
    poles.complex_upper.emplace_back(static_cast<double>(symmetric.real()),
                                     static_cast<double>(symmetric.imag()));
  }
  return poles;
}

// SciPy works on the frequency normalised to Nyquist (fs = 2), so the same
// normalisation is used here to round alike.
constexpr double kNormalisedRate = 2.0;

std::complex<double> bilinear(std::complex<double> s) {
  const double two_fs = 2.0 * kNormalisedRate;
  return (two_fs + s) / (two_fs - s);
}

// Index of the pole closest to the unit circle (first one on a tie, like
// numpy.argmin): SciPy builds sections from the last one backwards, so these
// end up last in the cascade.
template <class Value>
std::size_t index_closest_to_unit_circle(const std::vector<Value>& values) {
  std::size_t best = 0;
  for (std::size_t i = 1; i < values.size(); ++i) {
    if (std::fabs(1.0 - std::abs(values[i])) < std::fabs(1.0 - std::abs(values[best]))) best = i;
  }
  return best;
}

double take_nearest_zero(std::vector<double>& zeros, std::complex<double> pole) {
  std::size_t best = 0;
  for (std::size_t i = 1; i < zeros.size(); ++i) {
    if (std::abs(zeros[i] - pole) < std::abs(zeros[best] - pole)) best = i;
  }
  const double zero = zeros[best];
  zeros.erase(zeros.begin() + static_cast<std::ptrdiff_t>(best));
  return zero;
}

}  // namespace

BesselCoefficients design_bessel_lowpass(int order, double cutoff_hz, double sample_rate_hz) {
  validate_design(order, cutoff_hz, sample_rate_hz);

  // Pre-warp the cut-off so that the bilinear transform maps it exactly.
  const double normalised_cutoff = 2.0 * cutoff_hz / sample_rate_hz;
  const double warped = 2.0 * kNormalisedRate * std::tan(kPi * normalised_cutoff / kNormalisedRate);

  // Analog low-pass at the warped cut-off, then its bilinear transform. All N
  // zeros of the digital filter sit at z = -1; the gain keeps DC gain at 1.
  const PoleSet analog = analog_prototype_poles(order);
  double gain = std::pow(warped, order);
  const double two_fs = 2.0 * kNormalisedRate;
  std::vector<std::complex<double>> complex_poles;
  std::vector<double> real_poles;
  for (const std::complex<double>& p : analog.complex_upper) {
    const std::complex<double> s = warped * p;
    gain /= std::norm(two_fs - s);
    complex_poles.push_back(bilinear(s));
  }
  for (const double p : analog.real) {
    const double s = warped * p;
    gain /= two_fs - s;
    real_poles.push_back(bilinear(s).real());
  }
  std::vector<double> zeros(static_cast<std::size_t>(order), -1.0);

  // SciPy pads an odd-order filter with a pole and a zero at the origin, so
  // that every section is second order. With an even number of real poles and
  // only real zeros, its 'nearest' pairing reduces to: take the pole closest to
  // the unit circle with its partner (the conjugate, or for a real pole the
  // remaining real pole closest to the circle), then the zero nearest to it and
  // the next nearest zero.
  if (order % 2 == 1) {
    real_poles.push_back(0.0);
    zeros.push_back(0.0);
  }
  std::sort(real_poles.begin(), real_poles.end());
  std::sort(zeros.begin(), zeros.end());
  std::sort(complex_poles.begin(), complex_poles.end(), [](auto a, auto b) {
    return a.real() != b.real() ? a.real() < b.real() : std::fabs(a.imag()) < std::fabs(b.imag());
  });

  BesselCoefficients out;
  out.order = order;
  out.cutoff_hz = cutoff_hz;
  out.sample_rate_hz = sample_rate_hz;
  out.num_sections = (order + 1) / 2;
  for (int si = out.num_sections - 1; si >= 0; --si) {
    // The candidates for the next pole, in SciPy's order: complex, then real.
    std::vector<std::complex<double>> candidates(complex_poles);
    candidates.insert(candidates.end(), real_poles.begin(), real_poles.end());
    const std::size_t worst = index_closest_to_unit_circle(candidates);

    std::complex<double> p1;
    double pole_sum = 0.0;
    double pole_product = 0.0;
    if (worst < complex_poles.size()) {
      p1 = complex_poles[worst];
      complex_poles.erase(complex_poles.begin() + static_cast<std::ptrdiff_t>(worst));
      pole_sum = 2.0 * p1.real();
      pole_product = p1.real() * p1.real() + p1.imag() * p1.imag();
    } else {
      const std::size_t first = worst - complex_poles.size();
      const double r1 = real_poles[first];
      real_poles.erase(real_poles.begin() + static_cast<std::ptrdiff_t>(first));
      const std::size_t second = index_closest_to_unit_circle(real_poles);
      const double r2 = real_poles[second];
      real_poles.erase(real_poles.begin() + static_cast<std::ptrdiff_t>(second));
      p1 = r1;
      pole_sum = r1 + r2;
      pole_product = r1 * r2;
    }
    const double z1 = take_nearest_zero(zeros, p1);
    const double z2 = take_nearest_zero(zeros, p1);

    Biquad& section = out.sections[static_cast<std::size_t>(si)];
    section.b0 = 1.0;
    section.b1 = -(z1 + z2);
    section.b2 = z1 * z2;
    section.a1 = -pole_sum;
    section.a2 = pole_product;
  }

  Biquad& first = out.sections[0];
  first.b0 *= gain;
  first.b1 *= gain;
  first.b2 *= gain;
  return out;
}

double bessel_group_delay_s(const BesselCoefficients& coefficients) {
  // At f -> 0 the group delay of sum_k c_k z^-k is sum_k k c_k / sum_k c_k
  // samples; a section contributes its numerator's minus its denominator's.
  double samples = 0.0;
  for (int i = 0; i < coefficients.num_sections; ++i) {
    const Biquad& q = coefficients.sections[static_cast<std::size_t>(i)];
    samples += (q.b1 + 2.0 * q.b2) / (q.b0 + q.b1 + q.b2);
    samples -= (q.a1 + 2.0 * q.a2) / (1.0 + q.a1 + q.a2);
  }
  return samples / coefficients.sample_rate_hz;
}

std::complex<double> bessel_frequency_response(const BesselCoefficients& coefficients,
                                               double freq_hz) {
  const std::complex<double> z1 =
      std::polar(1.0, -2.0 * kPi * freq_hz / coefficients.sample_rate_hz);
  const std::complex<double> z2 = z1 * z1;
  std::complex<double> h = 1.0;
  for (int i = 0; i < coefficients.num_sections; ++i) {
    const Biquad& q = coefficients.sections[static_cast<std::size_t>(i)];
    h *= (q.b0 + q.b1 * z1 + q.b2 * z2) / (1.0 + q.a1 * z1 + q.a2 * z2);
  }
  return h;
}

}  // namespace omega
