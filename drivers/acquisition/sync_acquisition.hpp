// Turns trigger ticks into sample pairs: both chips read back to back after
// each strobe, tagged, timestamped and flagged.
//
// Per tick: wait for the tick, sleep to tick + read_delay (absolute), read the
// first sensor, read the second, then give each sensor its service() slice,
// and emit the pair. The timing that makes the FSYNC tags prove which strobe
// the samples follow is worked out in sync_timing.hpp; plan_sync_timing()
// gives read_delay_ns and the strobe width.
//
// Flags (omega/types.hpp):
//  kPairHardwareSync     the trigger strobed both chips (trigger.hardware_synchronous()).
//  kPairTagMismatch      the two tags differ, or, on a hardware-synchronous trigger,
//                        either is 0 (a chip missed the strobe). Not judged when a
//                        read failed: that pair is kPairSensorFault instead.
//  kPairAfterMissedTick  the trigger lost ticks before this one (tick.missed > 0).
//  kPairOverrun          the reads ended after tick + tick_period_ns: a tag may then
//                        come from the next strobe.
//  kPairSensorFault      a read failed or a sensor was not ready; that sensor's
//                        values and tag are zeroed and must not be used.
//  kPairSensorRecovered  a sensor's first good read after its reset/reconfigure.
//  kPairIrregularTick    the tick came more than a quarter period off the spacing
//                        the trigger promises (period x (1 + ticks missed)):
//                        the filter assumes even steps, and the pipeline's count
//                        of lost ticks from a step is ambiguous past half a period.
//
// next() does not allocate, lock or throw. counters() may be called from any
// thread (relaxed atomics, one writer): each counter is exact and only grows,
// but one snapshot is not taken at a single instant across counters.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <string_view>

#include "acquisition/duration_histogram.hpp"
#include "acquisition/sensor.hpp"
#include "clock/clock.hpp"
#include "gpio/trigger.hpp"
#include "omega/types.hpp"

namespace omega {

struct AcquisitionConfig {
  MonoNs read_delay_ns = 0;    ///< tick -> first read (plan_sync_timing().read_delay_ns)
  MonoNs tick_timeout_ns = 0;  ///< longest wait for a tick before next() returns kTimeout (> 0)
  /// Nominal time between ticks (> 0): reads ending later than tick + period are overruns.
  MonoNs tick_period_ns = 0;
  /// The chips' internal sample period. When set (> 0) and the trigger is
  /// hardware-synchronous, read_delay_ns must be at least this long.
  MonoNs sample_period_ns = 0;
  /// plan_sync_timing().tag_window_ns: on a hardware-synchronous trigger, a
  /// pair with a read ending later than tick + this is counted late. 0: not judged.
  MonoNs tag_window_ns = 0;
};

enum class AcquireResult : std::uint8_t {
  kPair,          ///< `out` holds a new pair (check its flags)
  kTimeout,       ///< no tick within tick_timeout_ns
  kStopped,       ///< the trigger was stopped
  kTriggerError,  ///< the trigger failed (e.g. a strobe the kernel refused)
};

std::string_view to_string(AcquireResult result) noexcept;

struct AcquisitionCounters {
  std::uint64_t ticks = 0;             ///< ticks received from the trigger
  std::uint64_t pairs = 0;             ///< pairs emitted (one per tick received)
  std::uint64_t misaligned_pairs = 0;  ///< pairs flagged kPairTagMismatch
  /// Pairs with a read that ended after the tag window (config.tag_window_ns):
  /// a host late enough to lose a tag. Misaligned pairs beyond these point at
  /// the FSYNC wiring rather than at the load.
  std::uint64_t late_pairs = 0;
  std::uint64_t missed_ticks = 0;                ///< ticks the trigger reported lost
  std::uint64_t overruns = 0;                    ///< pairs flagged kPairOverrun
  std::uint64_t sensor_faults = 0;               ///< pairs flagged kPairSensorFault
  std::array<std::uint64_t, 2> read_failures{};  ///< per sensor: reads that returned kFailed
  std::array<std::uint64_t, 2> not_ready{};      ///< per sensor: reads that returned kNotReady
  std::array<std::uint64_t, 2> stale{};          ///< per sensor: reads that returned kStale
  std::uint64_t recoveries = 0;                  ///< reads that returned kRecovered
  std::uint64_t timeouts = 0;                    ///< next() calls that saw no tick in time
  std::uint64_t trigger_errors = 0;              ///< next() calls that saw the trigger fail
  std::uint64_t irregular_ticks = 0;             ///< pairs flagged kPairIrregularTick
  /// read_done_ns[1] - read_done_ns[0] over the pairs with both reads good.
  DurationStats skew;
  /// |tick spacing - period x (1 + missed)| over every tick after the first:
  /// how much the trigger jitters.
  DurationStats tick_interval_error;
};

/// A counter with one writer, read from any thread.
using AcquisitionCounter = std::atomic<std::uint64_t>;
inline void bump(AcquisitionCounter& counter, std::uint64_t n = 1) noexcept {
  // One writer: a plain load and store, no locked read-modify-write.
  counter.store(counter.load(std::memory_order_relaxed) + n, std::memory_order_relaxed);
}

/// Where the sampling thread gets its pairs: one strobe and two reads per
/// pair (SyncAcquisition), or both chips' FIFOs aligned (FifoAcquisition).
class PairSource {
 public:
  virtual ~PairSource() = default;
  /// Fills `out` with the next pair (kPair), or says why not.
  virtual AcquireResult next(SamplePair& out) noexcept = 0;
  [[nodiscard]] virtual AcquisitionCounters counters() const noexcept = 0;
};

class SyncAcquisition final : public PairSource {
 public:
  /// Throws std::invalid_argument for a configuration that cannot work, naming the fix.
  SyncAcquisition(Trigger& trigger, Sensor& first, Sensor& second, Clock& clock,
                  AcquisitionConfig config);

  /// Waits for the next tick and fills `out` (kPair), or says why not.
  AcquireResult next(SamplePair& out) noexcept override;
  [[nodiscard]] AcquisitionCounters counters() const noexcept override;
  [[nodiscard]] const AcquisitionConfig& config() const noexcept { return config_; }

 private:
  using Counter = AcquisitionCounter;

  Trigger& trigger_;
  std::array<Sensor*, 2> sensors_;
  Clock& clock_;
  AcquisitionConfig config_;
  bool hardware_sync_;
  std::uint64_t next_seq_ = 0;

  Counter ticks_{0};
  Counter pairs_{0};
  Counter misaligned_{0};
  Counter late_pairs_{0};
  Counter missed_ticks_{0};
  Counter overruns_{0};
  Counter sensor_faults_{0};
  std::array<Counter, 2> read_failures_{};
  std::array<Counter, 2> not_ready_{};
  std::array<Counter, 2> stale_{};
  Counter recoveries_{0};
  Counter timeouts_{0};
  Counter trigger_errors_{0};
  Counter irregular_ticks_{0};
  DurationHistogram skew_;
  DurationHistogram tick_interval_error_;
  MonoNs previous_tick_ns_ = 0;  ///< 0: no tick yet
};

}  // namespace omega
