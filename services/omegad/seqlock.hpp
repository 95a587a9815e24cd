// Single-writer seqlocks: the sampling thread publishes without locks, without
// allocation and without system calls; readers retry if they raced a write.
//
// The payload is copied word by word through std::atomic_ref, so a racing
// read is a retry, never undefined behaviour. The ordering the version
// counter needs is carried by the words themselves, not by standalone fences
// (Boehm, "Can seqlocks get along with programming language memory models?",
// 2012, section 4): the writer's word stores are releases, so a reader that
// sees any new word also sees the odd version stored before it; the reader's
// word loads are acquires, so its second look at the version comes after
// them. ThreadSanitizer models acquire and release on atomics but not fences,
// so this form is also the one it can check. On x86 these are plain moves; on
// the Pi's ARMv8 they are ldar/stlr, a few cycles each for a payload of tens of
// words.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <cstring>
#include <type_traits>

namespace omega::service {

template <typename T>
concept SeqlockPayload = std::is_trivially_copyable_v<T> && sizeof(T) % sizeof(std::uint64_t) == 0;

/// One value, one writer, any number of readers.
template <SeqlockPayload T>
class SeqlockCell {
 public:
  static constexpr std::size_t kWords = sizeof(T) / sizeof(std::uint64_t);

  /// Writer only. Wait-free.
  void store(const T& value) noexcept {
    std::array<std::uint64_t, kWords> words;
    std::memcpy(words.data(), static_cast<const void*>(&value), sizeof(T));
    const std::uint64_t v = version_.load(std::memory_order_relaxed);
    version_.store(v + 1, std::memory_order_relaxed);  // odd: a write is in progress
    for (std::size_t i = 0; i < kWords; ++i) {
      std::atomic_ref<std::uint64_t>(words_[i]).store(words[i], std::memory_order_release);
    }
    version_.store(v + 2, std::memory_order_release);
  }

  /// Any thread. False if no value was ever stored or a write kept racing
  /// (the writer is far faster than `attempts` retries; in practice one suffices).
  bool load(T& out, int attempts = 64) const noexcept {
    for (int attempt = 0; attempt < attempts; ++attempt) {
      const std::uint64_t before = version_.load(std::memory_order_acquire);
      if (before == 0) return false;
      if ((before & 1u) != 0) continue;
      std::array<std::uint64_t, kWords> words;
      for (std::size_t i = 0; i < kWords; ++i) {
        words[i] = std::atomic_ref<const std::uint64_t>(words_[i]).load(std::memory_order_acquire);
      }
      if (version_.load(std::memory_order_relaxed) == before) {
        std::memcpy(static_cast<void*>(&out), words.data(), sizeof(T));
        return true;
      }
    }
    return false;
  }

 private:
  alignas(64) std::atomic<std::uint64_t> version_{0};
  alignas(std::uint64_t) std::uint64_t words_[kWords]{};
};

enum class RingRead : std::uint8_t {
  kOk,
  kNotYet,  ///< that index has not been published yet
  kLost,    ///< overwritten before it was read: the reader fell a whole ring behind
};

/// The last N values of a stream, one writer. Index k is the k-th value
/// published (0-based); readers keep their own cursor, so any number of them
/// drain independently and a slow one loses the oldest values, never blocks
/// the writer.
template <SeqlockPayload T, std::size_t N>
class SeqlockRing {
  static_assert(N >= 2 && (N & (N - 1)) == 0, "ring size must be a power of two");

 public:
  static constexpr std::size_t kCapacity = N;

  /// Writer only. Wait-free.
  void push(const T& value) noexcept {
    const std::uint64_t k = published_.load(std::memory_order_relaxed);
    slots_[k & (N - 1)].store(Slot{k, value});
    published_.store(k + 1, std::memory_order_release);
  }

  /// How many values were ever published; the newest has index published() - 1.
  [[nodiscard]] std::uint64_t published() const noexcept {
    return published_.load(std::memory_order_acquire);
  }

  RingRead read(std::uint64_t index, T& out) const noexcept {
    if (index >= published()) return RingRead::kNotYet;
    Slot slot;
    if (!slots_[index & (N - 1)].load(slot) || slot.index != index) return RingRead::kLost;
    out = slot.value;
    return RingRead::kOk;
  }

  /// The newest value; false before the first push.
  bool latest(T& out) const noexcept {
    for (int attempt = 0; attempt < 8; ++attempt) {
      const std::uint64_t n = published();
      if (n == 0) return false;
      if (read(n - 1, out) == RingRead::kOk) return true;
    }
    return false;
  }

 private:
  struct Slot {
    std::uint64_t index;
    T value;
  };
  std::atomic<std::uint64_t> published_{0};
  std::array<SeqlockCell<Slot>, N> slots_{};
};

}  // namespace omega::service
