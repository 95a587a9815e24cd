// The daemon recorder's file naming: strftime conversions expanded in UTC,
// and an existing recording never overwritten (a restart under systemd with
// a fixed name must not destroy the last run). The FIFO mode's stream
// recorder: a ring the sampling thread never waits on, which ends the file
// whole, and says why, when the writer falls a whole ring behind.
#include "omegad/recorder.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <unistd.h>

#include "omegad/stream_recorder.hpp"
#include "recording/streams.hpp"

namespace omega::service {
namespace {

class RecordPath : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("omega-recorder-" + std::to_string(::getpid()) + "-" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  void touch(const std::string& name) const { std::ofstream(dir_ / name) << "x"; }
  [[nodiscard]] std::string at(const std::string& name) const { return (dir_ / name).string(); }

  std::filesystem::path dir_;
};

// 2024-05-01T12:34:56Z
constexpr std::int64_t kMay1st = 1714566896;

TEST_F(RecordPath, ExpandsStrftimeConversionsInUtc) {
  EXPECT_EQ(expand_record_path(at("run-%Y%m%d-%H%M%S.csv"), kMay1st),
            at("run-20240501-123456.csv"));
  EXPECT_EQ(expand_record_path(at("plain.csv"), kMay1st), at("plain.csv"));
}

TEST_F(RecordPath, AnExistingFileGetsTheNextFreeNumberBeforeTheExtension) {
  touch("run.csv");
  EXPECT_EQ(expand_record_path(at("run.csv"), kMay1st), at("run-2.csv"));
  touch("run-2.csv");
  touch("run-3.csv");
  EXPECT_EQ(expand_record_path(at("run.csv"), kMay1st), at("run-4.csv"));
  touch("noext");
  EXPECT_EQ(expand_record_path(at("noext"), kMay1st), at("noext-2"));
}

TEST_F(RecordPath, TheStreamsFileIsNamedAfterThePairs) {
  EXPECT_EQ(streams_path(at("run-2.csv")), at("run-2.streams.csv"));
  EXPECT_EQ(streams_path("run"), "run.streams");
}

std::string streams_header() {
  AlignmentConfig a;
  a.nominal_period_ns = 1e6;
  return recording::format_streams_header(recording::RecordingHeader{}, a);
}

TEST_F(RecordPath, StreamsAreWrittenInTheOrderTheReaderGaveThem) {
  StreamRecorder recorder(at("run.streams.csv"), streams_header());
  std::array<FifoFrame, 3> frames{};
  frames[1].fsync_tag = 1;
  frames[2].si.accel_mps2 = Vec3(0.1, -0.0, 9.8);
  recorder.strobe(100, 200);
  recorder.batch(
      {.chip = 1, .restarted = true, .counted_ns = 300, .frames_left = 2, .frames = frames});
  recorder.read_done({400, 500});
  EXPECT_TRUE(recorder.drain());
  EXPECT_EQ(recorder.events(), 3u);
  recorder.close();
  std::ifstream in(at("run.streams.csv"));
  std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string rows = text.substr(text.find("\nS,") + 1);
  EXPECT_EQ(rows,
            "S,100,200\nB,1,1,300,2,3\n"
            "F,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0\n"
            "F,0,0,0,0,0,0,0,0,0,0,0,0,0,0,0,1,0\n"
            "F,0,0,0,0,0,0,0,0.1,-0,9.8,0,0,0,0,0,0,0\n"
            "R,400,500\n");
}

TEST_F(RecordPath, AWriterAWholeRingBehindEndsTheStreamsWholeAndSaysWhy) {
  StreamRecorder recorder(at("run.streams.csv"), streams_header());
  for (std::size_t i = 0; i < StreamRecorder::kCapacity; ++i) {
    recorder.strobe(static_cast<MonoNs>(2 * i), static_cast<MonoNs>(2 * i + 1));
  }
  // One more than the ring holds: lost, and everything after it too, or a
  // replay would align the streams across the hole.
  recorder.strobe(-1, -1);
  std::array<FifoFrame, 1> frame{};
  recorder.batch(
      {.chip = 0, .restarted = false, .counted_ns = 1, .frames_left = 0, .frames = frame});
  EXPECT_FALSE(recorder.drain());
  EXPECT_NE(recorder.error().find("fell 32768 events behind"), std::string::npos)
      << recorder.error();
  EXPECT_EQ(recorder.events(), StreamRecorder::kCapacity);
  recorder.strobe(7, 8);  // the sampling thread goes on; nothing more is kept
  EXPECT_FALSE(recorder.drain());

  recording::StreamsReader reader(at("run.streams.csv"));
  recording::RecordedPair row;
  EXPECT_FALSE(reader.next(row));
  EXPECT_FALSE(reader.truncated()) << "the file ends on a whole line";
  EXPECT_EQ(reader.events(), StreamRecorder::kCapacity);
}

}  // namespace
}  // namespace omega::service
