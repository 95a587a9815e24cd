// The consistency monitor on its own: quiet on innovations that match their
// variance, firing on ones that do not, and not on one outlier.
#include "consistency_monitor.hpp"

#include <gtest/gtest.h>

namespace omega {
namespace {

TEST(ConsistencyMonitor, ProvesOnConsistentInnovationsAndFiresOnInconsistentOnes) {
  ConsistencyMonitor monitor(20);
  // Wilson-Hilferty at z = 6 for 20 degrees of freedom gives 85.2; the
  // exact chi-square 1e-9 quantile is 83.5.
  EXPECT_NEAR(monitor.threshold(), 83.5, 0.05 * 83.5);
  for (int k = 0; k < 19; ++k) EXPECT_FALSE(monitor.add(1.0));
  EXPECT_FALSE(monitor.proven()) << "not before a whole window";
  EXPECT_FALSE(monitor.add(1.0));
  EXPECT_TRUE(monitor.proven());

  // One knock (clipped) does not fire it; a run of NIS 5 (variance five
  // times what the filter thinks) does, within one window.
  EXPECT_FALSE(monitor.add(1e6));
  int fired_after = 0;
  for (int k = 1; k <= 20 && fired_after == 0; ++k) {
    if (monitor.add(5.0)) fired_after = k;
  }
  EXPECT_GT(fired_after, 5);
  EXPECT_LE(fired_after, 20);

  monitor.reset();
  EXPECT_FALSE(monitor.proven());
  EXPECT_EQ(ConsistencyMonitor(3).window(), 8) << "clamped to at least 8 updates";
  EXPECT_EQ(ConsistencyMonitor(1000).window(), ConsistencyMonitor::kMaxWindow);
}

}  // namespace
}  // namespace omega
