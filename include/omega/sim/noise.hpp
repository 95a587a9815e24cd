// Counter-based Gaussian noise: each sample's noise is a pure function of a
// seed and that sample's index, so a run is bit-identical however its samples
// are requested (in order, out of order, twice, from two threads).
#pragma once

#include <array>
#include <cstdint>

namespace omega::sim {

/// SplitMix64 finaliser (Steele, Lea, Flood 2014): a bijection on 64 bits
/// with full avalanche, used to turn structured keys into independent seeds.
[[nodiscard]] std::uint64_t splitmix64(std::uint64_t x) noexcept;

/// Combines a seed with a stream or sample key. For a fixed seed it is a
/// bijection of key, so distinct keys never share a generator seed.
[[nodiscard]] std::uint64_t mix_seed(std::uint64_t seed, std::uint64_t key) noexcept;

/// Six independent standard normal deviates for (seed, index): the SplitMix64
/// sequence started at mix_seed(seed, index), turned into normals by
/// Box-Muller written out here (std::normal_distribution's algorithm is
/// implementation-defined; this keeps the numbers the same across standard
/// libraries). Per-sample std::mt19937_64 engines were measured at 9 us per
/// sample, all of it in seeding the 312-word state; this costs ~0.1 us, which
/// matters for a fake chip on a Pi and for long test runs. std::mt19937_64 is
/// still what draws error sets and tumble parameters (once per object).
[[nodiscard]] std::array<double, 6> standard_normals(std::uint64_t seed,
                                                     std::uint64_t index) noexcept;

}  // namespace omega::sim
