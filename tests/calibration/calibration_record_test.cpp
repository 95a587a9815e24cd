// The calibration record in TOML: exact round trip, and errors that name the
// source, line, key, the value given and what is allowed.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "calibration_test_support.hpp"
#include "omega/calibration.hpp"
#include "omega/calibration_record.hpp"

namespace omega {
namespace {

using ::testing::AllOf;
using ::testing::HasSubstr;

std::chrono::sys_seconds may_first_2024() {
  using namespace std::chrono;
  return sys_days{year{2024} / 5 / 1} + hours{12} + minutes{34} + seconds{56};
}

SixPositionReadings six(const test::SensorModel& s, double m) {
  return SixPositionReadings{s.read(Vec3::UnitX() * m), s.read(-Vec3::UnitX() * m),
                             s.read(Vec3::UnitY() * m), s.read(-Vec3::UnitY() * m),
                             s.read(Vec3::UnitZ() * m), s.read(-Vec3::UnitZ() * m)};
}

// A record as a calibration run makes it, from real fits with noisy data, so
// that every number has all its digits.
CalibrationRecord example_record() {
  std::mt19937_64 rng(3);
  const auto noisy = [&rng](SixPositionReadings r, double sigma) {
    for (Vec3* v : {&r.plus_x, &r.minus_x, &r.plus_y, &r.minus_y, &r.plus_z, &r.minus_z}) {
      *v += test::gaussian(rng, sigma);
    }
    return r;
  };
  CalibrationRecord rec;
  rec.method = CalibrationMethod::kRelative;
  rec.created_utc = may_first_2024();
  rec.configuration.identity = "pendulum rig \"B\", arm 2\\3";
  rec.configuration.accel_range = AccelRange::k4g;
  rec.configuration.gyro_range = GyroRange::k500dps;
  rec.configuration.sample_rate_hz = 1000.0;
  rec.configuration.baseline_m = Vec3(0.533, 0.0, -0.0021);
  for (std::size_t i = 0; i < 2; ++i) {
    const auto v = static_cast<int>(i);
    const CalibrationFit accel = fit_six_position_accel(
        noisy(six(test::example_sensor(kStandardGravity, v), kStandardGravity), 2e-3));
    const CalibrationFit gyro =
        fit_six_position_gyro(noisy(six(test::example_sensor(0.2, v), 1.5), 1e-4), 1.5);
    rec.set.accel[i] = accel.map;
    rec.set.gyro[i] = gyro.map;
    rec.accel_fits[i].push_back(accel.report);
    rec.gyro_fits[i].push_back(gyro.report);
  }
  // Sensor 2's accelerometer: relative fit on top of its own.
  std::vector<Vec3> s1;
  std::vector<Vec3> s2;
  const Mat3 mounting = test::rotation(Vec3(0.1, 0.9, 0.2), 1.7 * kDegToRad);
  for (const Mat3& r : test::random_orientations(6, 9)) {
    const Vec3 f = test::gravity_in_body(r);
    s1.push_back(f + test::gaussian(rng, 2e-3));
    s2.push_back(mounting * f + Vec3(0.01, 0.0, -0.02) + test::gaussian(rng, 2e-3));
  }
  const CalibrationFit rel = fit_relative_accel(s1, s2);
  rec.set = compose_relative_accel(rec.set, rel.map);
  rec.accel_fits[1].push_back(rel.report);
  return rec;
}

void expect_same(const FitReport& a, const FitReport& b) {
  EXPECT_EQ(a.method, b.method);
  EXPECT_EQ(a.rms_residual, b.rms_residual);
  EXPECT_EQ(a.condition_number, b.condition_number);
  ASSERT_EQ(a.pose_residuals.size(), b.pose_residuals.size());
  for (std::size_t k = 0; k < a.pose_residuals.size(); ++k) {
    EXPECT_EQ(a.pose_residuals[k], b.pose_residuals[k]);
  }
}

void expect_same(const CalibrationRecord& a, const CalibrationRecord& b) {
  EXPECT_EQ(a.method, b.method);
  EXPECT_EQ(a.created_utc, b.created_utc);
  EXPECT_EQ(a.addresses, b.addresses);
  EXPECT_EQ(a.configuration.identity, b.configuration.identity);
  EXPECT_EQ(a.configuration.accel_range, b.configuration.accel_range);
  EXPECT_EQ(a.configuration.gyro_range, b.configuration.gyro_range);
  EXPECT_EQ(a.configuration.sample_rate_hz, b.configuration.sample_rate_hz);
  EXPECT_EQ(a.configuration.baseline_m, b.configuration.baseline_m);
  for (std::size_t i = 0; i < 2; ++i) {
    // Bit for bit: doubles are written in their shortest exact form.
    EXPECT_EQ(a.set.accel[i].matrix, b.set.accel[i].matrix);
    EXPECT_EQ(a.set.accel[i].offset, b.set.accel[i].offset);
    EXPECT_EQ(a.set.gyro[i].matrix, b.set.gyro[i].matrix);
    EXPECT_EQ(a.set.gyro[i].offset, b.set.gyro[i].offset);
    ASSERT_EQ(a.accel_fits[i].size(), b.accel_fits[i].size());
    for (std::size_t k = 0; k < a.accel_fits[i].size(); ++k) {
      expect_same(a.accel_fits[i][k], b.accel_fits[i][k]);
    }
    ASSERT_EQ(a.gyro_fits[i].size(), b.gyro_fits[i].size());
    for (std::size_t k = 0; k < a.gyro_fits[i].size(); ++k) {
      expect_same(a.gyro_fits[i][k], b.gyro_fits[i][k]);
    }
  }
}

std::string parse_error(const std::string& text, std::string_view source = "cal.toml") {
  try {
    (void)parse_calibration_toml(text, source);
  } catch (const CalibrationError& e) {
    return e.what();
  }
  return "";
}

// The 1-based line on which `needle` first occurs in `text`.
int line_of(const std::string& text, const std::string& needle, std::size_t from = 0) {
  const std::size_t at = text.find(needle, from);
  EXPECT_NE(at, std::string::npos) << needle;
  int line = 1;
  for (std::size_t i = 0; i < at && i < text.size(); ++i) line += text[i] == '\n';
  return line;
}

std::string replaced(std::string text, const std::string& from, const std::string& to,
                     std::size_t start = 0) {
  const std::size_t at = text.find(from, start);
  EXPECT_NE(at, std::string::npos) << from;
  if (at != std::string::npos) text.replace(at, from.size(), to);
  return text;
}

std::string where(const std::string& text, const std::string& needle, std::size_t from = 0) {
  return "cal.toml:" + std::to_string(line_of(text, needle, from)) + ": ";
}

TEST(CalibrationRecord, DigestIsFnv1a64OfTheBytes) {
  // The published FNV-1a 64 test vectors (Fowler, Noll, Vo).
  EXPECT_EQ(fnv1a64_hex(""), "cbf29ce484222325");
  EXPECT_EQ(fnv1a64_hex("a"), "af63dc4c8601ec8c");
  EXPECT_EQ(fnv1a64_hex("foobar"), "85944171f73967e8");
}

TEST(CalibrationRecord, RoundTripsExactly) {
  const CalibrationRecord rec = example_record();
  const std::string text = write_calibration_toml(rec);
  const CalibrationRecord back = parse_calibration_toml(text, "cal.toml");
  expect_same(rec, back);
  EXPECT_EQ(write_calibration_toml(back), text);
}

TEST(CalibrationRecord, WritesTheDocumentedLayout) {
  const std::string text = write_calibration_toml(example_record());
  EXPECT_THAT(text,
              AllOf(HasSubstr("\nformat_version = 1\n"), HasSubstr("\nmethod = \"relative\"\n"),
                    HasSubstr("\ncreated_utc = 2024-05-01T12:34:56Z\n"),
                    HasSubstr("\naccel_range = \"4g\"\n"), HasSubstr("\ngyro_range = \"500\""),
                    HasSubstr("\nbaseline_m = [0.533, 0.0, -0.0021]"),
                    HasSubstr("\naddress = 0x68\n"), HasSubstr("\naddress = 0x69\n"),
                    HasSubstr("\noffset_mps2 = ["), HasSubstr("\noffset_radps = ["),
                    HasSubstr("\n[[sensor.accel.fit]]\nmethod = \"six-position\"\n"),
                    HasSubstr("\n[[sensor.accel.fit]]\nmethod = \"relative\"\n"),
                    HasSubstr("\nrms_residual_mps2 = "), HasSubstr("\nrms_residual_radps = "),
                    HasSubstr("\npose_residuals_mps2 = [\n")));
  // Sensor 1 before sensor 2.
  EXPECT_LT(text.find("address = 0x68"), text.find("address = 0x69"));
}

TEST(CalibrationRecord, MinimalRecordWithIdentityMapsRoundTrips) {
  CalibrationRecord rec;
  rec.method = CalibrationMethod::kSixPosition;
  const std::string text = write_calibration_toml(rec);
  EXPECT_THAT(text, HasSubstr("created_utc = 1970-01-01T00:00:00Z"));
  expect_same(rec, parse_calibration_toml(text, "minimal"));
}

TEST(CalibrationRecord, InPlaneAccelMatrixMayDropItsYAxisOthersMayNot) {
  CalibrationRecord rec;
  rec.method = CalibrationMethod::kInPlane;
  std::vector<Vec3> refs;
  std::vector<Vec3> reads;
  std::mt19937_64 rng(1);
  for (double a : kArticleArmAnglesDeg) {
    refs.push_back(in_plane_reference_mps2(a * kDegToRad));
    reads.push_back(test::example_sensor(kStandardGravity).read(refs.back()) +
                    test::gaussian(rng, 2e-3));
  }
  const CalibrationFit fit = fit_in_plane(refs, reads);
  rec.set.accel[0] = fit.map;
  rec.accel_fits[0].push_back(fit.report);
  const std::string text = write_calibration_toml(rec);
  expect_same(rec, parse_calibration_toml(text, "plane.toml"));

  // The same rank-2 matrix claimed by a six-position fit is refused.
  const std::string lying =
      replaced(text, "method = \"in-plane\"\nrms", "method = \"six-position\"\nrms");
  EXPECT_THAT(
      parse_error(lying),
      AllOf(HasSubstr(where(lying, "matrix = [")), HasSubstr("sensor[0].accel.matrix: is singular"),
            HasSubstr("only an accelerometer map fitted with the in-plane method")));
}

TEST(CalibrationRecordErrors, MissingKeyNamesSourceLineAndKey) {
  const std::string text = write_calibration_toml(example_record());
  const std::size_t sensor2 = text.find("# Sensor 2");
  const std::size_t offset_line = text.find("offset_mps2 = [", sensor2);
  const std::string broken =
      text.substr(0, offset_line) + text.substr(text.find('\n', offset_line) + 1);
  EXPECT_THAT(parse_error(broken),
              AllOf(HasSubstr(where(broken, "[sensor.accel]", sensor2)),
                    HasSubstr("sensor[1].accel.offset_mps2: missing"),
                    HasSubstr("Allowed: an array of 3 finite numbers (m/s^2)")));
  const std::string no_version = replaced(text, "format_version = 1\n", "");
  EXPECT_THAT(parse_error(no_version), AllOf(HasSubstr("format_version: missing")));
}

TEST(CalibrationRecordErrors, WrongTypeShowsTheValueGivenAndWhatIsAllowed) {
  const std::string text = write_calibration_toml(example_record());
  const std::size_t gyro = text.find("[sensor.gyro]");
  const std::size_t matrix = text.find("matrix = [", gyro);
  const std::string broken = text.substr(0, matrix) + "matrix = \"identity\"\n" +
                             text.substr(text.find(",\n]\n", matrix) + 4);
  EXPECT_THAT(parse_error(broken),
              AllOf(HasSubstr(where(broken, "matrix = \"identity\"")),
                    HasSubstr("sensor[0].gyro.matrix: wrong type; got 'identity' (a string)"),
                    HasSubstr("Allowed: an array of 3 rows, each an array of 3 finite numbers")));

  const std::string address = replaced(text, "address = 0x69", "address = \"0x69\"");
  EXPECT_THAT(parse_error(address),
              AllOf(HasSubstr(where(address, "address = \"0x69\"")),
                    HasSubstr("sensor[1].address: wrong type; got '0x69' (a string)"),
                    HasSubstr("an integer I2C address from 0x08 to 0x77")));

  const std::string range = replaced(text, "accel_range = \"4g\"", "accel_range = \"3g\"");
  EXPECT_THAT(parse_error(range),
              AllOf(HasSubstr("configuration.accel_range: no such range; got '3g' (a string)"),
                    HasSubstr(R"(one of "2g", "4g", "8g" or "16g")")));
}

TEST(CalibrationRecordErrors, NonFiniteNumber) {
  const std::string text = write_calibration_toml(example_record());
  const std::size_t at = text.find("offset_radps = [");
  const std::string broken =
      text.substr(0, at) + "offset_radps = [0.0, nan, 0.0]" + text.substr(text.find('\n', at));
  EXPECT_THAT(parse_error(broken),
              AllOf(HasSubstr(where(broken, "offset_radps = [0.0, nan")),
                    HasSubstr("sensor[0].gyro.offset_radps[1]: not a finite number; got nan"),
                    HasSubstr("(rad/s)")));
  const std::string inf_cond = replaced(text, "condition_number = ", "condition_number = inf #");
  EXPECT_THAT(parse_error(inf_cond),
              AllOf(HasSubstr("sensor[0].accel.fit[0].condition_number: not a finite number; "
                              "got inf"),
                    HasSubstr("a finite number >= 1")));
}

TEST(CalibrationRecordErrors, SingularMatrix) {
  const std::string text = write_calibration_toml(example_record());
  const std::size_t at = text.find("matrix = [");
  const std::string broken = text.substr(0, at) +
                             "matrix = [[1.0, 2.0, 3.0], [2.0, 4.0, 6.0], [0.0, 0.0, 1.0]]\n" +
                             text.substr(text.find(",\n]\n", at) + 4);
  EXPECT_THAT(parse_error(broken),
              AllOf(HasSubstr(where(broken, "matrix = [[1.0, 2.0")),
                    HasSubstr("sensor[0].accel.matrix: is singular (singular values"),
                    HasSubstr("a calibration matrix must be invertible")));
}

TEST(CalibrationRecordErrors, NewerFormatVersionIsAClearErrorBeforeAnythingElse) {
  const std::string text = write_calibration_toml(example_record());
  // A newer format may have renamed anything: the version is what is reported.
  std::string newer = replaced(text, "format_version = 1", "format_version = 2");
  newer = replaced(newer, "[configuration]", "[setup]");
  EXPECT_THAT(parse_error(newer, "/etc/omegad/calibration.toml"),
              AllOf(HasSubstr("/etc/omegad/calibration.toml:" +
                              std::to_string(line_of(newer, "format_version")) +
                              ": format_version: the file is in a newer format than this omegad "
                              "reads (up to 1)"),
                    HasSubstr("got 2 (an integer)")));
  EXPECT_THAT(parse_error(replaced(text, "format_version = 1", "format_version = 0")),
              HasSubstr("format_version: no such format version; got 0"));
}

TEST(CalibrationRecordErrors, UnknownKeySyntaxErrorDateAndDuplicateAddress) {
  const std::string text = write_calibration_toml(example_record());
  const std::string typo = replaced(text, "offset_mps2 = [", "offest_mps2 = [");
  EXPECT_THAT(parse_error(typo), AllOf(HasSubstr(where(typo, "offest_mps2")),
                                       HasSubstr("sensor[0].accel.offest_mps2: unknown key"),
                                       HasSubstr("only matrix, offset_mps2, fit")));

  const std::string syntax = replaced(text, "format_version = 1", "format_version = = 1");
  EXPECT_THAT(parse_error(syntax),
              AllOf(HasSubstr("cal.toml:" + std::to_string(line_of(syntax, "format_version"))),
                    HasSubstr("not valid TOML")));

  const std::string local = replaced(text, "12:34:56Z", "12:34:56");
  EXPECT_THAT(parse_error(local),
              AllOf(HasSubstr("created_utc: a local date-time has no time zone"),
                    HasSubstr("2024-05-01T12:00:00Z")));
  const std::string offset = replaced(text, "12:34:56Z", "12:34:56+02:00");
  EXPECT_THAT(parse_error(offset), HasSubstr("created_utc: not in UTC"));

  const std::string same = replaced(text, "address = 0x69", "address = 0x68");
  EXPECT_THAT(parse_error(same),
              AllOf(HasSubstr(where(same, "address = 0x68", text.find("# Sensor 2"))),
                    HasSubstr("sensor[1].address: the same as sensor 1's")));

  const std::string one_sensor = text.substr(0, text.find("# Sensor 2"));
  EXPECT_THAT(parse_error(one_sensor), HasSubstr("sensor: wrong number of sensors (1)"));
}

TEST(CalibrationRecordErrors, WriterRefusesWhatTheReaderWouldRefuse) {
  CalibrationRecord rec = example_record();
  rec.set.gyro[1].matrix.row(2) = rec.set.gyro[1].matrix.row(0);
  EXPECT_THROW(
      {
        try {
          (void)write_calibration_toml(rec);
        } catch (const CalibrationError& e) {
          EXPECT_THAT(e.what(), AllOf(HasSubstr("cannot write calibration record"),
                                      HasSubstr("sensor[1].gyro.matrix is singular")));
          throw;
        }
      },
      CalibrationError);
  rec = example_record();
  rec.set.accel[0].offset.x() = std::nan("");
  EXPECT_THROW((void)write_calibration_toml(rec), CalibrationError);
  rec = example_record();
  rec.addresses = {0x69, 0x69};
  EXPECT_THROW((void)write_calibration_toml(rec), CalibrationError);
  rec = example_record();
  rec.configuration.identity = "\xff\xfe";  // not UTF-8: would not read back
  EXPECT_THROW((void)write_calibration_toml(rec), CalibrationError);
}

TEST(ConfigurationMismatch, NamesEachDifferingKeyWithBothValues) {
  CalibrationConfig recorded;
  recorded.identity = "rig A";
  recorded.accel_range = AccelRange::k2g;
  recorded.gyro_range = GyroRange::k250dps;
  recorded.sample_rate_hz = 1000.0;
  recorded.baseline_m = Vec3(0.533, 0.0, 0.0);
  EXPECT_EQ(configuration_mismatch(recorded, recorded), std::nullopt);

  CalibrationConfig running = recorded;
  running.accel_range = AccelRange::k4g;
  running.baseline_m = Vec3(0.833, 0.0, 0.0);
  const auto msg = configuration_mismatch(recorded, running);
  ASSERT_TRUE(msg.has_value());
  EXPECT_THAT(*msg,
              AllOf(HasSubstr("accel_range was \"2g\" at calibration, is \"4g\" now"),
                    HasSubstr("baseline_m was [0.533, 0, 0] at calibration, is [0.833, 0, 0]")));
  EXPECT_THAT(*msg, ::testing::Not(HasSubstr("gyro_range")));

  // Keys not recorded on either side are not compared.
  CalibrationConfig sparse;
  sparse.gyro_range = GyroRange::k250dps;
  EXPECT_EQ(configuration_mismatch(sparse, running), std::nullopt);
}

}  // namespace
}  // namespace omega
