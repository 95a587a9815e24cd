// The daemon recorder's file naming: strftime conversions expanded in UTC,
// and an existing recording never overwritten (a restart under systemd with
// a fixed name must not destroy the last run).
#include "omegad/recorder.hpp"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <unistd.h>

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

}  // namespace
}  // namespace omega::service
