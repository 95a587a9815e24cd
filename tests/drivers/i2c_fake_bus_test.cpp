#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "clock/clock.hpp"
#include "i2c/fake_i2c_bus.hpp"
#include "i2c/i2c_timing.hpp"

namespace omega {
namespace {

/// A plain register file that records when it was touched.
class RegisterFile final : public FakeI2cDevice {
 public:
  explicit RegisterFile(Clock& clock) : clock_(clock) {
    for (std::size_t i = 0; i < regs.size(); ++i) regs[i] = static_cast<std::uint8_t>(i);
  }
  bool write_register(std::uint8_t reg, std::uint8_t value) noexcept override {
    regs[reg] = value;
    touched_ns = clock_.now();
    return accept_writes;
  }
  std::uint8_t read_register(std::uint8_t reg) noexcept override {
    touched_ns = clock_.now();
    return regs[reg];
  }
  void power_on_reset() noexcept override { ++power_ups; }
  FakeI2cDevice* pass_through(std::uint8_t address) noexcept override {
    return address == passes_address ? passes_to : nullptr;
  }

  std::array<std::uint8_t, 256> regs{};
  MonoNs touched_ns = 0;
  bool accept_writes = true;
  int power_ups = 0;
  std::uint8_t passes_address = 0xFF;
  FakeI2cDevice* passes_to = nullptr;

 private:
  Clock& clock_;
};

class FakeBusTest : public ::testing::Test {
 protected:
  ManualClock clock;
  FakeI2cBus bus{clock, FakeBusTiming::standard_mode(), "/dev/i2c-1"};
  RegisterFile device{clock};
  void SetUp() override { bus.attach(0x68, device); }
};

TEST(I2cTiming, BitCountsFollowTheFrameFormat) {
  // S + (addr+W) + reg + data + P + bus free
  EXPECT_EQ(i2c_timing::write_byte_bits(), 1u + 9u + 9u + 9u + 1u + 1u);
  // S + (addr+W) + reg + Sr + (addr+R) + n*9 + P + bus free
  EXPECT_EQ(i2c_timing::read_block_bits(1), 1u + 9u + 9u + 1u + 9u + 9u + 1u + 1u);
  EXPECT_EQ(i2c_timing::read_block_bits(14), 31u + 14u * 9u);
  EXPECT_EQ(i2c_timing::read_block_bits(22), 31u + 22u * 9u);
}

TEST_F(FakeBusTest, TransfersTakeTheirBitTimeAt100kHz) {
  const MonoNs t0 = clock.now();
  ASSERT_EQ(bus.write_byte(0x68, 0x10, 0xAB), I2cStatus::kOk);
  EXPECT_EQ(clock.now() - t0, 30 * 10'000);  // 30 bits of 10 us
  EXPECT_EQ(device.regs[0x10], 0xAB);

  const MonoNs t1 = clock.now();
  std::uint8_t value = 0;
  ASSERT_EQ(bus.read_byte(0x68, 0x10, value), I2cStatus::kOk);
  EXPECT_EQ(value, 0xAB);
  EXPECT_EQ(clock.now() - t1, 40 * 10'000);

  const MonoNs t2 = clock.now();
  std::array<std::uint8_t, 14> block{};
  ASSERT_EQ(bus.read_block(0x68, 0x3B, block), I2cStatus::kOk);
  EXPECT_EQ(clock.now() - t2, 157 * 10'000);
  // The device is read when its data phase starts: after 29 header bits.
  EXPECT_EQ(device.touched_ns - t2, 29 * 10'000);
  for (std::size_t i = 0; i < block.size(); ++i) EXPECT_EQ(block[i], 0x3B + i);

  EXPECT_EQ(bus.counters().transfers, 3u);
  EXPECT_EQ(bus.counters().bits, 30u + 40u + 157u);
  EXPECT_EQ(bus.counters().data_bytes, 1u + 1u + 14u);
  EXPECT_EQ(bus.counters().busy_ns, (30 + 40 + 157) * 10'000);
}

TEST_F(FakeBusTest, FastModeIsFourTimesFasterAndOverheadAdds) {
  bus.set_timing(FakeBusTiming::fast_mode());
  std::array<std::uint8_t, 14> block{};
  MonoNs t0 = clock.now();
  ASSERT_EQ(bus.read_block(0x68, 0x3B, block), I2cStatus::kOk);
  EXPECT_EQ(clock.now() - t0, 157 * 2'500);  // 392.5 us

  bus.set_timing(FakeBusTiming{400'000, 50'000});
  t0 = clock.now();
  ASSERT_EQ(bus.read_block(0x68, 0x3B, block), I2cStatus::kOk);
  EXPECT_EQ(clock.now() - t0, 157 * 2'500 + 50'000);
}

TEST_F(FakeBusTest, InstantTimingTakesNoTime) {
  bus.set_timing(FakeBusTiming::instant());
  const MonoNs t0 = clock.now();
  std::uint8_t v = 0;
  ASSERT_EQ(bus.read_byte(0x68, 0x01, v), I2cStatus::kOk);
  EXPECT_EQ(clock.now(), t0);
}

TEST_F(FakeBusTest, UnknownAddressNacksAfterTheAddressByte) {
  std::uint8_t v = 0x55;
  const MonoNs t0 = clock.now();
  EXPECT_EQ(bus.read_byte(0x69, 0x75, v), I2cStatus::kNack);
  EXPECT_EQ(v, 0x55);  // untouched
  EXPECT_EQ(clock.now() - t0, (1 + 9 + 1 + 1) * 10'000);
  EXPECT_EQ(bus.counters().nacks, 1u);
  EXPECT_EQ(bus.transfers_to(0x69), 1u);
}

TEST_F(FakeBusTest, InvalidArgumentsAreRejectedWithoutBusTime) {
  std::array<std::uint8_t, 33> too_long{};
  const MonoNs t0 = clock.now();
  EXPECT_EQ(bus.read_block(0x68, 0, too_long), I2cStatus::kInvalidArgument);
  EXPECT_EQ(bus.read_block(0x68, 0, std::span<std::uint8_t>{}), I2cStatus::kInvalidArgument);
  EXPECT_EQ(bus.write_byte(0x80, 0, 0), I2cStatus::kInvalidArgument);
  EXPECT_EQ(clock.now(), t0);
}

TEST_F(FakeBusTest, NackOnOneAddressForNTransfersThenRecovers) {
  RegisterFile other{clock};
  bus.attach(0x69, other);
  bus.nack_address(0x68, 3);
  std::uint8_t v = 0;
  for (int i = 0; i < 3; ++i) EXPECT_EQ(bus.read_byte(0x68, 0x01, v), I2cStatus::kNack);
  EXPECT_EQ(bus.read_byte(0x69, 0x01, v), I2cStatus::kOk);  // the other chip is fine
  EXPECT_EQ(bus.read_byte(0x68, 0x01, v), I2cStatus::kOk);
  EXPECT_EQ(bus.counters().nacks, 3u);
}

TEST_F(FakeBusTest, NackUntilClearedLastsUntilClearFaults) {
  bus.nack_address(0x68);
  std::uint8_t v = 0;
  for (int i = 0; i < 100; ++i) ASSERT_EQ(bus.read_byte(0x68, 0x01, v), I2cStatus::kNack);
  bus.clear_faults();
  EXPECT_EQ(bus.read_byte(0x68, 0x01, v), I2cStatus::kOk);
}

TEST_F(FakeBusTest, MidTransferNackWritesNothing) {
  bus.nack_mid_transfer(0x68, 1);
  const MonoNs t0 = clock.now();
  EXPECT_EQ(bus.write_byte(0x68, 0x20, 0xEE), I2cStatus::kNack);
  EXPECT_EQ(clock.now() - t0, (1 + 9 + 9 + 1 + 1) * 10'000);  // address ACKed, register NACKed
  EXPECT_EQ(device.regs[0x20], 0x20);
  EXPECT_EQ(bus.write_byte(0x68, 0x20, 0xEE), I2cStatus::kOk);
  EXPECT_EQ(device.regs[0x20], 0xEE);
}

TEST_F(FakeBusTest, DataByteNackFromTheDeviceIsReported) {
  device.accept_writes = false;
  EXPECT_EQ(bus.write_byte(0x68, 0x20, 0x01), I2cStatus::kNack);
  EXPECT_EQ(bus.counters().nacks, 1u);
}

TEST_F(FakeBusTest, TimeoutHoldsTheBusThenFails) {
  bus.timeout(0x68, 2, 25'000'000);
  std::uint8_t v = 0;
  const MonoNs t0 = clock.now();
  EXPECT_EQ(bus.read_byte(0x68, 0x01, v), I2cStatus::kTimeout);
  EXPECT_EQ(clock.now() - t0, 25'000'000);
  EXPECT_EQ(bus.read_byte(0x68, 0x01, v), I2cStatus::kTimeout);
  EXPECT_EQ(bus.read_byte(0x68, 0x01, v), I2cStatus::kOk);
  EXPECT_EQ(bus.counters().timeouts, 2u);
}

TEST_F(FakeBusTest, CorruptedBytesStillReportOk) {
  bus.corrupt(0x68, 1, 0x0F);
  std::array<std::uint8_t, 4> block{};
  EXPECT_EQ(bus.read_block(0x68, 0x40, block), I2cStatus::kOk);
  EXPECT_EQ(block[0], 0x40 ^ 0x0F);
  EXPECT_EQ(block[3], 0x43 ^ 0x0F);
  EXPECT_EQ(bus.counters().corrupted_transfers, 1u);
  EXPECT_EQ(bus.read_block(0x68, 0x40, block), I2cStatus::kOk);
  EXPECT_EQ(block[0], 0x40);
}

TEST_F(FakeBusTest, VanishedDeviceReturnsWithOrWithoutPowerCycle) {
  bus.vanish(0x68);
  std::uint8_t v = 0;
  EXPECT_EQ(bus.read_byte(0x68, 0x01, v), I2cStatus::kNack);
  bus.clear_faults();  // vanish is a fault like the others
  EXPECT_EQ(bus.read_byte(0x68, 0x01, v), I2cStatus::kOk);
  bus.vanish(0x68);
  bus.reappear(0x68, false);
  EXPECT_EQ(device.power_ups, 0);
  bus.vanish(0x68);
  bus.reappear(0x68, true);
  EXPECT_EQ(device.power_ups, 1);
  EXPECT_EQ(bus.read_byte(0x68, 0x01, v), I2cStatus::kOk);
}

TEST_F(FakeBusTest, TwoDevicesPassingOneAddressThroughCollide) {
  RegisterFile behind_a{clock};
  RegisterFile behind_b{clock};
  behind_a.regs[0x00] = 0b1100'1010;
  behind_b.regs[0x00] = 0b1010'0110;
  RegisterFile chip_b{clock};
  bus.attach(0x69, chip_b);
  device.passes_address = 0x0C;
  device.passes_to = &behind_a;
  std::uint8_t v = 0;
  ASSERT_EQ(bus.read_byte(0x0C, 0x00, v), I2cStatus::kOk);
  EXPECT_EQ(v, 0b1100'1010);
  EXPECT_EQ(bus.counters().bypass_collisions, 0u);
  chip_b.passes_address = 0x0C;
  chip_b.passes_to = &behind_b;
  ASSERT_EQ(bus.read_byte(0x0C, 0x00, v), I2cStatus::kOk);
  EXPECT_EQ(v, 0b1000'0010);  // wired AND of both
  EXPECT_EQ(bus.counters().bypass_collisions, 1u);
}

TEST_F(FakeBusTest, LogRecordsTransfersInOrder) {
  bus.enable_log(true);
  std::uint8_t v = 0;
  ASSERT_EQ(bus.write_byte(0x68, 0x6B, 0x80), I2cStatus::kOk);
  EXPECT_EQ(bus.read_byte(0x69, 0x75, v), I2cStatus::kNack);
  ASSERT_EQ(bus.log().size(), 2u);
  EXPECT_EQ(bus.log()[0].kind, FakeTransferKind::kWriteByte);
  EXPECT_EQ(bus.log()[0].reg, 0x6B);
  EXPECT_EQ(bus.log()[0].value, 0x80);
  EXPECT_EQ(bus.log()[1].address, 0x69);
  EXPECT_EQ(bus.log()[1].status, I2cStatus::kNack);
  EXPECT_LT(bus.log()[0].start_ns, bus.log()[1].start_ns);
}

TEST(I2cStatusText, NamesEveryStatus) {
  EXPECT_EQ(to_string(I2cStatus::kNack), "NACK");
  EXPECT_EQ(to_string(I2cStatus::kTimeout), "timeout");
  EXPECT_EQ(to_string(I2cStatus::kOk), "ok");
}

}  // namespace
}  // namespace omega
