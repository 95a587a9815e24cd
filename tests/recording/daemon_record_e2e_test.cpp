// The daemon's own recording ([record] file) on simulated sensors: every pair
// from the very first is on the disk after SIGTERM, and replaying the file
// reproduces every value the daemon published, bit for bit, with no warm-up
// to skip (the replay starts on the same pair as the live pipeline). A
// calibration reload starts a second file whose header holds the new
// calibration; a path the daemon cannot create stops start-up with the reason.
// In FIFO mode the stream recording beside the pairs makes them again,
// through the same alignment, bit for bit.
#include <gmock/gmock.h>
#include <gtest/gtest.h>
#include <sys/resource.h>

#include <algorithm>
#include <bit>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "../services/daemon_process.hpp"
#include "omega/calibration_record.hpp"
#include "published_match.hpp"
#include "recording/reader.hpp"
#include "recording/replay.hpp"
#include "recording/streams.hpp"
#include "recording_test_support.hpp"

namespace omega::recording {
namespace {

using nlohmann::json;
using ::testing::HasSubstr;

/// "stopped after N pairs" from the daemon's last log line.
std::uint64_t pairs_at_stop(const std::string& log) {
  const std::string marker = "stopped after ";
  const std::size_t at = log.rfind(marker);
  if (at == std::string::npos) return 0;
  return std::strtoull(log.c_str() + at + marker.size(), nullptr, 10);
}

TEST(DaemonRecord, EveryPairFromTheFirstReplaysToThePublishedValuesBitForBit) {
  test::TempDir dir;
  test::DaemonProcess daemon(
      dir, test::SimConfig().set("record", "file", dir.file("run-%Y.csv")).text());
  ASSERT_TRUE(daemon.wait_ready()) << daemon.log();
  test::LineClient watcher(daemon.socket());
  ASSERT_TRUE(watcher.connected());
  ASSERT_FALSE(watcher.request(R"({"cmd":"watch"})", "WATCH").is_null());
  std::map<std::uint64_t, json> published;
  const auto until = std::chrono::steady_clock::now() + std::chrono::seconds(3);
  while (std::chrono::steady_clock::now() < until) {
    const json m = watcher.read_json(500);
    if (m.is_object() && m.value("class", "") == "OMEGA")
      published[m["seq"].get<std::uint64_t>()] = m;
  }
  test::LineClient control(daemon.socket());
  const json record = control.request(R"({"cmd":"status"})", "STATUS")["record"];
  ASSERT_TRUE(record.is_object()) << "STATUS must report the recording";
  EXPECT_EQ(record["active"], true);
  EXPECT_EQ(record["files"], 1);
  EXPECT_EQ(record["lost"], 0);
  const std::string file = record["file"].get<std::string>();
  const std::string year = std::to_string(
      static_cast<int>(std::chrono::year_month_day(
                           std::chrono::floor<std::chrono::days>(std::chrono::system_clock::now()))
                           .year()));
  EXPECT_EQ(file, dir.file("run-" + year + ".csv")) << "the strftime conversion must be expanded";
  const test::ExitStatus stopped = daemon.terminate();
  ASSERT_EQ(stopped.code, 0) << daemon.log();
  const std::uint64_t pairs = pairs_at_stop(daemon.log());
  ASSERT_GT(pairs, 400u) << daemon.log();

  RecordingReader reader(file);
  EXPECT_TRUE(reader.header().simulated);
  EXPECT_TRUE(reader.has_reference()) << "a simulated daemon records its truth by default";
  EXPECT_FALSE(reader.header().calibration_applied);
  std::size_t rows = 0;
  std::size_t compared = 0;
  std::size_t with_omega = 0;
  std::uint64_t expected_seq = 0;
  bool first = true;
  bool started = false;
  MonoNs last_used_tick_ns = 0;
  replay(reader, {}, [&](const ReplayStep& step) {
    const PublishedValues& v = step.values;
    if (first) {
      expected_seq = v.seq;
      first = false;
    }
    EXPECT_EQ(v.seq, expected_seq) << "no pair may be missing from the file";
    ++expected_seq;
    ++rows;
    // The pipeline starts on the first pair it can use: pairs held before it
    // (misaligned on a busy machine, say) start nothing. After that only a
    // gap longer than max_gap_s restarts it.
    const bool held = (step.output.pipeline_flags & kPipelineHeld) != 0;
    const bool restart_expected =
        !held && (!started || static_cast<double>(step.output.t_ns - last_used_tick_ns) * 1e-9 >
                                  reader.header().max_gap_s);
    EXPECT_EQ((step.output.pipeline_flags & kPipelineRestarted) != 0, restart_expected)
        << "seq " << v.seq;
    if (!held) {
      started = true;
      last_used_tick_ns = step.output.t_ns;
    }
    const auto it = published.find(v.seq);
    if (it == published.end()) return;
    const json& m = it->second;
    expect_same_as_published(m, v);
    ++compared;
    if (std::isfinite(v.omega)) ++with_omega;
  });
  EXPECT_EQ(rows, pairs) << "every pair the daemon estimated is in the file";
  EXPECT_LE(expected_seq - rows, 1u) << "the file starts at the daemon's first pair";
  EXPECT_GE(compared, 400u) << "3 s of watched pairs at 200 Hz";
  EXPECT_GE(with_omega, 400u);
  EXPECT_THAT(daemon.log(), HasSubstr("recording: " + std::to_string(pairs) + " pairs in " + file));
}

TEST(DaemonRecord, InFifoModeTheStreamsMakeThePairsAgainBitForBit) {
  // config/sim-1khz.toml: 1 000 pairs/s through both FIFOs, sensor 2's
  // clock 1 % fast. The pair recording holds what the pipeline was given;
  // the stream recording holds only the chips' frames, the strobes and the
  // reads, and replay aligns them again.
  test::TempDir dir;
  test::DaemonProcess daemon(
      dir, test::SimConfig("sim-1khz.toml").set("record", "file", dir.file("run.csv")).text());
  ASSERT_TRUE(daemon.wait_ready()) << daemon.log();
  std::this_thread::sleep_for(std::chrono::milliseconds(2500));
  test::LineClient control(daemon.socket());
  const json record = control.request(R"({"cmd":"status"})", "STATUS")["record"];
  ASSERT_TRUE(record.is_object());
  ASSERT_TRUE(record["streams"].is_object()) << "FIFO mode records the streams: " << record;
  EXPECT_EQ(record["streams"]["file"], dir.file("run.streams.csv"));
  EXPECT_EQ(record["streams"]["active"], true);
  EXPECT_GT(record["streams"]["events"].get<std::uint64_t>(), 0u);
  const test::ExitStatus stopped = daemon.terminate();
  ASSERT_EQ(stopped.code, 0) << daemon.log();
  const std::uint64_t pairs = pairs_at_stop(daemon.log());
  ASSERT_GT(pairs, 2'000u) << daemon.log();

  RecordingReader recorded(dir.file("run.csv"));
  const std::unique_ptr<PairReader> opened = open_recording(dir.file("run.streams.csv"));
  auto* streams = dynamic_cast<StreamsReader*>(opened.get());
  ASSERT_NE(streams, nullptr) << "open_recording must know a stream recording";
  EXPECT_EQ(streams->alignment().nominal_period_ns, 1e6);
  EXPECT_TRUE(streams->header().simulated);
  EXPECT_EQ(streams->header().sample_rate_hz, recorded.header().sample_rate_hz);

  RecordedPair live;
  RecordedPair made;
  std::uint64_t compared = 0;
  std::uint64_t established = 0;
  while (recorded.next(live)) {
    ASSERT_TRUE(streams->next(made)) << "the streams end before pair " << live.pair.seq;
    ASSERT_TRUE(testing::same_pair(made.pair, live.pair));
    if ((live.pair.flags & kPairHardwareSync) != 0) ++established;
    ++compared;
  }
  EXPECT_EQ(compared, pairs) << "every pair the daemon estimated is made again";
  EXPECT_GT(established, compared / 2) << "most pairs have their timing established";
  // The daemon may stop between a read and the last pairs it made ready:
  // those are in the streams but were never estimated. One read drains what
  // the FIFOs gathered since the one before, 5 ms on time, more on a slow
  // host, but never more than a FIFO holds: 1 024 bytes of 14-byte samples.
  std::uint64_t after = 0;
  while (streams->next(made)) {
    EXPECT_EQ(made.pair.seq, compared + after);
    ++after;
  }
  EXPECT_LE(after, 1'024u / 14u) << "at most one read's pairs beyond the daemon's last";
  EXPECT_FALSE(streams->truncated());

  // And the estimates: replay of the streams is replay of the pairs.
  RecordingReader pairs_again(dir.file("run.csv"));
  StreamsReader streams_again(dir.file("run.streams.csv"));
  std::vector<PublishedValues> from_pairs;
  replay(pairs_again, {}, [&](const ReplayStep& step) { from_pairs.push_back(step.values); });
  std::size_t k = 0;
  replay(streams_again, {}, [&](const ReplayStep& step) {
    if (k >= from_pairs.size()) return;  // the pairs the daemon never took (above)
    EXPECT_EQ(std::bit_cast<std::uint64_t>(step.values.omega),
              std::bit_cast<std::uint64_t>(from_pairs[k].omega))
        << "seq " << step.values.seq;
    EXPECT_EQ(step.values.flags, from_pairs[k].flags) << "seq " << step.values.seq;
    ++k;
  });
  EXPECT_EQ(k, from_pairs.size());
  EXPECT_GT(std::count_if(from_pairs.begin(), from_pairs.end(),
                          [](const PublishedValues& v) { return std::isfinite(v.omega); }),
            1'000)
      << "the replays compared estimates, not only empty values";
  EXPECT_THAT(daemon.log(),
              HasSubstr("recording both chips' FIFO streams to " + dir.file("run.streams.csv")));
}

TEST(DaemonRecord, ACalibrationReloadStartsANewFileWithTheNewCalibration) {
  test::TempDir dir;
  const std::string calibration = dir.file("calibration.toml");
  test::write_file(calibration, test::calibration_text(0.0, "rig A"));
  test::DaemonProcess daemon(dir, test::SimConfig()
                                      .set("record", "file", dir.file("run.csv"))
                                      .set("calibration", "file", calibration)
                                      .text());
  ASSERT_TRUE(daemon.wait_ready()) << daemon.log();
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  test::write_file(calibration, test::calibration_text(0.002, "rig A, recalibrated"));
  daemon.signal(SIGHUP);
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  test::LineClient control(daemon.socket());
  const json status = control.request(R"({"cmd":"status"})", "STATUS");
  EXPECT_EQ(status["record"]["files"], 2);
  EXPECT_EQ(status["record"]["file"], dir.file("run-2.csv"));
  const std::string digest = status["calibration"]["digest"].get<std::string>();
  ASSERT_EQ(daemon.terminate().code, 0) << daemon.log();
  const std::uint64_t pairs = pairs_at_stop(daemon.log());

  RecordingReader before(dir.file("run.csv"));
  RecordingReader after(dir.file("run-2.csv"));
  EXPECT_EQ(before.header().calibration_identity, "rig A");
  EXPECT_EQ(after.header().calibration_identity, "rig A, recalibrated");
  EXPECT_EQ(after.header().calibration_digest, digest);
  EXPECT_NE(before.header().calibration_digest, digest);
  EXPECT_DOUBLE_EQ(after.header().calibration.accel[1].offset.x(), 0.002);
  std::vector<std::uint64_t> seqs;
  for (RecordingReader* reader : {&before, &after}) {
    RecordedPair row;
    while (reader->next(row)) seqs.push_back(row.pair.seq);
  }
  ASSERT_EQ(seqs.size(), pairs) << "the two files hold every pair between them";
  for (std::size_t i = 1; i < seqs.size(); ++i) {
    ASSERT_EQ(seqs[i], seqs[i - 1] + 1) << "a gap or an overlap at row " << i;
  }
}

TEST(DaemonRecord, ADiskThatRefusesDataEndsTheRecordingAndTheDaemonServesOn) {
  test::TempDir dir;
  test::DaemonProcess daemon(dir,
                             test::SimConfig().set("record", "file", dir.file("run.csv")).text());
  ASSERT_TRUE(daemon.wait_ready()) << daemon.log();
  // The daemon's own file-size limit stands for a full disk: its writes fail
  // (EFBIG) once the recording reaches 64 KiB, less than a second of pairs.
  const rlimit limit{64 * 1024, 64 * 1024};
  ASSERT_EQ(prlimit(daemon.pid(), RLIMIT_FSIZE, &limit, nullptr), 0) << std::strerror(errno);
  test::LineClient control(daemon.socket());
  json record;
  for (int i = 0; i < 50; ++i) {
    std::this_thread::sleep_for(std::chrono::milliseconds(100));
    record = control.request(R"({"cmd":"status"})", "STATUS")["record"];
    if (record.contains("error")) break;
  }
  ASSERT_TRUE(record.contains("error")) << record.dump() << daemon.log();
  EXPECT_EQ(record["active"], false);
  EXPECT_THAT(record["error"].get<std::string>(), HasSubstr("File too large"));
  EXPECT_THAT(daemon.log(), HasSubstr("recording stopped: "));
  // It serves on: a watcher still gets fresh pairs.
  test::LineClient watcher(daemon.socket());
  ASSERT_FALSE(watcher.request(R"({"cmd":"watch"})", "WATCH").is_null());
  int received = 0;
  for (int i = 0; i < 20; ++i) received += watcher.read_class("OMEGA").is_null() ? 0 : 1;
  EXPECT_EQ(received, 20);
  EXPECT_FALSE(daemon.exited());
  EXPECT_EQ(daemon.terminate().code, 0) << daemon.log();
  // What reached the disk is whole lines: it replays.
  RecordingReader reader(dir.file("run.csv"));
  RecordedPair row;
  std::uint64_t rows = 0;
  while (reader.next(row)) ++rows;
  EXPECT_GT(rows, 10u);
}

TEST(DaemonRecord, APathThatCannotBeCreatedStopsStartUpAndSaysWhy) {
  test::TempDir dir;
  const std::string file = dir.file("no-such-directory/run.csv");
  test::DaemonProcess daemon(dir, test::SimConfig().set("record", "file", file).text());
  const test::ExitStatus status = daemon.wait_exit(20000);
  ASSERT_TRUE(status.exited) << daemon.log();
  EXPECT_NE(status.code, 0);
  EXPECT_THAT(daemon.log(), HasSubstr("cannot create " + file));
  EXPECT_THAT(daemon.log(), HasSubstr("No such file or directory"));
}

}  // namespace
}  // namespace omega::recording
