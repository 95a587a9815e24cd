// The one rule for what is published (services/published): its flag names
// are the protocol's, in docs/protocol.md's order; the pair part of the
// flags can be read back into the pair's own flags; held, gated and
// centripetal pairs publish what docs/protocol.md says.
#include "published/published.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <string>
#include <vector>

namespace omega {
namespace {

/// The flag column of docs/protocol.md's Flags table, in its order. Read by
/// hand: std::regex trips GCC 14's maybe-uninitialized under the sanitizers.
std::vector<std::string> documented_flags() {
  std::ifstream in(std::string(OMEGA_SOURCE_DIR) + "/docs/protocol.md");
  EXPECT_TRUE(in) << "docs/protocol.md not found under " << OMEGA_SOURCE_DIR;
  std::vector<std::string> names;
  bool in_table = false;
  std::string line;
  while (std::getline(in, line)) {
    if (line == "| flag | meaning |") {
      in_table = true;
      continue;
    }
    if (!in_table) continue;
    if (line.rfind("|---", 0) == 0) continue;
    if (line.rfind("| `", 0) != 0) break;
    const std::size_t end = line.find('`', 3);
    if (end == std::string::npos) break;
    names.push_back(line.substr(3, end - 3));
  }
  return names;
}

TEST(Published, FlagNamesAreTheDocumentedOnesInTheirOrder) {
  const std::vector<std::string> documented = documented_flags();
  ASSERT_EQ(documented.size(), static_cast<std::size_t>(kPublishedFlagCount));
  for (int bit = 0; bit < kPublishedFlagCount; ++bit) {
    EXPECT_EQ(published_flag_name(bit), documented[static_cast<std::size_t>(bit)]) << bit;
    const auto named = published_flag_named(documented[static_cast<std::size_t>(bit)]);
    ASSERT_TRUE(named.has_value());
    EXPECT_EQ(*named, 1u << bit);
  }
  EXPECT_EQ(published_flag_name(kPublishedFlagCount), "unknown");
  EXPECT_FALSE(published_flag_named("convergd").has_value());
}

PipelineOutput converged_output() {
  PipelineOutput out;
  out.seq = 7;
  out.t_ns = 123;
  for (Estimate* e : {&out.fused, &out.centripetal, &out.tangential}) {
    e->omega = 0.5;
    e->sigma = 0.01;
    e->alpha = 0.25;
    e->flags = 0;
  }
  out.tangential.alpha = -1.5;
  out.gyro_radps = {Vec3(0.1, 0.2, 0.3), Vec3(0.4, 0.5, 0.6)};
  return out;
}

TEST(Published, ThePairsOwnFlagsReadBackFromTheMessage) {
  const std::uint32_t pair_bits[] = {kPairHardwareSync, kPairAfterMissedTick, kPairOverrun,
                                     kPairSensorRecovered, kPairIrregularTick};
  for (std::uint32_t mask = 0; mask < (1u << 5); ++mask) {
    std::uint32_t pair = 0;
    for (int i = 0; i < 5; ++i) {
      if ((mask & (1u << i)) != 0) pair |= pair_bits[i];
    }
    const PublishedValues v = published_values(converged_output(), pair, {});
    EXPECT_EQ(pair_flags_of(v.flags, true), pair) << mask;
  }
  // Tags that disagree under a hardware strobe: misaligned, not synced.
  const std::uint32_t mismatched = kPairHardwareSync | kPairTagMismatch;
  const PublishedValues v = published_values(converged_output(), mismatched, {});
  EXPECT_EQ(v.flags & (kFlagSynced | kFlagMisaligned), kFlagMisaligned);
  EXPECT_EQ(pair_flags_of(v.flags, true), mismatched);
  EXPECT_EQ(pair_flags_of(v.flags, false), kPairTagMismatch);
}

TEST(Published, AHeldPairLosesItsValuesAndSaysFault) {
  PipelineOutput out = converged_output();
  out.pipeline_flags = kPipelineHeld;
  const PublishedValues v =
      published_values(out, kPairSensorFault, {.calibrated = true, .simulated = true});
  EXPECT_TRUE(v.held);
  EXPECT_TRUE(std::isnan(v.omega));
  EXPECT_TRUE(std::isnan(v.sigma));
  EXPECT_TRUE(std::isnan(v.gyro[1].x()));
  EXPECT_EQ(v.flags, kFlagFault | kFlagCalibrated | kFlagSimulated) << "never converged";
}

TEST(Published, AGatedCentripetalEstimateIsLeftOutAndItsKindTakesAlphaFromTheTangential) {
  PipelineOutput out = converged_output();
  out.centripetal.flags = kEstGated;
  const PublishedValues fused = published_values(out, 0, {.estimator_kind = "fused"});
  EXPECT_TRUE(std::isnan(fused.omega_c)) << "a gated 0 is forced, not measured";
  EXPECT_DOUBLE_EQ(fused.omega_t, 0.5);
  EXPECT_DOUBLE_EQ(fused.alpha, 0.25);
  EXPECT_NE(fused.flags & kFlagGated, 0u);
  const PublishedValues centripetal = published_values(out, 0, {.estimator_kind = "centripetal"});
  EXPECT_DOUBLE_EQ(centripetal.alpha, -1.5);
}

TEST(Published, SignUnknownAndInconsistentComeFromTheSelectedEstimate) {
  PipelineOutput out = converged_output();
  out.fused.flags = kEstNotConverged | kEstSignUnknown | kEstInconsistent;
  const PublishedValues v = published_values(out, 0, {});
  EXPECT_EQ(v.flags & (kFlagConverged | kFlagSignUnknown | kFlagInconsistent),
            kFlagSignUnknown | kFlagInconsistent);
  const PublishedValues t = published_values(out, 0, {.estimator_kind = "tangential"});
  EXPECT_EQ(t.flags & (kFlagConverged | kFlagSignUnknown | kFlagInconsistent), kFlagConverged);
}

}  // namespace
}  // namespace omega
