#include "clock/clock.hpp"

#include <gtest/gtest.h>

namespace omega {
namespace {

TEST(ManualClock, SleepAdvancesToTheDeadlineAndNeverBack) {
  ManualClock clock(100);
  clock.sleep_until(250);
  EXPECT_EQ(clock.now(), 250);
  clock.sleep_until(200);
  EXPECT_EQ(clock.now(), 250);
  clock.sleep_for(50);
  EXPECT_EQ(clock.now(), 300);
}

TEST(MonotonicClock, AbsoluteSleepReachesItsDeadline) {
  MonotonicClock clock;
  const MonoNs start = clock.now();
  clock.sleep_until(start + 2'000'000);
  EXPECT_GE(clock.now(), start + 2'000'000);
}

}  // namespace
}  // namespace omega
