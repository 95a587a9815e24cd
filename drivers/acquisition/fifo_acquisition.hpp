// FIFO acquisition: both chips sample on their own clocks into their FIFOs;
// a reader wakes every read period, drains both, and the core's FifoAligner
// turns the two streams into pairs on chip 0's sample grid.
//
// The reader waits on the trigger, which strobes FSYNC at each read (gpio-
// out, dithered over a sample period), or reports the edges of a strobe made
// elsewhere between reads (gpio-in: a PWM output looped back). Each strobe
// is latched into one sample of each FIFO; the aligner fits each chip's
// clock from those tags against the strobes' times.
//
// Flags on the pairs (omega/types.hpp):
//  kPairHardwareSync     the chips' clocks are fitted: both values of the
//                        pair describe chip 0's sample instant.
//  kPairTimingUnsettled  not yet fitted (start, FIFO restart): the values
//                        may be a sample period apart.
//  kPairAfterMissedTick  chip 0's samples were lost before this one (a FIFO
//                        that overflowed or a drain that failed).
//  kPairSensorFault      chip 1 had no sample near this instant, or a frame
//                        the pair comes from repeats the ones before it bit
//                        for bit (a frozen output; counted as stale).
//  kPairSensorRecovered  chip 0's first sample after its FIFO restarted.
//
// A read counts each FIFO (FIFO_COUNT) and drains what it counted in turns
// that alternate between the chips (FifoAcquisitionConfig::turn_frames);
// the pairs a turn completes are handed on before the next turn's
// transfers, and neither FIFO waits for the other's whole backlog. next()
// hands out those pairs one per call: one wake-up per read period, not per
// pair. It does not allocate, lock or throw.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <vector>

#include "acquisition/sync_acquisition.hpp"
#include "clock/clock.hpp"
#include "gpio/trigger.hpp"
#include "mpu9150/mpu9150.hpp"
#include "omega/fifo_pairing.hpp"

namespace omega {

struct FifoAcquisitionConfig {
  MonoNs read_period_ns = 5'000'000;  ///< how often both FIFOs are drained
  /// true (gpio-out): every tick is a read. The trigger strobes, then both
  /// FIFOs are drained, one wake-up for both; its period is the read period.
  /// A strobe on a schedule of its own would wait for the drains to end
  /// whenever it fell due inside one, and drains fill most of a busy bus's
  /// time: its edges would pile up where drains end, at phases that sweep
  /// the chips' clocks slowly, and bias the clock fits (25 us at 1 kHz).
  /// false (gpio-in): reads on their own deadlines; the edges made elsewhere
  /// wait in the kernel with their timestamps meanwhile.
  bool read_on_tick = false;
  /// Frames a turn takes from one chip (kFifoTurnFrames). Shorter turns
  /// hand the oldest samples on sooner but cost a transfer each: 2 frames
  /// cut the wire model's p99 latency from 9.6 to 6.9 ms at 1 kHz every
  /// 5 ms, but not the live daemon's, whose every transfer is a wake-up
  /// (docs/performance.md).
  std::size_t turn_frames = kFifoTurnFrames;
  /// The alignment; nominal_period_ns is the chips' configured sample period.
  AlignmentConfig alignment;
  /// How long after the edge the trigger's time may be (gpio-in: the
  /// kernel stamps an edge in its interrupt handler, after the edge).
  MonoNs edge_latency_ns = 0;
  /// No drain brought a frame for this long: next() returns kTimeout.
  MonoNs stall_timeout_ns = 1'000'000'000;
};

/// Throws std::invalid_argument for a configuration that cannot work, naming the fix.
void validate(const FifoAcquisitionConfig& config);

/// What the FIFO reader did, beside the pair counters.
struct FifoReaderCounters {
  std::uint64_t wakeups = 0;       ///< read periods served (each drains both chips)
  std::uint64_t late_wakeups = 0;  ///< reads that began a whole read period late
  std::uint64_t strobes = 0;       ///< strobe edges given to the aligner
  std::array<std::uint64_t, 2> frames{};
  std::array<std::uint64_t, 2> overflows{};   ///< drains that found the FIFO full
  std::array<std::uint64_t, 2> misaligned{};  ///< drains whose count was not whole frames
  std::array<std::uint64_t, 2> restarts{};    ///< streams begun again (the first excluded)
};

class FifoAcquisition final : public PairSource {
 public:
  /// Both drivers must be configured with Mpu9150Config::fifo. Throws
  /// std::invalid_argument for a bad configuration.
  FifoAcquisition(Trigger& trigger, Mpu9150& first, Mpu9150& second, Clock& clock,
                  FifoAcquisitionConfig config);

  AcquireResult next(SamplePair& out) noexcept override;
  [[nodiscard]] AcquisitionCounters counters() const noexcept override;
  /// The sampling thread only (the aligner is not shared).
  [[nodiscard]] AlignmentStatus alignment() const noexcept { return pairing_.status(); }
  /// Every strobe, drain and read the pairs are made from goes to
  /// `observer` as well (a stream recording). Before the first next().
  void set_stream_observer(FifoStreamObserver* observer) noexcept {
    pairing_.set_observer(observer);
  }
  [[nodiscard]] FifoReaderCounters reader_counters() const noexcept;
  [[nodiscard]] const FifoAcquisitionConfig& config() const noexcept { return config_; }

 private:
  using Counter = AcquisitionCounter;
  /// Waits to the next read, giving the aligner every strobe on the way.
  /// False when the trigger was stopped.
  bool wait_for_read() noexcept;
  void add_strobe(const Tick& tick) noexcept;
  /// One turn of one chip: up to turn_frames frames to the aligner,
  /// the first turn of a read after FIFO_COUNT, the others of the frames it
  /// counted. True when counted frames are left.
  bool drain_turn(std::size_t chip, bool first) noexcept;
  /// One turn of each chip with counted frames left (the `first` of a
  /// read: of both, after FIFO_COUNT), and the pairs it completed released.
  /// True when the read is over.
  bool read_turn(bool first) noexcept;

  Trigger& trigger_;
  std::array<Mpu9150*, 2> chips_;
  Clock& clock_;
  FifoAcquisitionConfig config_;
  FifoPairing pairing_;
  std::vector<SensorRead> reads_;
  std::vector<FifoFrame> frames_;
  MonoNs next_read_ns_ = 0;
  MonoNs last_frame_ns_ = 0;
  std::array<MonoNs, 2> drained_ns_{};
  /// No frame the read counted is left; both: no read is under way.
  std::array<bool, 2> caught_up_{true, true};
  std::array<bool, 2> started_{};
  bool streams_started_ = false;

  Counter ticks_{0};
  Counter pairs_{0};
  Counter missed_{0};
  Counter sensor_faults_{0};
  Counter recoveries_{0};
  Counter timeouts_{0};
  Counter trigger_errors_{0};
  std::array<Counter, 2> read_failures_{};
  std::array<Counter, 2> not_ready_{};
  std::array<Counter, 2> stale_{};  ///< frames found frozen
  Counter wakeups_{0};
  Counter late_wakeups_{0};
  std::array<Counter, 2> frames_drained_{};
  std::array<Counter, 2> overflows_{};
  std::array<Counter, 2> misaligned_{};
  std::array<Counter, 2> restarts_{};
};

}  // namespace omega
