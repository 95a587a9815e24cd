// Bessel low-pass design and run-time filter against SciPy.
//
// Reference values: tests/data/filter/bessel_sos_reference.json, produced with
// SciPy 1.10.1 by running, from the repository root, the one-line command
// clang-format off
//   /usr/bin/python3 tests/data/filter/make_bessel_reference.py tests/data/filter/bessel_sos_reference.json
// clang-format on
// The test reads only the committed JSON.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <iostream>
#include <limits>
#include <nlohmann/json.hpp>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include "allocation_counter.hpp"
#include "omega/bessel.hpp"

namespace omega {
namespace {

using nlohmann::json;

const json& reference() {
  static const json data = [] {
    const std::string path = std::string(OMEGA_TEST_DATA_DIR) + "/filter/bessel_sos_reference.json";
    std::ifstream in(path);
    if (!in) throw std::runtime_error("cannot open reference data " + path);
    return json::parse(in);
  }();
  return data;
}

BesselCoefficients design_of(const json& entry) {
  return design_bessel_lowpass(entry.at("order").get<int>(), entry.at("cutoff_hz").get<double>(),
                               entry.at("sample_rate_hz").get<double>());
}

std::string describe(const json& entry) {
  return "order " + std::to_string(entry.at("order").get<int>()) + ", " +
         std::to_string(entry.at("cutoff_hz").get<double>()) + " Hz at " +
         std::to_string(entry.at("sample_rate_hz").get<double>()) + " Hz";
}

double cutoff_ratio(const json& entry) {
  return entry.at("cutoff_hz").get<double>() / entry.at("sample_rate_hz").get<double>();
}

double dc_gain(const BesselCoefficients& c) {
  double gain = 1.0;
  for (int i = 0; i < c.num_sections; ++i) {
    const Biquad& q = c.sections[static_cast<std::size_t>(i)];
    gain *= (q.b0 + q.b1 + q.b2) / (1.0 + q.a1 + q.a2);
  }
  return gain;
}

// (2N)! / (2^N N!): constant term of the reverse Bessel polynomial of order N.
double reverse_bessel_constant(int order) {
  double c = 1.0;
  for (int k = order + 1; k <= 2 * order; ++k) c *= k;
  return c / std::ldexp(1.0, order);
}

TEST(BesselReference, TableHoldsTheRequiredCases) {
  const json& designs = reference().at("designs");
  ASSERT_EQ(designs.size(), 43u);
  auto count = [&](double fc, double fs) {
    std::vector<int> orders;
    for (const json& e : designs) {
      if (e.at("cutoff_hz").get<double>() == fc && e.at("sample_rate_hz").get<double>() == fs) {
        orders.push_back(e.at("order").get<int>());
      }
    }
    std::sort(orders.begin(), orders.end());
    return orders;
  };
  const std::vector<int> all_orders{1, 2, 3, 4, 5, 6, 7, 8};
  EXPECT_EQ(count(10.0, 100.0), all_orders);   // the article's filter
  EXPECT_EQ(count(10.0, 1000.0), all_orders);  // the same at 1 kHz
  EXPECT_EQ(count(49.0, 100.0), all_orders);   // near Nyquist
  EXPECT_EQ(count(499.5, 1000.0), (std::vector<int>{1, 2, 3, 5, 8}));
  EXPECT_EQ(reference().at("responses").size(), 4u);
  EXPECT_EQ(reference().at("steady").size(), 3u);
}

TEST(BesselDesign, CoefficientsMatchScipyTable) {
  double worst_relative = 0.0;
  for (const json& entry : reference().at("designs")) {
    SCOPED_TRACE(describe(entry));
    const BesselCoefficients c = design_of(entry);
    const json& sos = entry.at("sos");
    ASSERT_EQ(c.num_sections, static_cast<int>(sos.size()));
    EXPECT_EQ(c.order, entry.at("order").get<int>());
    for (std::size_t i = 0; i < sos.size(); ++i) {
      SCOPED_TRACE("section " + std::to_string(i));
      const std::vector<double> ref = sos[i].get<std::vector<double>>();
      ASSERT_EQ(ref.size(), 6u);
      ASSERT_EQ(ref[3], 1.0);
      const Biquad& q = c.sections[i];
      // Numerator coefficients carry the overall gain (tiny for low cut-offs),
      // so each is compared relative to its section's largest one.
      const double b_scale = std::max({std::fabs(ref[0]), std::fabs(ref[1]), std::fabs(ref[2])});
      const double a_scale = std::max({1.0, std::fabs(ref[4]), std::fabs(ref[5])});
      const double got[] = {q.b0, q.b1, q.b2, 1.0, q.a1, q.a2};
      for (std::size_t k = 0; k < 6; ++k) {
        const double scale = k < 3 ? b_scale : a_scale;
        EXPECT_NEAR(got[k], ref[k], 1e-9 * scale) << "coefficient " << k;
        worst_relative = std::max(worst_relative, std::fabs(got[k] - ref[k]) / scale);
      }
    }
  }
  RecordProperty("worst_relative_error", std::to_string(worst_relative));
  std::cout << "worst coefficient error relative to its section's scale: " << worst_relative
            << "\n";
}

TEST(BesselDesign, DcGainIsOne) {
  int within_1e12 = 0;
  for (const json& entry : reference().at("designs")) {
    SCOPED_TRACE(describe(entry));
    const BesselCoefficients c = design_of(entry);
    // Rounding a1 and a2 to double moves the DC gain by about
    // eps / (1 + a1 + a2) ~ eps / (2 pi fc / fs)^2 (SciPy's coefficients show
    // the same): 1e-13 at fc/fs = 0.01, 2e-9 at fc/fs = 5e-5.
    const double omega_c = 2.0 * kPi * cutoff_ratio(entry);
    const double tolerance =
        1e-14 + 8.0 * std::numeric_limits<double>::epsilon() / (omega_c * omega_c);
    within_1e12 += tolerance <= 1e-12 ? 1 : 0;
    EXPECT_NEAR(dc_gain(c), 1.0, tolerance);
    EXPECT_NEAR(std::abs(bessel_frequency_response(c, 0.0)), 1.0, tolerance);
  }
  // Everything but the low cut-off cases is held to 1e-12 or better.
  EXPECT_EQ(within_1e12, 37);
}

TEST(BesselDesign, MagnitudeAtCutoffMatchesFreqz) {
  for (const json& entry : reference().at("designs")) {
    SCOPED_TRACE(describe(entry));
    const BesselCoefficients c = design_of(entry);
    const double ref = entry.at("magnitude_at_cutoff").get<double>();
    EXPECT_NEAR(std::abs(bessel_frequency_response(c, c.cutoff_hz)), ref, 1e-9);
  }
  // The article's filter for order 2: |H| = 1/sqrt(3) at the cut-off.
  EXPECT_NEAR(std::abs(bessel_frequency_response(design_bessel_lowpass(2, 10.0, 100.0), 10.0)),
              1.0 / std::sqrt(3.0), 1e-12);
}

TEST(BesselDesign, PreWarpingPutsTheAnalogPhaseAtTheCutoff) {
  // Pre-warping makes the digital response at fc equal the analog prototype's
  // at 1 rad/s, where orders 1 and 2 have phase -45 and -90 degrees exactly
  // (1/(s + 1) and 1/(s^2 + sqrt(3) s + 1)), at any rate, even near Nyquist.
  for (const double fs : {100.0, 1000.0, 333.3}) {
    for (const double fraction : {0.01, 0.1, 0.25, 0.49}) {
      SCOPED_TRACE("fs " + std::to_string(fs) + " fc/fs " + std::to_string(fraction));
      const double fc = fraction * fs;
      EXPECT_NEAR(std::arg(bessel_frequency_response(design_bessel_lowpass(1, fc, fs), fc)),
                  -kPi / 4.0, 1e-12);
      EXPECT_NEAR(std::arg(bessel_frequency_response(design_bessel_lowpass(2, fc, fs), fc)),
                  -kPi / 2.0, 1e-12);
    }
  }
}

TEST(BesselDesign, GroupDelayMatchesScipyAndClosedForm) {
  for (const json& entry : reference().at("designs")) {
    SCOPED_TRACE(describe(entry));
    const BesselCoefficients c = design_of(entry);
    const double delay = bessel_group_delay_s(c);
    const double ref = entry.at("group_delay_dc_s").get<double>();
    EXPECT_NEAR(delay, ref, 1e-9 * ref);
    // Bilinear with pre-warping keeps the analog delay at DC: theta_N(0)^(1/N)
    // over the warped cut-off in rad/s.
    const double warped = 2.0 * c.sample_rate_hz * std::tan(kPi * c.cutoff_hz / c.sample_rate_hz);
    const double closed = std::pow(reverse_bessel_constant(c.order), 1.0 / c.order) / warped;
    EXPECT_NEAR(delay, closed, 1e-9 * closed);
  }
  // The article's 10 Hz at 100 Hz, order 1: 1 / (200 tan(pi / 10)) s.
  EXPECT_NEAR(bessel_group_delay_s(design_bessel_lowpass(1, 10.0, 100.0)),
              1.0 / (200.0 * std::tan(kPi / 10.0)), 1e-15);
}

TEST(BesselDesign, GroupDelayIsTheDelayOfASlowSignal) {
  // A slow sinusoid comes out delayed by the group delay: the phase slope near
  // DC, measured from the response, agrees with the function.
  const BesselCoefficients c = design_bessel_lowpass(8, 10.0, 1000.0);
  const double f = 0.01;
  const double phase = std::arg(bessel_frequency_response(c, f));
  EXPECT_NEAR(-phase / (2.0 * kPi * f), bessel_group_delay_s(c), 1e-8);
}

TEST(BesselDesign, RejectsInvalidParametersNamingValueAndRange) {
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  struct Bad {
    int order;
    double cutoff_hz;
    double sample_rate_hz;
    std::vector<std::string> message_parts;
  };
  const std::vector<Bad> cases = {
      {0, 10.0, 100.0, {"order 0", "from 1 to 8"}},
      {9, 10.0, 100.0, {"order 9", "from 1 to 8"}},
      {-3, 10.0, 100.0, {"order -3", "from 1 to 8"}},
      {4, 0.0, 100.0, {"cut-off 0 Hz", "at least 0.001 Hz", "below 50 Hz"}},
      {4, -5.0, 100.0, {"cut-off -5 Hz", "below 50 Hz"}},
      {4, 50.0, 100.0, {"cut-off 50 Hz", "below 50 Hz", "half the sample rate"}},
      {4, 75.0, 100.0, {"cut-off 75 Hz", "below 50 Hz"}},
      {4, 0.0001, 100.0, {"cut-off 0.0001 Hz", "at least 0.001 Hz"}},
      {4, nan, 100.0, {"cut-off nan Hz", "finite"}},
      {4, inf, 1000.0, {"cut-off inf Hz", "below 500 Hz"}},
      {4, 10.0, 0.0, {"sample rate 0 Hz", "greater than 0"}},
      {4, 10.0, -100.0, {"sample rate -100 Hz", "greater than 0"}},
      {4, 10.0, nan, {"sample rate nan Hz", "finite"}},
      {4, 10.0, inf, {"sample rate inf Hz", "finite"}},
  };
  for (const Bad& bad : cases) {
    SCOPED_TRACE("order " + std::to_string(bad.order) + " fc " + std::to_string(bad.cutoff_hz) +
                 " fs " + std::to_string(bad.sample_rate_hz));
    try {
      (void)design_bessel_lowpass(bad.order, bad.cutoff_hz, bad.sample_rate_hz);
      ADD_FAILURE() << "accepted";
    } catch (const std::invalid_argument& e) {
      for (const std::string& part : bad.message_parts) {
        EXPECT_THAT(e.what(), ::testing::HasSubstr(part));
      }
    }
  }
  // The edges of the accepted range are accepted.
  EXPECT_NO_THROW((void)design_bessel_lowpass(1, 49.999, 100.0));
  EXPECT_NO_THROW((void)design_bessel_lowpass(8, 0.001, 100.0));
  EXPECT_NEAR(dc_gain(design_bessel_lowpass(8, 0.001, 100.0)), 1.0, 1e-6);
}

TEST(BesselFilter, RejectsCoefficientsNotFromTheDesign) {
  BesselCoefficients empty;
  EXPECT_THROW(BesselFilter{empty}, std::invalid_argument);
  BesselCoefficients too_many = design_bessel_lowpass(8, 10.0, 100.0);
  too_many.num_sections = kBesselMaxSections + 1;
  EXPECT_THROW(BesselFilter3{too_many}, std::invalid_argument);
  BesselCoefficients poisoned = design_bessel_lowpass(4, 10.0, 100.0);
  poisoned.sections[1].a2 = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(BesselFilter{poisoned}, std::invalid_argument);
}

TEST(BesselFilter, ResponsesMatchSosfilt) {
  for (const json& entry : reference().at("responses")) {
    const BesselCoefficients c = design_of(entry);
    for (const json& signal : entry.at("signals")) {
      SCOPED_TRACE(describe(entry) + ", " + signal.at("name").get<std::string>());
      const std::vector<double> x = signal.at("input").get<std::vector<double>>();
      const std::vector<double> ref = signal.at("output").get<std::vector<double>>();
      ASSERT_EQ(x.size(), 50u);
      ASSERT_EQ(ref.size(), x.size());
      BesselFilter scalar(c);
      // Power-of-two scales per axis keep the expected outputs exact.
      BesselFilter3 axes(c);
      for (std::size_t n = 0; n < x.size(); ++n) {
        EXPECT_NEAR(scalar.filter(x[n]), ref[n], 1e-9) << "sample " << n;
        const Vec3 y = axes.filter(Vec3(x[n], -2.0 * x[n], 0.5 * x[n]));
        EXPECT_NEAR(y.x(), ref[n], 1e-9) << "sample " << n;
        EXPECT_NEAR(y.y(), -2.0 * ref[n], 2e-9) << "sample " << n;
        EXPECT_NEAR(y.z(), 0.5 * ref[n], 0.5e-9) << "sample " << n;
      }
    }
  }
}

TEST(BesselFilter, SteadyStartMatchesSosfiltZi) {
  for (const json& entry : reference().at("steady")) {
    SCOPED_TRACE(describe(entry));
    const BesselCoefficients c = design_of(entry);
    const std::vector<double> x = entry.at("input").get<std::vector<double>>();
    const std::vector<double> ref = entry.at("output").get<std::vector<double>>();
    BesselFilter f(c);
    f.reset_steady(entry.at("x0").get<double>());
    for (std::size_t n = 0; n < x.size(); ++n) {
      EXPECT_NEAR(f.filter(x[n]), ref[n], 1e-9 * std::fabs(ref[n])) << "sample " << n;
    }
  }
}

TEST(BesselFilter, SteadyStartHoldsAConstantInputWithoutRinging) {
  const Vec3 at_rest(0.31, -0.27, kStandardGravity);  // an accelerometer at rest, m/s^2
  for (int order = 1; order <= kBesselMaxOrder; ++order) {
    SCOPED_TRACE("order " + std::to_string(order));
    const BesselCoefficients c = design_bessel_lowpass(order, 10.0, 1000.0);
    BesselFilter3 steady(c);
    steady.reset_steady(at_rest);
    double worst = 0.0;
    for (int n = 0; n < 5000; ++n) {
      worst = std::max(worst, (steady.filter(at_rest) - at_rest).cwiseAbs().maxCoeff());
    }
    EXPECT_LE(worst, 1e-12 * kStandardGravity);

    // From rest the same input is far off at first: the start-up transient the
    // steady start removes.
    BesselFilter3 from_rest(c);
    EXPECT_GT((from_rest.filter(at_rest) - at_rest).norm(), 0.5 * kStandardGravity);
  }
  BesselFilter f(design_bessel_lowpass(4, 10.0, 100.0));
  EXPECT_THROW(f.reset_steady(std::numeric_limits<double>::quiet_NaN()), std::invalid_argument);
  BesselFilter3 g(design_bessel_lowpass(4, 10.0, 100.0));
  EXPECT_THROW(g.reset_steady(Vec3(0.0, std::numeric_limits<double>::infinity(), 0.0)),
               std::invalid_argument);
}

TEST(BesselFilter, ResetZeroForgetsThePast) {
  const BesselCoefficients c = design_bessel_lowpass(6, 10.0, 100.0);
  BesselFilter used(c);
  for (int n = 0; n < 100; ++n) (void)used.filter(std::sin(0.3 * n));
  used.reset_zero();
  BesselFilter fresh(c);
  for (int n = 0; n < 100; ++n) {
    const double x = std::cos(0.7 * n);
    EXPECT_EQ(used.filter(x), fresh.filter(x));
  }
}

TEST(BesselFilter, SameInputGivesBitIdenticalOutputInEveryInstanceAndChannel) {
  // The difference method subtracts the two sensors: their filters must be
  // exactly alike, including when designed separately.
  const BesselCoefficients c1 = design_bessel_lowpass(8, 10.0, 1000.0);
  const BesselCoefficients c2 = design_bessel_lowpass(8, 10.0, 1000.0);
  for (int i = 0; i < c1.num_sections; ++i) {
    const Biquad& a = c1.sections[static_cast<std::size_t>(i)];
    const Biquad& b = c2.sections[static_cast<std::size_t>(i)];
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a.b0), std::bit_cast<std::uint64_t>(b.b0));
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a.a1), std::bit_cast<std::uint64_t>(b.a1));
    EXPECT_EQ(std::bit_cast<std::uint64_t>(a.a2), std::bit_cast<std::uint64_t>(b.a2));
  }
  BesselFilter3 sensor1(c1);
  BesselFilter3 sensor2(c2);
  std::array<BesselFilter, 3> per_axis{BesselFilter(c1), BesselFilter(c1), BesselFilter(c1)};
  sensor1.reset_steady(Vec3(0.0, 0.0, kStandardGravity));
  sensor2.reset_steady(Vec3(0.0, 0.0, kStandardGravity));
  per_axis[2].reset_steady(kStandardGravity);
  per_axis[0].reset_steady(0.0);
  per_axis[1].reset_steady(0.0);

  std::mt19937_64 rng(20160512);
  std::normal_distribution<double> noise(0.0, 0.5);
  int mismatches = 0;
  for (int n = 0; n < 20000; ++n) {
    const Vec3 x = Vec3(noise(rng), noise(rng), kStandardGravity + noise(rng));
    const Vec3 y1 = sensor1.filter(x);
    const Vec3 y2 = sensor2.filter(x);
    for (int k = 0; k < 3; ++k) {
      const double scalar = per_axis[static_cast<std::size_t>(k)].filter(x[k]);
      mismatches += std::bit_cast<std::uint64_t>(y1[k]) != std::bit_cast<std::uint64_t>(y2[k]);
      mismatches += std::bit_cast<std::uint64_t>(y1[k]) != std::bit_cast<std::uint64_t>(scalar);
    }
  }
  EXPECT_EQ(mismatches, 0);
}

TEST(BesselFilter, PerSamplePathNeitherAllocatesNorThrows) {
  static_assert(noexcept(std::declval<BesselFilter&>().filter(1.0)));
  static_assert(noexcept(std::declval<BesselFilter3&>().filter(std::declval<const Vec3&>())));
  BesselFilter3 f(design_bessel_lowpass(8, 10.0, 1000.0));
  BesselFilter g(design_bessel_lowpass(5, 10.0, 100.0));
  f.reset_steady(Vec3(0.0, 0.0, kStandardGravity));
  const std::uint64_t before = test::allocation_count();
  double sink = 0.0;
  for (int n = 0; n < 10000; ++n) {
    sink += f.filter(Vec3(std::sin(0.01 * n), 0.0, kStandardGravity)).z();
    sink += g.filter(std::cos(0.02 * n));
  }
  f.reset_zero();
  const std::uint64_t after = test::allocation_count();
  EXPECT_EQ(after, before);
  EXPECT_TRUE(std::isfinite(sink));
}

}  // namespace
}  // namespace omega
