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
//
// --live-pairs repeats the 400 kHz gyro case on the real monotonic clock and
// compares the elapsed time with the model, showing the simulated daemon's
// bus really takes bus time.
#include <sys/prctl.h>

#include <CLI/CLI.hpp>
#include <cmath>
#include <cstdio>
#include <memory>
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
  CLI11_PARSE(app, argc, argv);

  const Variant variants[] = {
      {"accel+temp (8 B)", false, false},
      {"accel+temp+gyro (14 B)", true, false},
      {"accel+temp+gyro+mag (22 B)", true, true},
  };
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
    for (const Variant& v : variants) {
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

  if (live_pairs > 0) {
    // The same loop on CLOCK_MONOTONIC: each transfer really sleeps its bus
    // time. The default 50 us timer slack would dominate 100 us sleeps.
    prctl(PR_SET_TIMERSLACK, 1UL, 0UL, 0UL, 0UL);
    MonotonicClock mono;
    const Variant& v = variants[1];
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
