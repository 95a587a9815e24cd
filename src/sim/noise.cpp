#include "omega/sim/noise.hpp"

#include <cmath>

#include "omega/types.hpp"

namespace omega::sim {

std::uint64_t splitmix64(std::uint64_t x) noexcept {
  x += 0x9E3779B97F4A7C15ULL;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ULL;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBULL;
  return x ^ (x >> 31);
}

std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t key) noexcept {
  return splitmix64(splitmix64(seed) ^ key);
}

namespace {
// Open interval (0, 1) from the top 53 bits, so log() never sees zero.
double open_unit(std::uint64_t bits) noexcept {
  return (static_cast<double>(bits >> 11) + 0.5) * 0x1.0p-53;
}
}  // namespace

std::array<double, 6> standard_normals(std::uint64_t seed, std::uint64_t index) noexcept {
  // SplitMix64 as a generator: a Weyl sequence through the finaliser.
  std::uint64_t state = mix_seed(seed, index);
  const auto next = [&state] {
    state += 0x9E3779B97F4A7C15ULL;
    std::uint64_t z = state;
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  };
  std::array<double, 6> out{};
  for (std::size_t i = 0; i < out.size(); i += 2) {
    const double u1 = open_unit(next());
    const double u2 = open_unit(next());
    const double radius = std::sqrt(-2.0 * std::log(u1));
    out[i] = radius * std::cos(2.0 * kPi * u2);
    out[i + 1] = radius * std::sin(2.0 * kPi * u2);
  }
  return out;
}

}  // namespace omega::sim
