// Bessel low-pass filter, designed at run time and run as cascaded biquads.
//
// Both sensors go through the same filter so that both get the same phase lag
// (spec/method.md section 1: the article used a 10 Hz Bessel low-pass). The
// design reproduces scipy.signal.bessel(N, fc, btype='low', norm='phase',
// output='sos', fs=fs): the same poles, the same pole/zero pairing into
// sections, the same section order and the overall gain in the first section,
// so coefficients can be checked against SciPy one by one.
//
// The Bessel filter is chosen for its nearly constant group delay in the pass
// band: the filtered signal is the input delayed by bessel_group_delay_s(),
// with little shape distortion, which estimators can compensate for.
#pragma once

#include <array>
#include <complex>

#include "omega/types.hpp"

namespace omega {

inline constexpr int kBesselMinOrder = 1;
inline constexpr int kBesselMaxOrder = 8;
inline constexpr int kBesselMaxSections = (kBesselMaxOrder + 1) / 2;

/// Lowest accepted cut-off as a fraction of the sample rate. Below it the poles
/// crowd z = 1 so closely that the rounding of the biquad coefficients in double
/// makes the DC gain err by up to about 5e-8 (the error grows as
/// (fs / fc)^2: about 1e-13 at fc = fs / 100).
inline constexpr double kBesselMinCutoffRatio = 1e-5;

/// One second-order section in SciPy's sos layout [b0 b1 b2 1 a1 a2]:
/// H(z) = (b0 + b1 z^-1 + b2 z^-2) / (1 + a1 z^-1 + a2 z^-2).
struct Biquad {
  double b0 = 1.0;
  double b1 = 0.0;
  double b2 = 0.0;
  double a1 = 0.0;
  double a2 = 0.0;
};

/// The designed filter: (order + 1) / 2 sections, applied in index order.
struct BesselCoefficients {
  int order = 0;
  double cutoff_hz = 0.0;
  double sample_rate_hz = 0.0;
  int num_sections = 0;
  std::array<Biquad, kBesselMaxSections> sections{};
};

/// Designs the low-pass. The cut-off is SciPy's norm='phase' critical
/// frequency: the magnitude asymptote at high frequency is that of a
/// Butterworth filter with this cut-off, so |H| at the cut-off falls with the
/// order (0.707 for order 1, 0.577 for 2, 0.235 for 8).
/// Throws std::invalid_argument, naming the value and the accepted range, unless
/// kBesselMinOrder <= order <= kBesselMaxOrder, sample_rate_hz is finite and
/// > 0, and cutoff_hz is finite with
/// kBesselMinCutoffRatio * sample_rate_hz <= cutoff_hz < sample_rate_hz / 2.
BesselCoefficients design_bessel_lowpass(int order, double cutoff_hz, double sample_rate_hz);

/// Group delay of the cascade at low frequency (the limit f -> 0), in seconds.
/// For this design it is (2N)!/(2^N N!)^(1/N) / (2 fs tan(pi fc / fs)), about
/// 0.0154 s for order 1 and 0.0945 s for order 8 at 10 Hz / 100 Hz.
double bessel_group_delay_s(const BesselCoefficients& coefficients);

/// Complex frequency response of the cascade at freq_hz.
std::complex<double> bessel_frequency_response(const BesselCoefficients& coefficients,
                                               double freq_hz);

/// The run-time filter on one signal (double) or on the three axes of one
/// sensor's accelerometer or gyro (Vec3); each axis is filtered independently
/// with exactly the arithmetic of the scalar filter, so equal inputs give
/// bit-identical outputs in every instance and channel.
///
/// Sections run in transposed direct form II, the form of scipy.signal.sosfilt.
/// All state lives in the object: nothing allocates after construction and
/// filter() never throws. A non-finite input makes the state non-finite until
/// the next reset; callers must not feed samples flagged as invalid.
template <class Sample>
class BasicBesselFilter {
 public:
  explicit BasicBesselFilter(const BesselCoefficients& coefficients);

  /// Filters one sample and returns the output.
  Sample filter(const Sample& input) noexcept;

  /// Sets the state to the steady state for a constant input x0 (what
  /// scipy.signal.sosfilt_zi(sos) * x0 gives), so that a signal starting at x0,
  /// e.g. an accelerometer at rest seeing 1 g, does not ring at start-up.
  /// Throws std::invalid_argument if x0 is not finite.
  void reset_steady(const Sample& x0);

  /// Sets the state to rest (all inputs so far zero).
  void reset_zero() noexcept;

  const BesselCoefficients& coefficients() const noexcept { return coefficients_; }

 private:
  BesselCoefficients coefficients_;
  // Per section, the two delay elements of transposed direct form II.
  std::array<std::array<Sample, 2>, kBesselMaxSections> state_;
};

using BesselFilter = BasicBesselFilter<double>;
using BesselFilter3 = BasicBesselFilter<Vec3>;

extern template class BasicBesselFilter<double>;
extern template class BasicBesselFilter<Vec3>;

}  // namespace omega
