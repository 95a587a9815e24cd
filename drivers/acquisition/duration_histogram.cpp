#include "acquisition/duration_histogram.hpp"

#include <algorithm>
#include <bit>
#include <cmath>

namespace omega {

std::size_t DurationHistogram::bin_of(std::uint64_t value) noexcept {
  if (value < kSubBins) return static_cast<std::size_t>(value);
  const int exponent = std::bit_width(value) - 1;  // >= kSubBits
  if (exponent >= kMaxExponent) return kBins - 1;
  const int shift = exponent - kSubBits;
  const std::uint64_t sub = (value >> shift) - kSubBins;  // 0 .. kSubBins - 1
  return static_cast<std::size_t>(kSubBins + static_cast<std::uint64_t>(shift) * kSubBins + sub);
}

std::uint64_t DurationHistogram::bin_low(std::size_t bin) noexcept {
  if (bin < kSubBins) return bin;
  const std::uint64_t shift = (bin - kSubBins) / kSubBins;
  const std::uint64_t sub = (bin - kSubBins) % kSubBins;
  return (kSubBins + sub) << shift;
}

std::uint64_t DurationHistogram::bin_high(std::size_t bin) noexcept {
  if (bin < kSubBins) return bin + 1;
  const std::uint64_t shift = (bin - kSubBins) / kSubBins;
  return bin_low(bin) + (std::uint64_t{1} << shift);
}

void DurationHistogram::record(MonoNs duration_ns) noexcept {
  const MonoNs v = std::max<MonoNs>(0, duration_ns);
  // Single writer: load + store is enough and avoids locked read-modify-writes.
  auto& bin = bins_[bin_of(static_cast<std::uint64_t>(v))];
  bin.store(bin.load(std::memory_order_relaxed) + 1, std::memory_order_relaxed);
  const std::uint64_t n = count_.load(std::memory_order_relaxed);
  if (n == 0 || v < min_.load(std::memory_order_relaxed)) min_.store(v, std::memory_order_relaxed);
  if (n == 0 || v > max_.load(std::memory_order_relaxed)) max_.store(v, std::memory_order_relaxed);
  count_.store(n + 1, std::memory_order_relaxed);
}

MonoNs DurationHistogram::percentile(const std::array<std::uint64_t, kBins>& counts,
                                     std::uint64_t total, double q, MonoNs lo,
                                     MonoNs hi) const noexcept {
  const auto rank = std::max<std::uint64_t>(
      1, static_cast<std::uint64_t>(std::ceil(q * static_cast<double>(total))));
  std::uint64_t seen = 0;
  for (std::size_t b = 0; b < kBins; ++b) {
    seen += counts[b];
    if (seen >= rank) {
      // The middle of the bin, kept inside the exact extremes.
      const auto mid = static_cast<MonoNs>((bin_low(b) + bin_high(b) - 1) / 2);
      return std::clamp(mid, lo, hi);
    }
  }
  return hi;
}

DurationStats DurationHistogram::stats() const noexcept {
  std::array<std::uint64_t, kBins> counts{};
  std::uint64_t total = 0;
  for (std::size_t b = 0; b < kBins; ++b) {
    counts[b] = bins_[b].load(std::memory_order_relaxed);
    total += counts[b];
  }
  DurationStats s;
  if (total == 0) return s;
  s.count = total;
  s.min_ns = min_.load(std::memory_order_relaxed);
  s.max_ns = std::max(s.min_ns, max_.load(std::memory_order_relaxed));
  s.median_ns = percentile(counts, total, 0.5, s.min_ns, s.max_ns);
  s.p99_ns = percentile(counts, total, 0.99, s.min_ns, s.max_ns);
  return s;
}

}  // namespace omega
