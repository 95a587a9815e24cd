// The sampling thread on the simulated rig, in-process: it publishes every
// pair and wakes the server for each, allocates nothing while it runs, and
// takes a calibration from the mailbox at its next pair.
#include "omegad/sampler.hpp"
#include "omegad/pipeline_settings.hpp"

#include <gtest/gtest.h>
#include <sys/eventfd.h>
#include <unistd.h>

#include <chrono>
#include <thread>

#include "allocation_counter.hpp"
#include "clock/clock.hpp"

namespace omega::service {
namespace {

Config sim_config() {
  ConfigResult result = load_config(std::string(OMEGA_SOURCE_DIR) + "/config/sim.toml");
  EXPECT_TRUE(result.config.has_value());
  return *result.config;
}

PipelineConfig pipeline_for(const Config& config) {
  return daemon_pipeline_config(config, CalibrationSet{});
}

void wait_for_progress(const Sampler& sampler, std::uint64_t pairs) {
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (sampler.progress() < pairs && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  ASSERT_GE(sampler.progress(), pairs);
}

TEST(Sampler, PublishesEveryPairWithoutAllocating) {
  const Config config = sim_config();
  MonotonicClock clock;
  const RigPlan plan = plan_rig(config);
  SensorRig rig(config, plan, clock);
  rig.bring_up();
  auto publisher = std::make_unique<Publisher>();
  Sampler sampler(config, rig, pipeline_for(config), *publisher);
  const int wake = eventfd(0, EFD_NONBLOCK | EFD_CLOEXEC);
  ASSERT_GE(wake, 0);
  sampler.set_wake_fd(wake);
  sampler.start(false);
  wait_for_progress(sampler, 20);
  const std::uint64_t before = test::allocation_count();
  const std::uint64_t from = sampler.progress();
  wait_for_progress(sampler, from + 100);
  const std::uint64_t allocations = test::allocation_count() - before;
  sampler.stop();
  EXPECT_EQ(allocations, 0u)
      << "over 100 pairs: trigger, bus, drivers, pipeline, publisher, wake-up";
  EXPECT_EQ(publisher->published(), sampler.progress()) << "one entry per pair";
  std::uint64_t wakes = 0;
  ASSERT_EQ(read(wake, &wakes, sizeof wakes), static_cast<ssize_t>(sizeof wakes));
  EXPECT_EQ(wakes, sampler.progress()) << "one wake-up of the server per pair";
  close(wake);
  PublishedSample latest;
  ASSERT_TRUE(publisher->latest(latest));
  EXPECT_NE(latest.flags & kFlagSimulated, 0u);
  EXPECT_TRUE(present(latest.truth_omega));
  EXPECT_TRUE(sampler.has_valid_pair());
}

TEST(Sampler, CalibrationFromTheMailboxIsAppliedAtTheNextPair) {
  const Config config = sim_config();
  MonotonicClock clock;
  SensorRig rig(config, plan_rig(config), clock);
  rig.bring_up();
  auto publisher = std::make_unique<Publisher>();
  Sampler sampler(config, rig, pipeline_for(config), *publisher);
  sampler.start(false);
  wait_for_progress(sampler, 5);
  PublishedSample s;
  ASSERT_TRUE(publisher->latest(s));
  EXPECT_EQ(s.flags & kFlagCalibrated, 0u);

  auto update = std::make_unique<CalibrationUpdate>();
  update->calibrated = true;
  update->generation = 7;
  ASSERT_TRUE(sampler.post_calibration(update));
  auto second = std::make_unique<CalibrationUpdate>();
  second->generation = 8;
  EXPECT_FALSE(sampler.post_calibration(second)) << "one update in flight at a time";
  EXPECT_NE(second, nullptr) << "a refused update stays with the caller";

  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(5);
  while (sampler.collect_calibration() != 7 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  EXPECT_EQ(sampler.collect_calibration(), 7u);
  wait_for_progress(sampler, sampler.progress() + 2);
  ASSERT_TRUE(publisher->latest(s));
  EXPECT_NE(s.flags & kFlagCalibrated, 0u);
  EXPECT_TRUE(sampler.post_calibration(second)) << "the mailbox is free again";
  sampler.stop();
}

}  // namespace
}  // namespace omega::service
