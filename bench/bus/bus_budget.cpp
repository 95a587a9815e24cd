// I2C bus budget of one sample pair: two MPU-9150s read back to back on one
// bus, plus each driver's per-cycle health check, at 100 kHz and 400 kHz,
// with and without gyro and magnetometer data in the read.
//
// The real drivers run against the fake chips on the timed fake bus, so the
// numbers are the bits the driver actually puts on the wire (counted by the
// bus) converted to time at the SCL rate, plus an optional fixed cost per
// transfer for the kernel and adapter (--overhead-us, not measured here).
// From them: the highest pair rate the bus sustains, and whether the bus or
// the chip (accelerometer output 1 kHz, PS-MPU-9150A 6.2 / RM 4.2) limits it.
//
//   omega_bus_bench [--pairs N] [--overhead-us X] [--live-pairs N]
//                   [--fifo-period-ms P] [--fifo-seconds S] [--stall-ms T]
//
// The second table is the FIFO mode: both chips sample on their own clocks
// into their FIFOs and a reader drains them every P ms (FIFO_COUNT, then
// what it counted in turns of 16 frames per chip, as FifoAcquisition
// does), with one health check per chip
// per wake-up. It gives the bus occupancy, the wake-ups per pair, the
// samples lost with one stall of T ms injected into the reader (none may
// be), how long the FIFO's depth lasts at the rate, and the longest stall
// the reader survives without a loss (found by trying each millisecond).
//
// --live-pairs repeats the 400 kHz gyro case on the real monotonic clock and
// compares the elapsed time with the model, showing the simulated daemon's
// bus really takes bus time.
#include <sys/prctl.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "clock/clock.hpp"
#include "i2c/fake_i2c_bus.hpp"
#include "i2c/i2c_timing.hpp"
#include "mpu9150/fake_mpu9150.hpp"
#include "mpu9150/mpu9150.hpp"
#include "mpu9150/mpu9150_registers.hpp"

namespace {

using namespace omega;

class StillSource final : public ImuSignalSource {
 public:
  ImuSample sample(MonoNs t) override {
    ImuSample s;
    s.accel_mps2 = Vec3(1e-9 * static_cast<double>(t % 1'000'000'000), 0.0, kStandardGravity);
    s.temperature_c = 25.0;
    return s;
  }
};

struct Variant {
  const char* name;
  bool gyro;
  bool magnetometer;
};

constexpr Variant kVariants[] = {
    {"accel+temp (8 B)", false, false},
    {"accel+temp+gyro (14 B)", true, false},
    {"accel+temp+gyro+mag (22 B)", true, true},
};

struct Result {
  std::uint64_t bits_per_pair = 0;
  std::uint64_t transfers_per_pair = 0;
  double wire_us_per_pair = 0.0;   ///< from the bus's bit count
  double clock_us_per_pair = 0.0;  ///< clock time the loop took (same, plus overheads)
};

Mpu9150Config config_for(const Variant& v, std::uint8_t address) {
  Mpu9150Config c;
  c.address = address;
  c.dlpf_cfg = 1;
  c.sample_rate_div = 0;  // 1 kHz: the chip as fast as the accelerometer goes
  c.read_gyro = v.gyro;
  c.magnetometer = v.magnetometer;
  return c;
}

/// Brings two chips up on one bus and times `pairs` cycles of
/// read(a), read(b), service(a), service(b).
Result measure(Clock& clock, FakeBusTiming timing, const Variant& v, int pairs) {
  StillSource source;
  FakeI2cBus bus(clock, timing, "bench bus");
  FakeMpu9150 chip_a(clock, &source, FakeMpu9150Options{});
  FakeMpu9150 chip_b(clock, &source, FakeMpu9150Options{});
  bus.attach(mpu9150::kAddressAd0Low, chip_a);
  bus.attach(mpu9150::kAddressAd0High, chip_b);
  Mpu9150 a(bus, clock, config_for(v, mpu9150::kAddressAd0Low));
  Mpu9150 b(bus, clock, config_for(v, mpu9150::kAddressAd0High));
  for (Mpu9150* imu : {&a, &b}) {
    if (const BringUpResult r = imu->bring_up(); !r.ok()) {
      std::fprintf(stderr, "bring-up failed: %s\n", r.message.c_str());
      std::exit(1);
    }
  }
  bus.reset_counters();
  const MonoNs start = clock.now();
  for (int i = 0; i < pairs; ++i) {
    SensorRead ra;
    SensorRead rb;
    if (a.read(ra) == SensorReadStatus::kFailed || b.read(rb) == SensorReadStatus::kFailed) {
      std::fprintf(stderr, "read failed\n");
      std::exit(1);
    }
    a.service();
    b.service();
  }
  const MonoNs elapsed = clock.now() - start;
  Result r;
  const FakeBusCounters& c = bus.counters();
  r.bits_per_pair = c.bits / static_cast<std::uint64_t>(pairs);
  r.transfers_per_pair = c.transfers / static_cast<std::uint64_t>(pairs);
  r.wire_us_per_pair = static_cast<double>(c.bits) / pairs / timing.scl_hz * 1e6;
  r.clock_us_per_pair = static_cast<double>(elapsed) / pairs / 1e3;
  return r;
}

struct FifoResult {
  double bits_per_s = 0.0;
  double transfers_per_s = 0.0;
  double occupancy = 0.0;  ///< bus time over elapsed time
  std::uint64_t frames = 0;
  std::uint64_t samples = 0;  ///< taken by the chips while drained
};

/// Two chips at `div` in FIFO mode, drained every `period_ns` for `seconds`,
/// with one reader stall of `stall_ns` half-way.
FifoResult measure_fifo(FakeBusTiming timing, const Variant& v, bool long_reads, std::uint8_t div,
                        MonoNs period_ns, double seconds, MonoNs stall_ns) {
  ManualClock clock;
  StillSource source;
  FakeI2cBus bus(clock, timing, "bench bus");
  bus.set_long_reads(long_reads);
  FakeMpu9150 chip_a(clock, &source, FakeMpu9150Options{});
  FakeMpu9150 chip_b(clock, &source, FakeMpu9150Options{});
  bus.attach(mpu9150::kAddressAd0Low, chip_a);
  bus.attach(mpu9150::kAddressAd0High, chip_b);
  Mpu9150Config ca = config_for(v, mpu9150::kAddressAd0Low);
  Mpu9150Config cb = config_for(v, mpu9150::kAddressAd0High);
  for (Mpu9150Config* c : {&ca, &cb}) {
    c->fifo = true;
    c->sample_rate_div = div;
  }
  Mpu9150 a(bus, clock, ca);
  Mpu9150 b(bus, clock, cb);
  for (Mpu9150* imu : {&a, &b}) {
    if (const BringUpResult r = imu->bring_up(); !r.ok()) {
      std::fprintf(stderr, "bring-up failed: %s\n", r.message.c_str());
      std::exit(1);
    }
  }
  // Both streams start together (bring-up is one chip after the other).
  for (Mpu9150* imu : {&a, &b}) (void)imu->restart_fifo();
  bus.reset_counters();
  const std::uint64_t taken_a = chip_a.samples_taken();
  const std::uint64_t taken_b = chip_b.samples_taken();
  std::vector<SensorRead> out(mpu9150::kFifoBytes / 6);
  FifoResult r;
  const MonoNs start = clock.now();
  const MonoNs end = start + static_cast<MonoNs>(seconds * 1e9);
  bool stalled = false;
  while (clock.now() < end) {
    const MonoNs wake = clock.now();
    // As FifoAcquisition reads: each chip counted, then what was counted
    // drained in turns of kFifoTurnFrames, alternating between them.
    const std::size_t turn = kFifoTurnFrames;
    bool first = true;
    for (bool more = true; more; first = false) {
      more = false;
      for (Mpu9150* imu : {&a, &b}) {
        const std::span<SensorRead> chunk(out.data(), turn);
        const FifoDrain d = first ? imu->read_fifo(chunk) : imu->read_fifo_counted(chunk);
        r.frames += d.frames;
        more = more || d.frames_left > 0;
      }
    }
    for (Mpu9150* imu : {&a, &b}) imu->service();
    MonoNs next = wake + period_ns;
    if (!stalled && next - start > (end - start) / 2) {
      next += stall_ns;
      stalled = true;
    }
    clock.sleep_until(next);
  }
  const double elapsed = static_cast<double>(clock.now() - start);
  const FakeBusCounters c = bus.counters();
  // Stop both chips' clocks (SLEEP), then drain what the last wake-up left:
  // queued is not lost.
  for (const std::uint8_t address : {mpu9150::kAddressAd0Low, mpu9150::kAddressAd0High}) {
    (void)bus.write_byte(address, mpu9150::kRegPwrMgmt1,
                         mpu9150::kPwrMgmt1Sleep | mpu9150::kClkselPllGyroX);
  }
  for (Mpu9150* imu : {&a, &b}) r.frames += imu->read_fifo(out).frames;
  r.bits_per_s = static_cast<double>(c.bits) / elapsed * 1e9;
  r.transfers_per_s = static_cast<double>(c.transfers) / elapsed * 1e9;
  r.occupancy = static_cast<double>(c.busy_ns) / elapsed;
  r.samples = chip_a.samples_taken() - taken_a + chip_b.samples_taken() - taken_b;
  return r;
}

/// Bytes per FIFO frame and the longest reader stall its depth survives at
/// `rate_hz`: the driver resets a FIFO that cannot take one more frame.
double longest_stall_ms(const Variant& v, double rate_hz) {
  Mpu9150Config c = config_for(v, mpu9150::kAddressAd0Low);
  c.fifo = true;
  const std::size_t frame = plan_configuration(c).fifo_frame_bytes;
  const auto frames = static_cast<double>((mpu9150::kFifoBytes - frame) / frame);
  return frames / rate_hz * 1e3;
}

void print_fifo_table(MonoNs overhead_ns, double period_ms, double seconds, double stall_ms) {
  const auto period_ns = static_cast<MonoNs>(period_ms * 1e6);
  const auto stall_ns = static_cast<MonoNs>(stall_ms * 1e6);
  std::printf(
      "\n# FIFO mode, two chips on one 400 kHz bus, drained every %.1f ms for %.0f s, one %.0f ms "
      "reader stall\n",
      period_ms, seconds, stall_ms);
  std::printf("%-28s %-6s %6s %8s %8s %6s %14s %6s %10s %13s\n", "frame", "reads", "rate", "kbit/s",
              "xfers/s", "busy", "wake-ups/pair", "lost", "FIFO holds", "longest stall");
  for (const Variant& v : kVariants) {
    for (const bool long_reads : {true, false}) {
      // The fastest divider of 1 kHz whose drains keep the bus under 90 %.
      for (std::uint8_t div = 0; div < 8; ++div) {
        const FifoResult r = measure_fifo(FakeBusTiming{400'000, overhead_ns}, v, long_reads, div,
                                          period_ns, seconds, stall_ns);
        if (r.occupancy > 0.9 && div + 1 < 8) continue;
        const double rate = mpu9150::kAccelOutputRateHz / (1.0 + div);
        // The longest reader stall that loses nothing, to the millisecond.
        int survived_ms = 0;
        while (survived_ms < 1000 && [&] {
          const FifoResult s =
              measure_fifo(FakeBusTiming{400'000, overhead_ns}, v, long_reads, div, period_ns, 2.0,
                           static_cast<MonoNs>(survived_ms + 1) * 1'000'000);
          return s.samples == s.frames;
        }()) {
          ++survived_ms;
        }
        const double pairs_per_s = rate;
        const double wakes_per_pair = 1e3 / period_ms / pairs_per_s;
        std::printf("%-28s %-6s %4.0f Hz %8.1f %8.0f %5.0f%% %14.3f %6lld %7.0f ms %10d ms\n",
                    v.name, long_reads ? "plain" : "smbus", rate, r.bits_per_s / 1e3,
                    r.transfers_per_s, 100.0 * r.occupancy, wakes_per_pair,
                    static_cast<long long>(r.samples) - static_cast<long long>(r.frames),
                    longest_stall_ms(v, rate), survived_ms);
        break;
      }
    }
  }
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"I2C bus budget of one MPU-9150 sample pair"};
  int pairs = 10'000;
  double overhead_us = 0.0;
  int live_pairs = 2'000;
  app.add_option("--pairs", pairs, "pairs simulated per case (manual clock)")
      ->check(CLI::PositiveNumber);
  app.add_option("--overhead-us", overhead_us,
                 "fixed cost per transfer (kernel, adapter), microseconds")
      ->check(CLI::NonNegativeNumber);
  app.add_option("--live-pairs", live_pairs, "pairs run on the monotonic clock (0: skip)")
      ->check(CLI::NonNegativeNumber);
  double fifo_period_ms = 5.0;
  double fifo_seconds = 10.0;
  double stall_ms = 50.0;
  app.add_option("--fifo-period-ms", fifo_period_ms, "FIFO mode: the reader's period")
      ->check(CLI::PositiveNumber);
  app.add_option("--fifo-seconds", fifo_seconds, "FIFO mode: simulated seconds per case")
      ->check(CLI::PositiveNumber);
  app.add_option("--stall-ms", stall_ms, "FIFO mode: one reader stall injected per case")
      ->check(CLI::NonNegativeNumber);
  CLI11_PARSE(app, argc, argv);

  const std::uint32_t speeds[] = {100'000, 400'000};
  const auto overhead_ns = static_cast<MonoNs>(overhead_us * 1e3);
  constexpr double kChipCeilingHz = mpu9150::kAccelOutputRateHz;

  std::printf("# I2C bus budget per pair: 2 block reads + 2 one-register health checks\n");
  std::printf("# frame bits: block read = %u + 9*n, register read = %u, register write = %u\n",
              i2c_timing::read_block_bits(0), i2c_timing::read_byte_bits(),
              i2c_timing::write_byte_bits());
  std::printf("# overhead per transfer: %.1f us; %d pairs per case\n\n", overhead_us, pairs);
  std::printf("%-28s %7s %6s %5s %9s %9s %11s %11s  %s\n", "read", "SCL", "bits", "xfers",
              "wire us", "pair us", "max pairs/s", "chip rate", "limit at a 1 kHz chip rate");
  for (const std::uint32_t hz : speeds) {
    for (const Variant& v : kVariants) {
      ManualClock clock;
      const Result r = measure(clock, FakeBusTiming{hz, overhead_ns}, v, pairs);
      const double max_rate = 1e6 / r.clock_us_per_pair;
      const double utilisation = kChipCeilingHz / max_rate;
      char limit[96];
      if (max_rate >= kChipCeilingHz) {
        std::snprintf(limit, sizeof limit, "chip (bus %.0f%% busy at 1 kHz)", 100.0 * utilisation);
      } else {
        std::snprintf(limit, sizeof limit, "BUS (1 kHz needs %.0f%% of it)", 100.0 * utilisation);
      }
      // The chip offers 1 kHz / (1 + SMPLRT_DIV) with the DLPF on: the fastest that fits.
      const double div = std::max(0.0, std::ceil(kChipCeilingHz / max_rate - 1.0 - 1e-9));
      const double chip_rate = kChipCeilingHz / (1.0 + div);
      std::printf("%-28s %4u kHz %6llu %5llu %9.1f %9.1f %11.0f %8.1f Hz %s\n", v.name, hz / 1000,
                  static_cast<unsigned long long>(r.bits_per_pair),
                  static_cast<unsigned long long>(r.transfers_per_pair), r.wire_us_per_pair,
                  r.clock_us_per_pair, max_rate, chip_rate, limit);
    }
  }

  print_fifo_table(overhead_ns, fifo_period_ms, fifo_seconds, stall_ms);

  if (live_pairs > 0) {
    // The same loop on CLOCK_MONOTONIC: each transfer really sleeps its bus
    // time. The default 50 us timer slack would dominate 100 us sleeps.
    prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
    MonotonicClock mono;
    const Variant& v = kVariants[1];
    const FakeBusTiming timing{400'000, overhead_ns};
    ManualClock model_clock;
    const Result model = measure(model_clock, timing, v, live_pairs);
    const Result live = measure(mono, timing, v, live_pairs);
    std::printf("\n# live check, %s at 400 kHz, %d pairs on the monotonic clock:\n", v.name,
                live_pairs);
    std::printf("model %.1f us/pair, live %.1f us/pair, live/model %.3f\n", model.clock_us_per_pair,
                live.clock_us_per_pair, live.clock_us_per_pair / model.clock_us_per_pair);
  }
  return 0;
}
