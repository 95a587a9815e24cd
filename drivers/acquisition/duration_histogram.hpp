// A fixed histogram of durations for statistics on the sampling path: no
// allocation, no locks, one writer, readers on any thread.
#pragma once

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

#include "omega/types.hpp"

namespace omega {

struct DurationStats {
  std::uint64_t count = 0;
  MonoNs min_ns = 0;
  MonoNs median_ns = 0;
  MonoNs p99_ns = 0;
  MonoNs max_ns = 0;
};

/// Log-spaced bins: exact below 16 ns, then 16 equal bins per power of two
/// (each bin at most 1/16 of its lower edge wide, so a percentile is within
/// ~6 % of the true value), up to 2^40 ns (18 min); longer values share the
/// last bin. min and max are exact. record() is for a single thread;
/// stats() may run on any thread at any time (relaxed atomics: a snapshot
/// taken during a record may miss that one value).
class DurationHistogram {
 public:
  static constexpr int kSubBits = 4;
  static constexpr std::uint64_t kSubBins = 1u << kSubBits;
  static constexpr int kMaxExponent = 40;
  static constexpr std::size_t kBins = kSubBins + (kMaxExponent - kSubBits) * kSubBins;

  /// Negative durations count as 0.
  void record(MonoNs duration_ns) noexcept;
  [[nodiscard]] DurationStats stats() const noexcept;

  [[nodiscard]] static std::size_t bin_of(std::uint64_t value) noexcept;
  /// Lowest value of a bin, and one past its highest.
  [[nodiscard]] static std::uint64_t bin_low(std::size_t bin) noexcept;
  [[nodiscard]] static std::uint64_t bin_high(std::size_t bin) noexcept;

 private:
  [[nodiscard]] MonoNs percentile(const std::array<std::uint64_t, kBins>& counts,
                                  std::uint64_t total, double q, MonoNs lo,
                                  MonoNs hi) const noexcept;

  std::array<std::atomic<std::uint64_t>, kBins> bins_{};
  std::atomic<std::uint64_t> count_{0};
  std::atomic<MonoNs> min_{0};
  std::atomic<MonoNs> max_{0};
};

}  // namespace omega
