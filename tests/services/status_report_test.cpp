// STATUS as the daemon lays it out, without a daemon: the fields against the
// example docs/protocol.md shows a client, and the fault line of a status
// interval against the counters it is the difference of.
#include "omegad/status_report.hpp"

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "omegad/config.hpp"
#include "omegad/sensor_rig.hpp"

namespace omega::service {
namespace {

using nlohmann::json;
using nlohmann::ordered_json;
using ::testing::ElementsAre;
using ::testing::HasSubstr;

/// The JSON example under docs/protocol.md's "## `STATUS`" heading.
json documented_status() {
  std::ifstream in(std::string(OMEGA_SOURCE_DIR) + "/docs/protocol.md");
  std::stringstream text;
  text << in.rdbuf();
  const std::string doc = text.str();
  const std::size_t heading = doc.find("## `STATUS`");
  const std::size_t open = doc.find("```json\n", heading);
  const std::size_t close = doc.find("```", open + 8);
  if (heading == std::string::npos || open == std::string::npos || close == std::string::npos) {
    ADD_FAILURE() << "docs/protocol.md has no ```json block under ## `STATUS`";
    return json::object();
  }
  return json::parse(doc.substr(open + 8, close - open - 8));
}

/// Every key the documentation shows at `path` is in the report, and (where
/// the example does not elide the rest with "...") no other; arrays by their
/// first element.
void expect_same_fields(const json& doc, const json& report, const std::string& path) {
  if (doc.is_array()) {
    ASSERT_TRUE(report.is_array()) << path << " is documented as an array";
    if (!doc.empty() && !report.empty()) expect_same_fields(doc[0], report[0], path + "[0]");
    return;
  }
  if (!doc.is_object()) return;
  ASSERT_TRUE(report.is_object()) << path << " is documented as an object";
  const bool elided = doc.contains("...");
  for (const auto& [key, value] : doc.items()) {
    if (key == "...") continue;
    ASSERT_TRUE(report.contains(key)) << path << "." << key << " is documented but not reported";
    expect_same_fields(value, report[key], path + "." + key);
  }
  if (elided) return;
  for (const auto& [key, value] : report.items()) {
    EXPECT_TRUE(doc.contains(key)) << path << "." << key << " is reported but not documented";
  }
}

class StatusReport : public ::testing::Test {
 protected:
  StatusReport()
      : config_(*load_config(std::string(OMEGA_SOURCE_DIR) + "/config/sim.toml").config),
        plan_(plan_rig(config_)) {
    calibration_.file = "/var/lib/omegad/calibration.toml";
    calibration_.applied = true;
    calibration_.method = "relative";
    calibration_.created_utc = "2024-05-01T12:00:00Z";
    calibration_.identity = "arm B";
    calibration_.digest = "5c1e0b";
    calibration_.loaded_utc = "2024-05-02T08:00:00Z";
    sensors_.sensors[0].healthy = 1;
    sensors_.sensors[0].counters.reads = 2480;
    sensors_.sensors[1].healthy = 0;
    std::snprintf(sensors_.sensors[1].last_error.data(), sensors_.sensors[1].last_error.size(),
                  "%s", "NACK at 0x69");
    latest_.flags = kFlagConverged;
    counters_.pairs = 2480;
    counters_.late_pairs = 3;
    SimFault fault;
    fault.at_s = 2.0;
    fault.for_s = 1.0;
    faults_.push_back(
        FaultProgress{fault, FaultPhase::kCleared, 200, 1'402'000'000, 1'403'000'000});
  }

  /// Everything there is, as a simulated daemon with a fault schedule, a
  /// reload behind it and no recording has it: docs/protocol.md's example.
  [[nodiscard]] StatusFacts facts() const {
    return StatusFacts{.config = config_,
                       .plan = plan_,
                       .release = "0.1.0",
                       .pid = 4242,
                       .uptime_s = 12.5,
                       .ready = true,
                       .pipeline = pipeline_,
                       .pair_rate_hz = 200.0,
                       .message_rate_hz = 220.0,
                       .filter_delay_s = 0.0505,
                       .pairs_estimated = 2480,
                       .valid_pairs = 2480,
                       .hardware_synchronous = true,
                       .counters = counters_,
                       .sensors = &sensors_,
                       .latest = &latest_,
                       .inconsistencies = 0,
                       .calibration = calibration_,
                       .last_reload = &last_reload_,
                       .record = nullptr,
                       .realtime = realtime_,
                       .simulated = true,
                       .faults = &faults_};
  }

  Config config_;
  RigPlan plan_;
  ordered_json pipeline_ = {{"sample_rate_hz", 200.0}};
  AcquisitionCounters counters_;
  SamplerSnapshot sensors_;
  PublishedSample latest_;
  CalibrationIdentity calibration_;
  protocol::Reload last_reload_{true, "loaded", "now"};
  RealtimeOutcome realtime_{true, true, true, ""};
  std::vector<FaultProgress> faults_;
};

TEST_F(StatusReport, HasTheFieldsDocsProtocolMdShows) {
  json doc = documented_status();
  ASSERT_EQ(doc.value("class", ""), "STATUS");
  // The server adds these two to what the daemon reports (server.cpp).
  doc.erase("class");
  doc.erase("clients");
  // "pipeline" is protocol::pipeline_json's, checked by its own round trip.
  doc.erase("pipeline");
  json report = protocol::to_json(status_report(facts()));
  EXPECT_EQ(report.value("class", ""), "STATUS");
  report.erase("class");
  ASSERT_TRUE(report.contains("pipeline"));
  report.erase("pipeline");
  expect_same_fields(doc, report, "STATUS");
}

TEST_F(StatusReport, SaysWhatItKnowsAndLeavesOutWhatIsNotThere) {
  const ordered_json full = protocol::to_json(status_report(facts()));
  EXPECT_EQ(full["sensors"][0]["reads"], 2480);
  EXPECT_EQ(full["sensors"][0]["healthy"], true);
  EXPECT_EQ(full["sensors"][1]["last_error"], "NACK at 0x69");
  EXPECT_FALSE(full["sensors"][0].contains("last_error")) << "no error, no field";
  EXPECT_EQ(full["acquisition"]["late_pairs"], 3);
  EXPECT_EQ(full["estimator"]["converged"], true);
  EXPECT_EQ(full["estimator"]["sign_unknown"], false);
  EXPECT_EQ(full["calibration"]["identity"], "arm B");
  EXPECT_EQ(full["calibration"]["last_reload"]["ok"], true);
  EXPECT_EQ(full["simulation"]["faults"][0]["phase"], "cleared");
  EXPECT_EQ(full["simulation"]["faults"][0]["applied_mono_ns"], 1'402'000'000);
  EXPECT_FALSE(full.contains("record"));

  // Just started, uncalibrated, on hardware: no pair, no estimate, no reload.
  StatusFacts bare = facts();
  bare.sensors = nullptr;
  bare.latest = nullptr;
  bare.last_reload = nullptr;
  bare.simulated = false;
  bare.faults = nullptr;
  const CalibrationIdentity none;
  const StatusFacts first{.config = bare.config,
                          .plan = bare.plan,
                          .release = bare.release,
                          .pid = 1,
                          .uptime_s = 0.0,
                          .ready = false,
                          .pipeline = bare.pipeline,
                          .pair_rate_hz = 0.0,
                          .message_rate_hz = 0.0,
                          .filter_delay_s = 0.0505,
                          .pairs_estimated = 0,
                          .valid_pairs = 0,
                          .hardware_synchronous = true,
                          .counters = AcquisitionCounters{},
                          .sensors = nullptr,
                          .latest = nullptr,
                          .inconsistencies = 0,
                          .calibration = none,
                          .last_reload = nullptr,
                          .record = nullptr,
                          .realtime = bare.realtime,
                          .simulated = false,
                          .faults = nullptr};
  for (const ordered_json& s :
       {protocol::to_json(status_report(bare)), protocol::to_json(status_report(first))}) {
    EXPECT_FALSE(s["sensors"][0].contains("state")) << "no snapshot yet";
    EXPECT_TRUE(s["sensors"][0].contains("read_failures"));
    EXPECT_FALSE(s["estimator"].contains("converged")) << "no estimate yet";
    EXPECT_FALSE(s["calibration"].contains("last_reload"));
    EXPECT_FALSE(s.contains("simulation"));
  }
  const ordered_json uncalibrated = protocol::to_json(status_report(first));
  EXPECT_EQ(uncalibrated["calibration"]["applied"], false);
  EXPECT_FALSE(uncalibrated["calibration"].contains("digest"));

  RecorderStatus record;
  record.active = false;
  record.error = "disk full";
  StatusFacts recording = facts();
  recording.record = &record;
  EXPECT_EQ(protocol::to_json(status_report(recording))["record"]["error"], "disk full");
}

TEST(FaultSummary, CountsWhatChangedSinceTheLastReportInAFixedOrder) {
  FaultCounts before;
  before.acquisition.overruns = 5;
  before.acquisition.read_failures = {1, 0};
  FaultCounts now = before;
  EXPECT_TRUE(summarize_faults(now, before).faults.empty()) << "old faults are not news";

  now.acquisition.read_failures = {2, 2};
  now.acquisition.overruns = 6;
  now.acquisition.missed_ticks = 2;
  now.inconsistencies = 1;
  const FaultSummary summary = summarize_faults(now, before);
  EXPECT_THAT(summary.faults, ElementsAre("3 failed reads", "1 overrun", "2 missed ticks",
                                          "1 estimate inconsistent with the data (reacquiring)"));
  EXPECT_EQ(summary.kinds,
            "failed readoverrunmissed tickestimate inconsistent with the data "
            "(reacquiring)");
}

TEST(FaultSummary, AMisalignedPairNamesALateHostAsItsCause) {
  FaultCounts before;
  FaultCounts now;
  now.acquisition.misaligned_pairs = 10;
  now.acquisition.late_pairs = 69;
  now.acquisition.missed_ticks = 1;
  EXPECT_THAT(
      summarize_faults(now, before).faults,
      ElementsAre("10 misaligned pairs (69 pairs read after the tag window: the host woke late)",
                  "1 missed tick"));
  // Late reads alone are no fault: the tags held.
  now.acquisition.misaligned_pairs = 0;
  EXPECT_THAT(summarize_faults(now, before).faults, ElementsAre("1 missed tick"));
  // Misaligned although read in time: the wiring, and no cause is claimed.
  now.acquisition.misaligned_pairs = 4;
  now.acquisition.late_pairs = 0;
  EXPECT_THAT(summarize_faults(now, before).faults,
              ElementsAre("4 misaligned pairs", "1 missed tick"));
  EXPECT_EQ(summarize_faults(now, before).kinds, "misaligned pairmissed tick");
}

}  // namespace
}  // namespace omega::service
