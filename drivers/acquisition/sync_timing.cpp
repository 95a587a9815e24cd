#include "acquisition/sync_timing.hpp"

#include <cmath>
#include <cstdio>

namespace omega {
namespace {

std::string ms(MonoNs ns) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.3f ms", static_cast<double>(ns) / 1e6);
  return buf;
}

std::string hz(double rate) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f Hz", std::floor(rate));
  return buf;
}

}  // namespace

SyncTimingPlan plan_sync_timing(const SyncTimingInput& in) {
  SyncTimingPlan plan;
  if (in.tick_period_ns <= 0 || in.sample_period_ns <= 0 || in.read_ns <= 0 || in.service_ns < 0 ||
      in.guard_ns < 0 || in.wake_latency_ns < 0 || in.clock_tolerance < 0 ||
      in.clock_tolerance >= 0.5) {
    plan.problem =
        "timing inputs must be positive (tick period, sample period, read time), the rest "
        "non-negative, and the clock tolerance below 50 %";
    return plan;
  }
  const double p = static_cast<double>(in.sample_period_ns);
  const auto slowest_sample = static_cast<MonoNs>(std::ceil(p * (1.0 + in.clock_tolerance)));
  const auto fastest_sample = static_cast<MonoNs>(std::floor(p * (1.0 - in.clock_tolerance)));

  plan.read_delay_ns = slowest_sample + in.guard_ns;
  plan.strobe_width_ns = plan.read_delay_ns;
  plan.tag_window_ns = plan.strobe_width_ns + fastest_sample;
  plan.cycle_ns = plan.read_delay_ns + in.wake_latency_ns + 2 * in.read_ns + in.service_ns;
  plan.max_pair_rate_hz = 1e9 / static_cast<double>(plan.cycle_ns);

  // The second read must start while its chip's latest sample still carries
  // the tag: less than one (fastest) sample period after the strobe fell.
  if (in.read_ns + in.wake_latency_ns + in.guard_ns >= fastest_sample) {
    plan.max_pair_rate_hz = 0.0;
    plan.problem = "one block read (" + ms(in.read_ns) + ") plus the wake latency (" +
                   ms(in.wake_latency_ns) + ") does not fit in one internal sample period (" +
                   ms(fastest_sample) +
                   " at the fast clock tolerance): the second chip's sample would no longer carry "
                   "the strobe's tag. Use a 400 kHz bus, or slow the chips' internal rate "
                   "(SMPLRT_DIV) so one sample period exceeds the read";
    return plan;
  }
  if (plan.cycle_ns > in.tick_period_ns) {
    plan.problem = "a " + hz(1e9 / static_cast<double>(in.tick_period_ns)) + " pair rate leaves " +
                   ms(in.tick_period_ns) + " per pair, but a tag-proven pair needs " +
                   ms(plan.cycle_ns) + " (read delay " + ms(plan.read_delay_ns) +
                   " = one internal sample at the slow clock tolerance plus guard, wake latency " +
                   ms(in.wake_latency_ns) + ", two " + ms(in.read_ns) + " block reads, service " +
                   ms(in.service_ns) + "): lower [sampling] rate_hz to at most " +
                   hz(plan.max_pair_rate_hz) +
                   ", or shorten the reads (400 kHz bus) or the internal sample period";
    return plan;
  }
  plan.feasible = true;
  return plan;
}

SyncTimingPlan plan_free_running_timing(const SyncTimingInput& in) {
  SyncTimingPlan plan;
  if (in.tick_period_ns <= 0 || in.read_ns <= 0 || in.service_ns < 0 || in.wake_latency_ns < 0) {
    plan.problem = "timing inputs must be positive (tick period, read time), the rest non-negative";
    return plan;
  }
  plan.cycle_ns = in.wake_latency_ns + 2 * in.read_ns + in.service_ns;
  plan.max_pair_rate_hz = 1e9 / static_cast<double>(plan.cycle_ns);
  if (plan.cycle_ns > in.tick_period_ns) {
    plan.problem = "a " + hz(1e9 / static_cast<double>(in.tick_period_ns)) + " pair rate leaves " +
                   ms(in.tick_period_ns) + " per pair, but a pair needs " + ms(plan.cycle_ns) +
                   " (wake latency " + ms(in.wake_latency_ns) + ", two " + ms(in.read_ns) +
                   " block reads, service " + ms(in.service_ns) +
                   "): lower [sampling] rate_hz to at most " + hz(plan.max_pair_rate_hz) +
                   ", or shorten the reads (400 kHz bus; [realtime] sched_fifo for a shorter "
                   "wake latency)";
    return plan;
  }
  plan.feasible = true;
  return plan;
}

}  // namespace omega
