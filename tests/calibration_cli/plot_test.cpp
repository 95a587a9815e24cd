// omegactl plot, the real binary and its bundled script: an SVG and a PNG
// of a small estimates CSV, checked to be what their formats say and of a
// size that only a drawn figure has; bad input is refused with the reason.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <numbers>
#include <string>

#include <fmt/format.h>

#include "daemon_process.hpp"

namespace omega {
namespace {

using test::read_file;
using test::run_program;
using test::TempDir;
using test::write_file;
using ::testing::HasSubstr;

// Two seconds of a swing at 200 Hz in the replay's columns (docs/recording.md),
// with a gated centripetal estimate near zero and a truncated last line.
std::string estimates_csv(bool with_reference) {
  std::string csv =
      "seq,t_mono_ns,omega,sigma,omega_c,omega_t,alpha,gyro_1_x,gyro_1_y,gyro_1_z,gyro_2_x,"
      "gyro_2_y,gyro_2_z,flags";
  csv += with_reference ? ",ref_omega\n" : "\n";
  for (int i = 0; i < 400; ++i) {
    const double t = i * 0.005;
    const double w = 1.2 * std::sin(2.0 * std::numbers::pi * 0.4 * t);
    const std::string wc = std::abs(w) < 0.1 ? "" : fmt::format("{:.6f}", w * 1.01);
    csv += fmt::format("{},{},{:.6f},0.004,{},{:.6f},0,0.001,{:.6f},0.002,0.001,{:.6f},0,synced", i,
                       1000000000LL + i * 5000000LL, w + 0.003, wc, w + 0.01 * t, w, w);
    csv += with_reference ? fmt::format(",{:.6f}\n", w) : "\n";
  }
  return csv + "400,3000000000,0.1";
}

test::ExitStatus plot(const TempDir& dir, const std::vector<std::string>& args) {
  std::vector<std::string> argv = {OMEGACTL_BINARY, "plot"};
  argv.insert(argv.end(), args.begin(), args.end());
  return run_program(argv, dir.file("out.txt"), dir.file("err.txt"), 60000);
}

TEST(Plot, WritesAValidSvgWithBothPanelsLabelled) {
  TempDir dir;
  write_file(dir.file("est.csv"), estimates_csv(true));
  const auto status = plot(dir, {dir.file("est.csv"), "-o", dir.file("est.svg")});
  ASSERT_EQ(status.code, 0) << read_file(dir.file("err.txt"));
  const std::string svg = read_file(dir.file("est.svg"));
  EXPECT_GT(svg.size(), 20000u);  // seven traces of 400 points, two axes, a legend
  EXPECT_EQ(svg.rfind("<?xml", 0), 0u);
  EXPECT_THAT(svg, HasSubstr("<svg"));
  EXPECT_THAT(svg, HasSubstr("</svg>"));
  // Matplotlib keeps each text as a comment beside its glyph paths.
  EXPECT_THAT(svg, HasSubstr("angular rate (deg/s)"));
  EXPECT_THAT(svg, HasSubstr("error (deg/s)"));
  EXPECT_THAT(svg, HasSubstr("time (s)"));
  EXPECT_THAT(svg, HasSubstr("reference (ref_omega)"));
  EXPECT_THAT(svg, HasSubstr("gyro 1 (y)"));
  EXPECT_THAT(read_file(dir.file("out.txt")), HasSubstr("written: " + dir.file("est.svg")));
}

TEST(Plot, WritesAValidPngWithoutAReferenceColumn) {
  TempDir dir;
  write_file(dir.file("est.csv"), estimates_csv(false));
  const auto status = plot(dir, {dir.file("est.csv"), "-o", dir.file("est.png")});
  ASSERT_EQ(status.code, 0) << read_file(dir.file("err.txt"));
  const std::string png = read_file(dir.file("est.png"));
  ASSERT_GT(png.size(), 30000u);  // a blank 1320x840 figure compresses to a few kB
  EXPECT_EQ(png.substr(0, 8), std::string("\x89PNG\r\n\x1a\n", 8));
  // IHDR: width and height, big-endian, at bytes 16..23: 11 x 7 in at 120 dpi.
  auto be32 = [&](std::size_t at) {
    return (static_cast<unsigned>(static_cast<unsigned char>(png[at])) << 24) |
           (static_cast<unsigned>(static_cast<unsigned char>(png[at + 1])) << 16) |
           (static_cast<unsigned>(static_cast<unsigned char>(png[at + 2])) << 8) |
           static_cast<unsigned>(static_cast<unsigned char>(png[at + 3]));
  };
  EXPECT_EQ(png.substr(12, 4), "IHDR");
  EXPECT_EQ(be32(16), 1320u);
  EXPECT_EQ(be32(20), 840u);
  EXPECT_EQ(png.substr(png.size() - 8, 4), "IEND");
}

TEST(Plot, ARecordingOrAnUnknownFormatIsRefusedWithWhatToDo) {
  TempDir dir;
  write_file(dir.file("raw.csv"), "# omegad recording\nseq,t_mono_ns,ax_1\n0,1,0.5\n");
  auto status = plot(dir, {dir.file("raw.csv"), "-o", dir.file("x.svg")});
  EXPECT_EQ(status.code, 2);
  EXPECT_THAT(read_file(dir.file("err.txt")), HasSubstr("run omegactl replay"));
  EXPECT_FALSE(std::filesystem::exists(dir.file("x.svg")));

  status = plot(dir, {dir.file("raw.csv"), "-o", dir.file("x.pdf")});
  EXPECT_EQ(status.code, 2);
  EXPECT_THAT(read_file(dir.file("err.txt")), HasSubstr("the output must end in .svg or .png"));

  write_file(dir.file("bad.csv"), "t_mono_ns,omega\n1,0.5\n2,fast\n3,0.4\n");
  status = plot(dir, {dir.file("bad.csv"), "-o", dir.file("x.svg")});
  EXPECT_EQ(status.code, 2);
  EXPECT_THAT(read_file(dir.file("err.txt")), HasSubstr("row 3, column omega: \"fast\""));
}

}  // namespace
}  // namespace omega
