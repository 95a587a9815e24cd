// Cascaded biquads in transposed direct form II, for one signal or three axes.
#include <array>
#include <cmath>
#include <stdexcept>
#include <string>
#include <type_traits>

#include "omega/bessel.hpp"

namespace omega {
namespace {

bool all_finite(double x) {
  return std::isfinite(x);
}
bool all_finite(const Vec3& x) {
  return x.allFinite();
}

template <class Sample>
Sample zero_sample() {
  if constexpr (std::is_same_v<Sample, double>) {
    return 0.0;
  } else {
    return Sample::Zero();
  }
}

void validate_coefficients(const BesselCoefficients& c) {
  if (c.num_sections < 1 || c.num_sections > kBesselMaxSections) {
    throw std::invalid_argument("Bessel filter coefficients have " +
                                std::to_string(c.num_sections) + " sections; expected 1 to " +
                                std::to_string(kBesselMaxSections) +
                                ": build them with design_bessel_lowpass()");
  }
  for (int i = 0; i < c.num_sections; ++i) {
    const Biquad& q = c.sections[static_cast<std::size_t>(i)];
    if (!std::isfinite(q.b0) || !std::isfinite(q.b1) || !std::isfinite(q.b2) ||
        !std::isfinite(q.a1) || !std::isfinite(q.a2)) {
      throw std::invalid_argument("Bessel filter section " + std::to_string(i) +
                                  " has a non-finite coefficient: build the coefficients with "
                                  "design_bessel_lowpass()");
    }
  }
}

}  // namespace

template <class Sample>
BasicBesselFilter<Sample>::BasicBesselFilter(const BesselCoefficients& coefficients)
    : coefficients_(coefficients) {
  validate_coefficients(coefficients_);
  reset_zero();
}

template <class Sample>
Sample BasicBesselFilter<Sample>::filter(const Sample& input) noexcept {
  Sample x = input;
  for (int i = 0; i < coefficients_.num_sections; ++i) {
    const Biquad& q = coefficients_.sections[static_cast<std::size_t>(i)];
    std::array<Sample, 2>& s = state_[static_cast<std::size_t>(i)];
    // The same sequence of operations as scipy.signal.sosfilt.
    const Sample y = q.b0 * x + s[0];
    s[0] = q.b1 * x - q.a1 * y + s[1];
    s[1] = q.b2 * x - q.a2 * y;
    x = y;
  }
  return x;
}

template <class Sample>
void BasicBesselFilter<Sample>::reset_steady(const Sample& x0) {
  if (!all_finite(x0)) {
    throw std::invalid_argument(
        "Bessel filter steady-state start needs a finite input value; pass the first valid "
        "sample");
  }
  // Each section at rest on a constant input u outputs its DC gain times u;
  // that output is the next section's constant input.
  Sample u = x0;
  for (int i = 0; i < coefficients_.num_sections; ++i) {
    const Biquad& q = coefficients_.sections[static_cast<std::size_t>(i)];
    std::array<Sample, 2>& s = state_[static_cast<std::size_t>(i)];
    const double dc_gain = (q.b0 + q.b1 + q.b2) / (1.0 + q.a1 + q.a2);
    const Sample y = dc_gain * u;
    s[1] = q.b2 * u - q.a2 * y;
    s[0] = q.b1 * u - q.a1 * y + s[1];
    u = y;
  }
}

template <class Sample>
void BasicBesselFilter<Sample>::reset_zero() noexcept {
  for (std::array<Sample, 2>& s : state_) s = {zero_sample<Sample>(), zero_sample<Sample>()};
}

template class BasicBesselFilter<double>;
template class BasicBesselFilter<Vec3>;

}  // namespace omega
