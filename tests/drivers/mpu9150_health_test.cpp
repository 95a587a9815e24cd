// Health checks and recovery inside service(): a chip reset mid-run, NACK
// storms, timeouts, stale data, and shutdown.
#include <gtest/gtest.h>

#include "mpu9150_test_support.hpp"

namespace omega {
namespace {

using test::LoopStats;
using test::run_cycles;

constexpr MonoNs kCycle = 2'000'000;  // the loop at the chip's 500 Hz

struct HealthRig {
  explicit HealthRig(Mpu9150Config c = {})
      : chip(clock, &source, FakeMpu9150Options{}), imu(bus, clock, c) {
    bus.attach(0x68, chip);
  }
  ManualClock clock;
  FakeI2cBus bus{clock, FakeBusTiming::fast_mode(), "/dev/i2c-1"};
  test::RampSource source;
  FakeMpu9150 chip;
  Mpu9150 imu;
};

TEST(Mpu9150Health, RegisterTableCoversEveryConfigurationWrite) {
  const Mpu9150Plan plan = plan_configuration(Mpu9150Config{});
  ASSERT_EQ(plan.check_count, plan.write_count);
  for (std::size_t i = 0; i < plan.write_count; ++i) {
    EXPECT_EQ(plan.checks[i].reg, plan.writes[i].reg);
    EXPECT_TRUE(plan.checks[i].matches(plan.writes[i].value))
        << "register " << int(plan.writes[i].reg);
  }
  // After a reset PWR_MGMT_1 reads 0x40 (SLEEP): the table must reject it.
  EXPECT_EQ(plan.checks[0].reg, 0x6B);
  EXPECT_FALSE(plan.checks[0].matches(0x40));
  // INT_PIN_CFG with bypass would expose the AK8975 on the main bus.
  const RegisterCheck* pin = nullptr;
  for (const RegisterCheck& c : plan.check_list()) {
    if (c.reg == 0x37) pin = &c;
  }
  ASSERT_NE(pin, nullptr);
  EXPECT_TRUE(pin->matches(0x00));
  EXPECT_FALSE(pin->matches(0x02));
}

TEST(Mpu9150Health, ChipResetMidRunIsNoticedAndReconfigured) {
  HealthRig rig;
  ASSERT_TRUE(rig.imu.bring_up().ok()) << rig.imu.last_error();
  const std::size_t checks = rig.imu.plan().check_count;
  LoopStats before = run_cycles(rig.imu, rig.clock, 100, kCycle);
  EXPECT_EQ(before.ok, 100u);
  EXPECT_EQ(rig.imu.counters().bad_registers, 0u);
  EXPECT_EQ(rig.imu.counters().register_checks, 100u);  // one per service()

  rig.chip.brown_out();  // every register back to its reset value
  const MonoNs brown_out_at = rig.clock.now();
  // Noticed within one pass over the table.
  int cycles_to_notice = 0;
  while (rig.imu.healthy() && cycles_to_notice < 100) {
    run_cycles(rig.imu, rig.clock, 1, kCycle);
    ++cycles_to_notice;
  }
  EXPECT_LE(cycles_to_notice, static_cast<int>(checks));
  EXPECT_EQ(rig.imu.counters().bad_registers, 1u);
  // The first register of the table that differs from its reset value names it.
  EXPECT_NE(rig.imu.last_error().find("SMPLRT_DIV (0x19) at 0x68 on /dev/i2c-1 reads 0x00"),
            std::string_view::npos)
      << rig.imu.last_error();
  EXPECT_NE(rig.imu.last_error().find("brown-out or reset"), std::string_view::npos);

  // Recovery runs in bounded steps: no service() call blocks for the reset wait.
  MonoNs recovered_at = 0;
  LoopStats during;
  for (int i = 0; i < 200 && recovered_at == 0; ++i) {
    const LoopStats one = run_cycles(rig.imu, rig.clock, 1, kCycle);
    during.not_ready += one.not_ready;
    during.failed += one.failed;
    during.longest_service_ns = std::max(during.longest_service_ns, one.longest_service_ns);
    if (one.recovered == 1) recovered_at = rig.clock.now();
  }
  ASSERT_NE(recovered_at, 0) << "never recovered: " << rig.imu.last_error();
  EXPECT_LT(during.longest_service_ns, 200'000) << "service() must not block";
  EXPECT_EQ(during.failed, 0u);
  // 100 ms reset wait + configure/verify steps (one per cycle) + 60 ms start-up.
  const MonoNs outage = recovered_at - brown_out_at;
  EXPECT_GT(outage, 160'000'000);
  EXPECT_LT(outage, 230'000'000);

  EXPECT_EQ(rig.imu.counters().resets, 2u);
  EXPECT_EQ(rig.imu.counters().recoveries, 1u);
  EXPECT_TRUE(rig.imu.healthy());
  EXPECT_EQ(rig.chip.peek_register(0x6B), 0x01);
  EXPECT_EQ(rig.chip.peek_register(0x1A), 0x0A);
  EXPECT_EQ(rig.chip.peek_register(0x19), 0x01);
  const LoopStats after = run_cycles(rig.imu, rig.clock, 50, kCycle);
  EXPECT_EQ(after.ok, 50u);
  EXPECT_EQ(after.recovered, 0u);  // reported once only
  EXPECT_EQ(rig.imu.counters().bad_registers, 1u);
}

TEST(Mpu9150Health, NackStormRaisesCountersAndRecoversWhenItStops) {
  // A noise-free constant signal repeats itself, which a real chip never
  // does: without this every read after the third would be stale.
  Mpu9150Config config;
  config.repeats_before_stale = 0;
  HealthRig rig(config);
  ASSERT_TRUE(rig.imu.bring_up().ok());
  run_cycles(rig.imu, rig.clock, 10, kCycle);
  const std::uint64_t transfers_before = rig.bus.transfers_to(0x68);

  rig.bus.nack_address(0x68);                                            // until cleared
  const LoopStats storm = run_cycles(rig.imu, rig.clock, 1000, kCycle);  // 2 s
  // The first 8 reads fail (config.failed_transfers_before_reset), then the
  // driver stops reading and retries DEVICE_RESET with growing back-off.
  EXPECT_EQ(storm.failed, 4u);
  EXPECT_EQ(storm.not_ready, 996u);
  EXPECT_FALSE(rig.imu.healthy());
  const std::uint64_t bad = rig.imu.counters().bad_transfers;
  EXPECT_GE(bad, 8u);
  // Back-off keeps the dead address from hogging the shared bus.
  const std::uint64_t storm_transfers = rig.bus.transfers_to(0x68) - transfers_before;
  EXPECT_LT(storm_transfers, 60u);
  EXPECT_EQ(storm_transfers, bad);
  EXPECT_NE(rig.imu.last_error().find("no device at 0x68 on /dev/i2c-1 (NACK)"),
            std::string_view::npos)
      << rig.imu.last_error();

  rig.bus.clear_faults();
  const LoopStats after = run_cycles(rig.imu, rig.clock, 1000, kCycle);  // back-off <= 1 s
  EXPECT_EQ(after.recovered, 1u);
  EXPECT_GT(after.ok, 400u);
  EXPECT_TRUE(rig.imu.healthy());
  EXPECT_EQ(rig.imu.counters().recoveries, 1u);
  EXPECT_EQ(rig.imu.counters().bad_transfers, bad);  // nothing failed after the storm
  EXPECT_EQ(rig.chip.peek_register(0x6B), 0x01);
}

TEST(Mpu9150Health, ShortGlitchDoesNotResetTheChip) {
  HealthRig rig;
  ASSERT_TRUE(rig.imu.bring_up().ok());
  rig.bus.nack_address(0x68, 5);  // fewer than failed_transfers_before_reset in a row
  const LoopStats s = run_cycles(rig.imu, rig.clock, 100, kCycle);
  EXPECT_EQ(rig.imu.counters().bad_transfers, 5u);
  EXPECT_EQ(rig.imu.counters().resets, 1u);  // only bring-up's
  EXPECT_TRUE(rig.imu.healthy());
  EXPECT_EQ(s.failed + s.ok, 100u);
}

TEST(Mpu9150Health, RunOfTimeoutsLeadsThroughResetToo) {
  HealthRig rig;
  ASSERT_TRUE(rig.imu.bring_up().ok());
  rig.bus.timeout(0x68, 8, 100'000);
  run_cycles(rig.imu, rig.clock, 300, kCycle);
  EXPECT_EQ(rig.imu.counters().bad_transfers, 8u);
  EXPECT_EQ(rig.imu.counters().resets, 2u);
  EXPECT_EQ(rig.imu.counters().recoveries, 1u);
  EXPECT_TRUE(rig.imu.healthy());
}

TEST(Mpu9150Health, VanishedChipThatReturnsPowerCycledIsReconfigured) {
  HealthRig rig;
  ASSERT_TRUE(rig.imu.bring_up().ok());
  rig.bus.vanish(0x68);
  run_cycles(rig.imu, rig.clock, 250, kCycle);
  EXPECT_FALSE(rig.imu.healthy());
  rig.bus.reappear(0x68, true);
  run_cycles(rig.imu, rig.clock, 800, kCycle);
  EXPECT_TRUE(rig.imu.healthy());
  EXPECT_EQ(rig.imu.counters().recoveries, 1u);
  EXPECT_EQ(rig.chip.peek_register(0x6B), 0x01);
}

TEST(Mpu9150Health, StaleDataIsCountedAsDataReadyMisses) {
  HealthRig rig;
  ASSERT_TRUE(rig.imu.bring_up().ok());
  run_cycles(rig.imu, rig.clock, 100, kCycle);
  EXPECT_EQ(rig.imu.counters().data_ready_misses, 0u);
  rig.chip.set_stuck_output(true);
  const LoopStats stuck = run_cycles(rig.imu, rig.clock, 100, kCycle);
  // The first read still sees the sample taken just before the fault; the
  // next 99 are byte-identical. From the third repeat on (the default
  // repeats_before_stale) none is passed on as new data.
  EXPECT_EQ(rig.imu.counters().data_ready_misses, 99u);
  EXPECT_EQ(stuck.stale, 97u);
  EXPECT_EQ(stuck.ok, 3u);
  rig.chip.set_stuck_output(false);
  // Data again from the chip's next sample on.
  const LoopStats after = run_cycles(rig.imu, rig.clock, 10, kCycle);
  EXPECT_GE(after.ok, 9u);
  EXPECT_EQ(after.ok + after.stale, 10u);
}

TEST(Mpu9150Health, DataReadyCheckCountsReadsFasterThanTheChip) {
  Mpu9150Config config;
  config.data_ready_check = true;  // read INT_STATUS with the sample
  HealthRig rig(config);
  ASSERT_TRUE(rig.imu.bring_up().ok());
  EXPECT_EQ(rig.imu.plan().block_first, 0x3A);
  EXPECT_EQ(rig.imu.plan().block_length, 15u);
  run_cycles(rig.imu, rig.clock, 100, kCycle);
  // At the chip's own rate every read finds a new sample.
  EXPECT_EQ(rig.imu.counters().data_ready_misses, 0u);
  // Reading at 1 kHz a chip sampling at 500 Hz: every other read finds
  // nothing new, and says so rather than passing the old sample on as new.
  const LoopStats fast = run_cycles(rig.imu, rig.clock, 1000, kCycle / 2);
  EXPECT_NEAR(static_cast<double>(fast.stale), 500.0, 1.0);
  EXPECT_EQ(fast.ok + fast.stale, 1000u);
  EXPECT_NEAR(static_cast<double>(rig.imu.counters().data_ready_misses), 500.0, 1.0);
}

TEST(Mpu9150Health, PutToSleepStopsTheChip) {
  Mpu9150Config config;
  config.magnetometer = true;
  HealthRig rig(config);
  ASSERT_TRUE(rig.imu.bring_up().ok()) << rig.imu.last_error();
  run_cycles(rig.imu, rig.clock, 50, kCycle);
  rig.imu.put_to_sleep();
  EXPECT_EQ(rig.imu.state(), Mpu9150State::kAsleep);
  EXPECT_EQ(rig.chip.peek_register(0x6B), 0x41);      // SLEEP | CLKSEL 1
  EXPECT_EQ(rig.chip.peek_register(0x6A) & 0x20, 0);  // I2C master off
  const std::uint64_t samples = rig.chip.samples_taken();
  const std::uint64_t measurements = rig.chip.magnetometer().measurements();
  rig.clock.advance(1'000'000'000);
  EXPECT_EQ(rig.chip.samples_taken(), samples);
  EXPECT_EQ(rig.chip.magnetometer().measurements(), measurements);
  SensorRead r;
  EXPECT_EQ(rig.imu.read(r), SensorReadStatus::kNotReady);
  rig.imu.service();  // nothing to do while asleep
  EXPECT_EQ(rig.chip.peek_register(0x6B), 0x41);
}

}  // namespace
}  // namespace omega
