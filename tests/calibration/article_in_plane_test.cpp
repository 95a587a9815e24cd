// The article's five-angle in-plane method (method.md section 4, eq. 32-34):
// its published A matrices reproduce its published M matrices, all six pairs.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "calibration_test_support.hpp"
#include "omega/calibration.hpp"

namespace omega {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

// A table of tests/data/calibration: '#' comments, a header row, then rows
// of a label and numbers.
struct Table {
  std::vector<std::string> header;
  std::vector<std::string> labels;
  std::vector<std::vector<double>> rows;
};

std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  for (std::string cell; std::getline(ss, cell, ',');) out.push_back(cell);
  return out;
}

Table load_table(const std::string& name) {
  const std::string path = std::string(OMEGA_TEST_DATA_DIR) + "/calibration/" + name;
  std::ifstream in(path);
  EXPECT_TRUE(in.good()) << "cannot open " << path;
  Table t;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> cells = split(line);
    if (t.header.empty()) {
      t.header = cells;
      continue;
    }
    t.labels.push_back(cells.at(0));
    std::vector<double> values;
    for (std::size_t i = 1; i < cells.size(); ++i) values.push_back(std::stod(cells[i]));
    EXPECT_EQ(values.size() + 1, t.header.size()) << path << " row " << cells.at(0);
    t.rows.push_back(values);
  }
  return t;
}

std::vector<double> arm_angles_deg(const Table& t) {
  std::vector<double> out;
  for (std::size_t i = 1; i < t.header.size(); ++i) out.push_back(std::stod(t.header[i]));
  return out;
}

std::vector<Vec3> article_references_mps2(const std::vector<double>& angles_deg) {
  std::vector<Vec3> out;
  for (double a : angles_deg) out.push_back(in_plane_reference_mps2(a * kDegToRad));
  return out;
}

// Columns of the article's A (in g) as readings in m/s^2.
std::vector<Vec3> article_readings_mps2(const Table& a) {
  std::vector<Vec3> out;
  for (std::size_t k = 0; k < a.rows.at(0).size(); ++k) {
    out.emplace_back(a.rows[0][k] * kStandardGravity, a.rows[1][k] * kStandardGravity,
                     a.rows[2][k] * kStandardGravity);
  }
  return out;
}

TEST(ArticleInPlane, PrintedIdealMatrixIsCosAndSinOfTheArmAngle) {
  const Table u = load_table("article_U.csv");
  ASSERT_EQ(u.labels, (std::vector<std::string>{"X", "Y", "Z", "1"}));
  const std::vector<double> angles = arm_angles_deg(u);
  ASSERT_EQ(angles.size(), kArticleArmAnglesDeg.size());
  for (std::size_t k = 0; k < angles.size(); ++k) {
    EXPECT_EQ(angles[k], kArticleArmAnglesDeg[k]);
    const Vec3 ref_g = in_plane_reference_mps2(angles[k] * kDegToRad) / kStandardGravity;
    // Printed with six decimals.
    EXPECT_NEAR(ref_g.x(), u.rows[0][k], 5.1e-7);
    EXPECT_EQ(ref_g.y(), 0.0);
    EXPECT_NEAR(ref_g.z(), u.rows[2][k], 5.1e-7);
    EXPECT_EQ(u.rows[3][k], 1.0);
  }
}

class ArticlePair : public ::testing::TestWithParam<const char*> {};

// Tolerance of the requirement: 0.2 % on every entry whose magnitude exceeds
// 0.05, 1e-3 absolute on the others. Measured with the exact cos/sin
// references, the worst entries are 0.0085 % off (M_1D2 Z row, a_y) above
// 0.05 and 1.2e-6 off (M_1D3 X row, a_z) below it: no entry needs an exception.
TEST_P(ArticlePair, FiveAngleFitReproducesThePublishedM) {
  const std::string pair = GetParam();
  const Table a = load_table("article_A_" + pair + ".csv");
  const Table m = load_table("article_M_" + pair + ".csv");
  ASSERT_EQ(a.labels, (std::vector<std::string>{"X", "Y", "Z"}));
  ASSERT_EQ(m.labels, (std::vector<std::string>{"X", "Z"}));

  const CalibrationFit fit =
      fit_in_plane(article_references_mps2(arm_angles_deg(a)), article_readings_mps2(a));
  // Back to the article's units: K is unit-free, the offset column is in g.
  const int fitted_row[2] = {0, 2};
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 4; ++c) {
      const double published = m.rows[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)];
      const double ours = c < 3 ? fit.map.matrix(fitted_row[r], c)
                                : fit.map.offset(fitted_row[r]) / kStandardGravity;
      const double tolerance = std::abs(published) > 0.05 ? 0.002 * std::abs(published) : 1e-3;
      EXPECT_NEAR(ours, published, tolerance) << "M_" << pair << " row " << m.labels[r] << " col "
                                              << m.header[static_cast<std::size_t>(c) + 1];
    }
  }
  // The Y row is zero: the calibration throws away the Y axis.
  EXPECT_EQ(fit.map.matrix.row(1), Eigen::RowVector3d::Zero());
  EXPECT_EQ(fit.map.offset.y(), 0.0);
  EXPECT_EQ(fit.report.method, CalibrationMethod::kInPlane);
  // The poses vary out of the arm's plane only by noise and setting error,
  // which is what the large Y-column entries are fitted to. Measured: 1.6e3
  // (1D3) to 2.0e4 (2D1); a six-position set has 1.7.
  EXPECT_GT(fit.report.condition_number, 1.5e3);
  EXPECT_LT(fit.report.condition_number, 2.1e4);
  // Five poses, four unknowns per row: the fit leaves a residual, which the
  // report carries per pose. Measured: 0.14 mg (2D3) to 0.96 mg (2D1).
  ASSERT_EQ(fit.report.pose_residuals.size(), 5u);
  EXPECT_GT(fit.report.rms_residual / kStandardGravity, 1e-4);
  EXPECT_LT(fit.report.rms_residual / kStandardGravity, 1.5e-3);
}

INSTANTIATE_TEST_SUITE_P(AllSixPublishedPairs, ArticlePair,
                         ::testing::Values("1D1", "2D1", "1D2", "2D2", "1D3", "2D3"));

TEST(InPlane, IdealPlanarReadingsAreRefusedWithTheReason) {
  // Noise-free readings of an in-plane set lie exactly in a plane (an affine
  // image of the arm's plane), so eq. 32's (A A^T) is singular.
  const test::SensorModel sensor = test::example_sensor(kStandardGravity);
  std::vector<double> angles(kArticleArmAnglesDeg.begin(), kArticleArmAnglesDeg.end());
  const std::vector<Vec3> refs = article_references_mps2(angles);
  std::vector<Vec3> reads;
  for (const Vec3& r : refs) reads.push_back(sensor.read(r));
  std::string msg;
  try {
    (void)fit_in_plane(refs, reads);
  } catch (const CalibrationError& e) {
    msg = e.what();
  }
  EXPECT_THAT(msg, AllOf(HasSubstr("in-plane fit: in the 5 poses, the readings lie in a plane"),
                         HasSubstr("(A A^T) is singular"),
                         HasSubstr("Use the six-position or the relative calibration")));
}

TEST(InPlane, RefusesReferencesOutOfTheXZPlane) {
  std::vector<Vec3> refs = article_references_mps2({45, 30, 0, -30, -45});
  refs[1].y() = 0.5;
  std::string msg;
  try {
    (void)fit_in_plane(refs, refs);
  } catch (const CalibrationError& e) {
    msg = e.what();
  }
  EXPECT_THAT(msg, AllOf(HasSubstr("pose 2's reference ("), HasSubstr("has a Y component"),
                         HasSubstr("use fit_affine")));
}

TEST(InPlane, RefusesFewerThanFourArmAngles) {
  const std::vector<Vec3> refs = article_references_mps2({45, 0, -45});
  std::string msg;
  try {
    (void)fit_in_plane(refs, refs);
  } catch (const CalibrationError& e) {
    msg = e.what();
  }
  EXPECT_THAT(msg, AllOf(HasSubstr("3 poses given, at least 4"),
                         HasSubstr("Take at least four arm angles")));
}

}  // namespace
}  // namespace omega
