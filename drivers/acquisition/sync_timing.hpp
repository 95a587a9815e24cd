// When to read after a strobe, how long to hold it, and how fast pairs can come,
// so that each chip's FSYNC tag proves which strobe its sample follows.
//
// The chips sample on their own clocks (period P, known to a tolerance), not
// on the strobe. The FSYNC latch catches the rising edge and, at each internal
// sample, is reported in the sample's tag bit and then re-armed from the pin
// level: with the strobe high over [t, t + W], every sample taken in
// [t, t + W + P) carries tag 1 (register map RM-MPU-9150A, register 26 CONFIG, EXT_SYNC_SET). A
// burst read returns the latest sample taken before the read starts (the
// user-facing registers are copied from the internal ones while the serial
// interface is idle, registers 59-72 ACCEL/TEMP/GYRO_OUT).
//
// The ordering that makes the tag a proof, for the tick at t:
//   strobe rises at t
//   < each chip's next internal sample (at most P after t)
//   <= first read starts, at t + D with D >= P (so the sample read is newer than the strobe)
//   < strobe falls at t + W, W = D (held until the first read starts)
//   < second read starts, at t + D + R + latency < t + W + P (still inside the tag window)
//   < both reads and service() done, before the next strobe at t + T.
// Then both samples were taken in (t, t + W + P), after strobe t and before
// strobe t + T, and a chip reporting tag 0 missed this strobe. If the reads
// run past t + T a tag could come from the next strobe: that pair is an
// overrun. A strobe of a few microseconds tags only the first sample after
// the edge, and a read one period later finds the next, untagged sample for
// any chip whose phase puts it early: the width must cover the read window.
//
// With P = 1 ms (1 kHz internal rate) and R = 0.5 ms per chip at 400 kHz, a
// tag-proven pair needs D + 2R + service + latency ~ 2.2 ms: a 1 kHz pair rate
// is not possible (every pair would overrun), about 450 Hz is.
#pragma once

#include <string>

#include "omega/types.hpp"

namespace omega {

struct SyncTimingInput {
  MonoNs tick_period_ns = 0;    ///< 1 / pair rate
  MonoNs sample_period_ns = 0;  ///< chips' internal sample period: (1 + SMPLRT_DIV) / (1 or 8 kHz)
  MonoNs read_ns = 0;           ///< one chip's block read, start to completion, on the bus in use
  MonoNs service_ns = 0;        ///< both chips' service() together (one register read each)
  /// Bound on the chips' sample-clock error. The PLL on a gyro varies ±1 % over
  /// temperature (PS-MPU-9150A §7.16); 2 % also covers the initial tolerance.
  double clock_tolerance = 0.02;
  /// Uncertainty of the strobe instant (the set-high call) and of the read start.
  MonoNs guard_ns = 20'000;
  /// How late the sampling thread may wake (SCHED_FIFO on a Pi: tens of µs; more without it).
  MonoNs wake_latency_ns = 100'000;
};

struct SyncTimingPlan {
  MonoNs read_delay_ns = 0;    ///< tick -> first read: the slowest sample period plus the guard
  MonoNs strobe_width_ns = 0;  ///< hold FSYNC high until the first read starts
  MonoNs cycle_ns = 0;         ///< tick -> reads and service done, late wake included
  /// tick -> the end of the tag window: a read that starts before it returns a
  /// tagged sample (strobe width plus one sample at the fast clock tolerance).
  /// A read that ends after it may have started after it, on a host that woke
  /// late, and lost its tag that way. 0 where no tag is proven (the timer).
  MonoNs tag_window_ns = 0;
  double max_pair_rate_hz = 0.0;  ///< 1 / cycle_ns, if the read fits in one sample period
  bool feasible = false;
  std::string problem;  ///< empty when feasible; otherwise what is wrong and what to change
};

/// Pure arithmetic; never throws for any input (a bad input is a `problem`).
SyncTimingPlan plan_sync_timing(const SyncTimingInput& input);

/// The same for a trigger that strobes nothing (the timer): no tag to prove,
/// so the reads start at the tick (read delay and strobe 0) and a pair costs
/// the wake latency, both reads and the service. Each chip returns its newest
/// sample, taken within one sample period before the read. sample_period_ns,
/// clock_tolerance and guard_ns are not used.
SyncTimingPlan plan_free_running_timing(const SyncTimingInput& input);

}  // namespace omega
