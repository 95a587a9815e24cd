// omegactl record against the real omegad on simulated sensors, then replay:
// from the first pipeline restart inside the recording (forced by a trigger
// stall longer than the pipeline's max_gap_s), every published value is
// reproduced bit for bit. Before it the replay's filters started on the
// first recorded pair, the daemon's long before, so those pairs are not
// compared.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <bit>
#include <cmath>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "../services/daemon_process.hpp"
#include "published_match.hpp"
#include "recording/reader.hpp"
#include "recording/replay.hpp"

namespace omega::recording {
namespace {

using nlohmann::json;

TEST(RecordE2e, ReplayReproducesTheDaemonsPublishedValuesBitForBit) {
  test::TempDir dir;
  const std::string config = test::SimConfig()
                                 .set("simulation", "stall_trigger_at_s", 3.0)
                                 .set("simulation", "stall_trigger_for_s", 0.5)
                                 .text();
  test::DaemonProcess daemon(dir, config);
  ASSERT_TRUE(daemon.wait_ready()) << daemon.log();

  // A second client watches the published values while omegactl records.
  test::LineClient watcher(daemon.socket());
  ASSERT_TRUE(watcher.connected());
  ASSERT_FALSE(watcher.request(R"({"cmd":"watch"})", "WATCH").is_null());

  const std::string file = dir.file("live.csv");
  test::ExitStatus recorded;
  std::thread recorder([&] {
    // No configuration file: the pipeline's settings come from STATUS.
    recorded = test::run_program(
        {OMEGACTL_BINARY, "record", file, "--seconds", "5", "--socket", daemon.socket()},
        dir.file("record.out"), dir.file("record.err"), 20000);
  });
  std::map<std::uint64_t, json> published;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(8);
  while (std::chrono::steady_clock::now() < until) {
    const json m = watcher.read_json(500);
    if (m.is_object() && m.value("class", "") == "OMEGA")
      published[m["seq"].get<std::uint64_t>()] = m;
  }
  recorder.join();
  ASSERT_TRUE(recorded.exited) << test::read_file(dir.file("record.err"));
  ASSERT_EQ(recorded.code, 0) << test::read_file(dir.file("record.err"));

  RecordingReader reader(file);
  EXPECT_TRUE(reader.header().simulated);
  EXPECT_EQ(reader.header().sample_rate_hz, 200.0);
  std::size_t restarts = 0;
  std::size_t compared = 0;
  std::size_t with_omega = 0;
  std::size_t rows = 0;
  replay(reader, {}, [&](const ReplayStep& step) {
    ++rows;
    if ((step.output.pipeline_flags & kPipelineRestarted) != 0) ++restarts;
    if (restarts < 2) return;  // the replay's own start, then the stall's restart
    const auto it = published.find(step.values.seq);
    ASSERT_NE(it, published.end()) << "seq " << step.values.seq << " was not seen by the watcher";
    const json& m = it->second;
    const PublishedValues& v = step.values;
    expect_same_as_published(m, v);
    ++compared;
    if (std::isfinite(v.omega)) ++with_omega;
  });
  EXPECT_GE(rows, 600u) << "5 s at 200 Hz, less the 0.5 s stall";
  EXPECT_EQ(restarts, 2u) << "the stall must fall inside the recording";
  // The recording starts when omegactl is up, half a second to a second
  // after the daemon (later under the sanitizers); the stall comes at 3 s,
  // and 5 s of recording leave at least 1.5 s of pairs after it, most of
  // them with an estimate. (With 4 s, a quick start left 293.)
  EXPECT_GE(compared, 300u);
  EXPECT_GE(with_omega, 200u);
  EXPECT_FALSE(::testing::Test::HasFailure()) << test::read_file(dir.file("record.out"));
  daemon.terminate();
}

TEST(RecordE2e, TheCalibrationInEffectIsRecordedAndAChangedFileRefused) {
  test::TempDir dir;
  const std::string calibration = dir.file("calibration.toml");
  test::write_file(calibration, test::calibration_text(0.02, "rig A"));
  test::DaemonProcess daemon(dir, test::SimConfig().set("calibration", "file", calibration).text());
  ASSERT_TRUE(daemon.wait_ready()) << daemon.log();
  test::LineClient control(daemon.socket());
  const json status = control.request(R"({"cmd":"status"})", "STATUS");

  const std::string file = dir.file("calibrated.csv");
  const test::ExitStatus recorded = test::run_program(
      {OMEGACTL_BINARY, "record", file, "--seconds", "0.5", "--socket", daemon.socket()},
      dir.file("record.out"), dir.file("record.err"), 20000);
  ASSERT_EQ(recorded.code, 0) << test::read_file(dir.file("record.err"));
  RecordingReader reader(file);
  const RecordingHeader& h = reader.header();
  EXPECT_TRUE(h.calibration_applied);
  EXPECT_EQ(h.calibration_digest, status["calibration"]["digest"].get<std::string>());
  EXPECT_EQ(h.calibration_identity, "rig A");
  EXPECT_EQ(h.calibration.accel[1].offset, Vec3(0.02, 0.0, 0.0)) << "the file's maps, exactly";

  // The file edited since the daemon loaded it: its maps are not the daemon's.
  test::write_file(calibration, test::calibration_text(0.03, "rig A, edited"));
  const test::ExitStatus refused =
      test::run_program({OMEGACTL_BINARY, "record", dir.file("edited.csv"), "--seconds", "0.5",
                         "--socket", daemon.socket()},
                        dir.file("record.out"), dir.file("record.err"), 20000);
  EXPECT_EQ(refused.code, 1);
  EXPECT_THAT(test::read_file(dir.file("record.err")),
              ::testing::HasSubstr(calibration + " has changed since the daemon loaded it"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("edited.csv")));
  daemon.terminate();
}

}  // namespace
}  // namespace omega::recording
