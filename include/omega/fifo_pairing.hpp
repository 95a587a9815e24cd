// From the FIFO reader's inputs to the pipeline's pairs: the FifoAligner,
// and the rules that turn an aligned pair into a SamplePair (its sequence
// number, the flags that say how far its timing and values can be trusted,
// the samples lost before it).
//
// The live acquisition and the replay of a stream recording both run this
// one class on the same inputs in the same order, so they make the same
// pairs bit for bit. An observer, when set, is given every input as the
// aligner takes it: that is what a stream recording keeps. Pure: no I/O, no
// clock, no allocation after construction.
#pragma once

#include <array>
#include <cstdint>

#include "omega/fifo_alignment.hpp"
#include "omega/types.hpp"

namespace omega {

/// Sees every input of a FifoPairing, in the order it takes them. Called on
/// the sampling thread: it must not block, allocate or throw.
class FifoStreamObserver {
 public:
  virtual ~FifoStreamObserver() = default;
  virtual void strobe(MonoNs low_ns, MonoNs high_ns) noexcept = 0;
  virtual void batch(const FifoBatch& batch) noexcept = 0;
  /// A read of both chips (or one turn of a read: FifoAcquisition) ended:
  /// each chip's last drain ended at `drained_ns`. The pairs made ready so
  /// far are taken after this.
  virtual void read_done(const std::array<MonoNs, 2>& drained_ns) noexcept = 0;
};

/// What one pair says beyond its flags, for the acquisition's counters.
struct PairingNote {
  std::uint64_t lost = 0;  ///< chip 0 samples lost just before this pair
};

class FifoPairing {
 public:
  explicit FifoPairing(const AlignmentConfig& config);

  /// Every later input goes to `observer` too (null: none). Set it before
  /// the first input, or the record misses the start.
  void set_observer(FifoStreamObserver* observer) noexcept { observer_ = observer; }

  void add_strobe(MonoNs low_ns, MonoNs high_ns) noexcept;
  void add_batch(const FifoBatch& batch) noexcept;
  /// A read ended; see FifoStreamObserver::read_done.
  void read_done(const std::array<MonoNs, 2>& drained_ns) noexcept;

  /// The oldest ready pair, with its flags (see FifoAcquisition), or false.
  /// Pairs are handed out only after a read has ended, until none is left:
  /// between two chips' drains the aligner may already have one, but its
  /// read_done_ns would not be its read's. Live and replay take them alike.
  bool next(SamplePair& out, PairingNote& note) noexcept;

  [[nodiscard]] AlignmentStatus status() const noexcept { return aligner_.status(); }
  [[nodiscard]] const AlignmentConfig& config() const noexcept { return aligner_.config(); }

 private:
  FifoAligner aligner_;
  FifoStreamObserver* observer_ = nullptr;
  std::array<MonoNs, 2> drained_ns_{};
  bool read_ended_ = false;  ///< since the last next() that found no pair
  std::uint64_t next_seq_ = 0;
  MonoNs previous_pair_ns_ = 0;
  std::int64_t previous_index_ = -1;
};

}  // namespace omega
