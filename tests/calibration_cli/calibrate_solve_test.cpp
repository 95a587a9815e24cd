// omegactl calibrate solve, the real binary: the article's five-angle tables
// go in as a pose CSV, its published M matrices come out; a calibration file
// written with -o loads back with what was asked for.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include <fmt/format.h>

#include <Eigen/Geometry>

#include "daemon_process.hpp"
#include "omega/calibration_record.hpp"

namespace omega {
namespace {

using test::read_file;
using test::run_program;
using test::TempDir;
using test::write_file;
using ::testing::HasSubstr;

struct Table {
  std::vector<std::string> header;
  std::vector<std::vector<double>> rows;
};

Table load_table(const std::string& name) {
  std::ifstream in(std::string(OMEGA_TEST_DATA_DIR) + "/calibration/" + name);
  EXPECT_TRUE(in.good()) << name;
  Table t;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells;
    std::stringstream ss(line);
    for (std::string cell; std::getline(ss, cell, ',');) cells.push_back(cell);
    if (t.header.empty()) {
      t.header = cells;
      continue;
    }
    std::vector<double> values;
    for (std::size_t i = 1; i < cells.size(); ++i) values.push_back(std::stod(cells[i]));
    t.rows.push_back(values);
  }
  return t;
}

// The article's tables as a pose CSV: the printed U as the references, the
// columns of A (sensor averages) as the measurements, all in g.
std::string article_pose_csv(const std::string& pair) {
  const Table u = load_table("article_U.csv");
  const Table a = load_table("article_A_" + pair + ".csv");
  std::string csv = "# the article's in-plane tables U and A_" + pair + ", one row per arm angle\n";
  csv += "ref_x,ref_y,ref_z,meas_x,meas_y,meas_z\n";
  for (std::size_t k = 0; k < a.rows.at(0).size(); ++k) {
    csv += fmt::format("{},{},{},{},{},{}\n", u.rows[0][k], u.rows[1][k], u.rows[2][k],
                       a.rows[0][k], a.rows[1][k], a.rows[2][k]);
  }
  return csv;
}

struct CtlRun {
  test::ExitStatus status;
  std::string out;
  std::string err;
};

CtlRun omegactl(const TempDir& dir, std::vector<std::string> args) {
  args.insert(args.begin(), OMEGACTL_BINARY);
  CtlRun run;
  run.status = run_program(args, dir.file("out.txt"), dir.file("err.txt"));
  run.out = read_file(dir.file("out.txt"));
  run.err = read_file(dir.file("err.txt"));
  return run;
}

class ArticleTables : public ::testing::TestWithParam<const char*> {};

// The core test's tolerance (tests/calibration/article_in_plane_test.cpp):
// 0.2 % on entries above 0.05 in magnitude, 1e-3 absolute on the others.
TEST_P(ArticleTables, SolvePlaneReproducesThePublishedM) {
  const std::string pair = GetParam();
  TempDir dir;
  write_file(dir.file("poses.csv"), article_pose_csv(pair));
  const CtlRun run =
      omegactl(dir, {"calibrate", "solve", "--method", "plane", dir.file("poses.csv"), "--json"});
  ASSERT_TRUE(run.status.exited) << run.err;
  ASSERT_EQ(run.status.code, 0) << run.out << run.err;
  const nlohmann::json fit = nlohmann::json::parse(run.out);
  EXPECT_EQ(fit["method"], "in-plane");
  EXPECT_EQ(fit["poses"], 5);
  const Table m = load_table("article_M_" + pair + ".csv");
  const int fitted_row[2] = {0, 2};
  for (std::size_t r = 0; r < 2; ++r) {
    for (std::size_t c = 0; c < 4; ++c) {
      const double published = m.rows[r][c];
      const double ours = c < 3 ? fit["matrix"][fitted_row[r]][c].get<double>()
                                : fit["offset_g"][fitted_row[r]].get<double>();
      const double tolerance = std::abs(published) > 0.05 ? 0.002 * std::abs(published) : 1e-3;
      EXPECT_NEAR(ours, published, tolerance) << "M_" << pair << " row " << r << " col " << c;
    }
  }
  // The Y row is discarded by the in-plane method.
  for (int c = 0; c < 3; ++c) EXPECT_EQ(fit["matrix"][1][c].get<double>(), 0.0);
  // Measured residuals 0.14 to 0.96 mg: good, by the same numbers the core
  // test asserts.
  EXPECT_GT(fit["rms_residual_g"].get<double>(), 1e-4);
  EXPECT_LT(fit["rms_residual_g"].get<double>(), 1.5e-3);
  EXPECT_EQ(fit["verdict"], "good") << fit["reason"];
  EXPECT_EQ(fit["pose_residuals_g"].size(), 5u);
}

INSTANTIATE_TEST_SUITE_P(AllSixPublishedPairs, ArticleTables,
                         ::testing::Values("1D1", "2D1", "1D2", "2D2", "1D3", "2D3"));

TEST(CalibrateSolve, TextOutputShowsMatrixResidualConditionAndVerdict) {
  TempDir dir;
  write_file(dir.file("poses.csv"), article_pose_csv("1D1"));
  const CtlRun run = omegactl(dir, {"calibrate", "solve", "-m", "plane", dir.file("poses.csv")});
  ASSERT_EQ(run.status.code, 0) << run.err;
  EXPECT_THAT(run.out, HasSubstr("K[0] = [  0.926"));
  EXPECT_THAT(run.out, HasSubstr("RMS residual"));
  EXPECT_THAT(run.out, HasSubstr("condition number"));
  EXPECT_THAT(run.out, HasSubstr("verdict: good"));
}

TEST(CalibrateSolve, WritesACalibrationFileWithTheConfigurationAsked) {
  TempDir dir;
  write_file(dir.file("poses.csv"), article_pose_csv("2D1"));
  const std::string out = dir.file("calibration.toml");
  const CtlRun run = omegactl(dir, {"calibrate", "solve", "-m", "plane", dir.file("poses.csv"),
                                    "--sensor", "2", "-o", out, "--accel-range", "2g", "--baseline",
                                    "0.533", "0", "0", "--identity", "article pendulum"});
  ASSERT_EQ(run.status.code, 0) << run.err;
  const CalibrationRecord record = parse_calibration_toml(read_file(out), out);
  EXPECT_EQ(record.method, CalibrationMethod::kInPlane);
  EXPECT_EQ(record.configuration.identity, "article pendulum");
  ASSERT_TRUE(record.configuration.accel_range.has_value());
  EXPECT_EQ(*record.configuration.accel_range, AccelRange::k2g);
  ASSERT_TRUE(record.configuration.baseline_m.has_value());
  EXPECT_NEAR(record.configuration.baseline_m->x(), 0.533, 1e-12);
  EXPECT_TRUE(record.set.accel[0].is_identity());
  // Sensor 2's published M_2D1, X row, a_x coefficient.
  EXPECT_NEAR(record.set.accel[1].matrix(0, 0), load_table("article_M_2D1.csv").rows[0][0],
              0.002 * std::abs(load_table("article_M_2D1.csv").rows[0][0]));
  ASSERT_EQ(record.accel_fits[1].size(), 1u);
  EXPECT_EQ(record.accel_fits[1][0].pose_residuals.size(), 5u);
}

TEST(CalibrateSolve, SixPositionRecoversAKnownSensorExactly) {
  // A sensor with gain G and bias b read at the six ideal positions and two
  // diagonal ones: six reproduces K = G^-1, c = -G^-1 b.
  Mat3 gain;
  gain << 1.02, 0.01, -0.005, 0.004, 0.97, 0.012, -0.008, 0.006, 1.01;
  const Vec3 bias(0.03, -0.02, 0.05);  // g
  std::vector<Vec3> refs = {Vec3::UnitX(),
                            -Vec3::UnitX(),
                            Vec3::UnitY(),
                            -Vec3::UnitY(),
                            Vec3::UnitZ(),
                            -Vec3::UnitZ(),
                            Vec3(1, 1, 1).normalized(),
                            Vec3(-1, 1, -1).normalized()};
  std::string csv = "meas_x,meas_y,meas_z,ref_x,ref_y,ref_z\n";  // any column order
  for (const Vec3& r : refs) {
    const Vec3 m = gain * r + bias;
    csv += fmt::format("{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}\n", m.x(), m.y(), m.z(),
                       r.x(), r.y(), r.z());
  }
  TempDir dir;
  write_file(dir.file("six.csv"), csv);
  const CtlRun run =
      omegactl(dir, {"calibrate", "solve", "-m", "six", dir.file("six.csv"), "--json"});
  ASSERT_EQ(run.status.code, 0) << run.err;
  const nlohmann::json fit = nlohmann::json::parse(run.out);
  EXPECT_EQ(fit["method"], "six-position");
  const Mat3 k = gain.inverse();
  const Vec3 c = -k * bias;
  for (int r = 0; r < 3; ++r) {
    for (int col = 0; col < 3; ++col) EXPECT_NEAR(fit["matrix"][r][col], k(r, col), 1e-12);
    EXPECT_NEAR(fit["offset_g"][r], c(r), 1e-12);
  }
  EXPECT_LT(fit["rms_residual_g"].get<double>(), 1e-12);
  EXPECT_EQ(fit["verdict"], "good");
}

TEST(CalibrateSolve, RelativeMapsSensorTwoOntoSensorOne) {
  // Sensor 1 is the reference; sensor 2 is rotated 5 degrees about Z and
  // scaled by 1 %: relative finds the map from sensor 2 to sensor 1.
  const Mat3 rot = Eigen::AngleAxisd(5.0 * kDegToRad, Vec3::UnitZ()).toRotationMatrix();
  std::string csv = "ref_x,ref_y,ref_z,meas_x,meas_y,meas_z\n";
  const std::vector<Vec3> poses = {Vec3(0, 0, 1),     Vec3(0, 0, -1), Vec3(1, 0, 0),
                                   Vec3(0, 1, 0),     Vec3(-1, 0, 0), Vec3(0.6, 0.0, 0.8),
                                   Vec3(0, 0.6, -0.8)};
  for (const Vec3& s1 : poses) {
    const Vec3 s2 = 1.01 * rot * s1;
    csv += fmt::format("{:.17g},{:.17g},{:.17g},{:.17g},{:.17g},{:.17g}\n", s1.x(), s1.y(), s1.z(),
                       s2.x(), s2.y(), s2.z());
  }
  TempDir dir;
  write_file(dir.file("rel.csv"), csv);
  const CtlRun run =
      omegactl(dir, {"calibrate", "solve", "-m", "relative", dir.file("rel.csv"), "--json"});
  ASSERT_EQ(run.status.code, 0) << run.err;
  const nlohmann::json fit = nlohmann::json::parse(run.out);
  const Mat3 expected = (1.01 * rot).inverse();
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c) EXPECT_NEAR(fit["matrix"][r][c], expected(r, c), 1e-9);
  }
  EXPECT_EQ(fit["method"], "relative");
}

TEST(CalibrateSolve, MalformedCsvNamesFileLineColumnAndWhatWasExpected) {
  TempDir dir;
  const std::string path = dir.file("bad.csv");
  write_file(path,
             "# comment\nref_x,ref_y,ref_z,meas_x,meas_y,meas_z\n1,0,0,1,0,0\n0,1,0,0,abc,0\n");
  const CtlRun run = omegactl(dir, {"calibrate", "solve", "-m", "six", path});
  EXPECT_EQ(run.status.code, 1);
  EXPECT_THAT(run.err, HasSubstr(path + ":4: column 5 (meas_y) is \"abc\"; expected a finite "
                                        "number in g"));
}

TEST(CalibrateSolve, DegeneratePosesAreRefusedWithTheCoresReason) {
  TempDir dir;
  const std::string path = dir.file("flat.csv");
  // Every pose with Z up: no spread along X or Y.
  write_file(path,
             "ref_x,ref_y,ref_z,meas_x,meas_y,meas_z\n0,0,1,0,0,1\n0,0,1,0,0,1.001\n"
             "0,0,1,0.001,0,1\n0,0,1,0,0.001,1\n0,0,1,0,0,0.999\n");
  const CtlRun run = omegactl(dir, {"calibrate", "solve", "-m", "relative", path});
  EXPECT_EQ(run.status.code, 1);
  EXPECT_THAT(run.err, HasSubstr(path + ": "));
  EXPECT_THAT(run.err, HasSubstr("relative"));
}

}  // namespace
}  // namespace omega
