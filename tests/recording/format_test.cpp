// The recording format: header and pairs read back bit for bit, a cut-off
// last line ignored, anything else that does not parse refused by line.
#include <fmt/format.h>
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <vector>

#include "omega/pipeline.hpp"
#include "omega/units.hpp"
#include "recording/reader.hpp"
#include "recording/simulate.hpp"
#include "recording/writer.hpp"
#include "recording_test_support.hpp"

namespace omega::recording {
namespace {

using ::testing::HasSubstr;
using testing::same_bits;
using testing::same_vec;
using testing::TempFile;

RecordingHeader awkward_header() {
  RecordingHeader h;
  h.created_utc = "2026-12-14T18:00:00Z";
  h.source = "a test\nwith a newline";
  h.simulated = true;
  h.sample_rate_hz = 333.3333333333333;
  h.accel_range = AccelRange::k8g;
  h.gyro_range = GyroRange::k1000dps;
  h.filter_order = 3;
  h.filter_cutoff_hz = 7.123456789012345;
  h.estimator_kind = "centripetal";
  h.baseline_m = Vec3(0.1 + 0.2, -1e-17, 1.0 / 3.0);
  h.sign_axis = Vec3(0.0, -1.0, 0.0);
  h.accel_noise_bandwidth_hz = 184.0 * 1.5707963267948966;
  h.accel_bias_sigma_mps2 = 0.15000000000000002;
  h.accel_scale_sigma = 1.0 / 300.0;
  h.accel_misalignment_sigma_rad = 0.019198621771937624;
  h.max_gap_s = 0.3;
  h.hold_on_tag_mismatch = false;
  h.sign_from_gyro = true;
  h.gyro_bias_bound_radps = 2.0 * kDegToRad;
  h.calibration_applied = true;
  h.calibration_file = "/var/lib/omegad/calibration.toml";
  h.calibration_method = "relative";
  h.calibration_created_utc = "2026-12-01T10:00:00Z";
  h.calibration_identity = "arm B, bolt 3";
  h.calibration_digest = "5c1e0b0000000001";
  for (std::size_t i = 0; i < 2; ++i) {
    const double k = static_cast<double>(i + 1);
    h.calibration.accel[i].matrix << 1.0 + k / 7.0, 1e-3 / k, -2e-3, 0.0, 0.99, 1.0 / 9.0, 5e-300,
        -0.0, 1.01;
    h.calibration.accel[i].offset = Vec3(0.049 * k, -0.02, 1.0 / 11.0);
    h.calibration.gyro[i].matrix = Mat3::Identity() * (1.0 + 1e-15 * k);
    h.calibration.gyro[i].offset = Vec3(-1e-4, 2e-4 / 3.0, 0.0);
  }
  h.reference = ReferenceSource::kTruth;
  h.extra["later_key"] = "kept as read";
  return h;
}

/// Simulated pairs with corner cases mixed in: flags, saturation, tags, NaN reference.
std::vector<RecordedPair> sample_rows() {
  SimulateOptions options;
  options.seconds = 0.5;
  options.hold_s = 0.1;
  const sim::PairGenerator generator = make_simulation(options);
  std::vector<RecordedPair> rows;
  for (std::uint64_t k = 0; k < simulation_pairs(options); ++k) {
    rows.push_back(simulated_row(generator, k, Vec3::UnitY()));
  }
  RecordedPair& odd = rows[7];
  odd.pair.flags = kPairHardwareSync | kPairTagMismatch | kPairOverrun | kPairSensorRecovered;
  odd.pair.fsync_tag = {1, 0};
  odd.pair.read_done_ns = {odd.pair.tick_ns + 1'040'123, odd.pair.tick_ns + 1'480'999};
  odd.pair.raw[1].accel = {32767, -32768, 0};
  odd.pair.raw[1].temperature = -5000;
  odd.pair.imu[1].accel_saturated = true;
  odd.pair.imu[0].gyro_saturated = true;
  odd.pair.imu[0].accel_mps2 = Vec3(-0.0, 1e-310, std::numeric_limits<double>::max());
  odd.ref_omega = std::numeric_limits<double>::quiet_NaN();
  rows[8].pair.flags = kPairSensorFault;
  return rows;
}

void write_rows(const std::string& path, const RecordingHeader& header,
                const std::vector<RecordedPair>& rows) {
  RecordingWriter writer(path, header, false);
  for (const RecordedPair& row : rows) writer.append(row);
  writer.close();
  EXPECT_EQ(writer.rows(), rows.size());
}

void expect_same_pair(const RecordedPair& a, const RecordedPair& b) {
  const SamplePair& p = a.pair;
  const SamplePair& q = b.pair;
  EXPECT_EQ(p.seq, q.seq);
  EXPECT_EQ(p.tick_ns, q.tick_ns);
  EXPECT_EQ(p.read_done_ns, q.read_done_ns);
  EXPECT_EQ(p.fsync_tag, q.fsync_tag);
  EXPECT_EQ(p.flags, q.flags);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(p.raw[i].accel, q.raw[i].accel);
    EXPECT_EQ(p.raw[i].gyro, q.raw[i].gyro);
    EXPECT_EQ(p.raw[i].temperature, q.raw[i].temperature);
    EXPECT_TRUE(same_vec(p.imu[i].accel_mps2, q.imu[i].accel_mps2)) << "seq " << p.seq;
    EXPECT_TRUE(same_vec(p.imu[i].gyro_radps, q.imu[i].gyro_radps)) << "seq " << p.seq;
    EXPECT_TRUE(same_bits(p.imu[i].temperature_c, q.imu[i].temperature_c));
    EXPECT_EQ(p.imu[i].accel_saturated, q.imu[i].accel_saturated);
    EXPECT_EQ(p.imu[i].gyro_saturated, q.imu[i].gyro_saturated);
  }
  EXPECT_TRUE(same_bits(a.ref_omega, b.ref_omega)) << a.ref_omega << " vs " << b.ref_omega;
}

TEST(RecordingFormat, HeaderAndPairsReadBackBitForBit) {
  TempFile file("run.csv");
  const RecordingHeader header = awkward_header();
  const std::vector<RecordedPair> rows = sample_rows();
  ASSERT_EQ(rows.size(), 600u);
  write_rows(file.path(), header, rows);

  RecordingReader reader(file.path());
  const RecordingHeader& h = reader.header();
  EXPECT_EQ(h.version, kFormatVersion);
  EXPECT_EQ(h.created_utc, header.created_utc);
  EXPECT_EQ(h.source, "a test with a newline") << "a value stays on its line";
  EXPECT_TRUE(h.simulated);
  EXPECT_TRUE(same_bits(h.sample_rate_hz, header.sample_rate_hz));
  EXPECT_EQ(h.accel_range, AccelRange::k8g);
  EXPECT_EQ(h.gyro_range, GyroRange::k1000dps);
  EXPECT_EQ(h.filter_order, 3);
  EXPECT_TRUE(same_bits(h.filter_cutoff_hz, header.filter_cutoff_hz));
  EXPECT_EQ(h.estimator_kind, "centripetal");
  EXPECT_TRUE(same_vec(h.baseline_m, header.baseline_m));
  EXPECT_TRUE(same_vec(h.sign_axis, header.sign_axis));
  EXPECT_TRUE(same_bits(h.accel_noise_bandwidth_hz, header.accel_noise_bandwidth_hz));
  EXPECT_TRUE(same_bits(h.accel_bias_sigma_mps2, header.accel_bias_sigma_mps2));
  EXPECT_TRUE(same_bits(h.accel_scale_sigma, header.accel_scale_sigma));
  EXPECT_TRUE(same_bits(h.accel_misalignment_sigma_rad, header.accel_misalignment_sigma_rad));
  EXPECT_TRUE(same_bits(h.max_gap_s, 0.3));
  EXPECT_FALSE(h.hold_on_tag_mismatch);
  EXPECT_TRUE(h.sign_from_gyro);
  EXPECT_TRUE(same_bits(h.gyro_bias_bound_radps, header.gyro_bias_bound_radps));
  EXPECT_TRUE(h.calibration_applied);
  EXPECT_EQ(h.calibration_file, header.calibration_file);
  EXPECT_EQ(h.calibration_method, "relative");
  EXPECT_EQ(h.calibration_created_utc, header.calibration_created_utc);
  EXPECT_EQ(h.calibration_identity, "arm B, bolt 3");
  EXPECT_EQ(h.calibration_digest, header.calibration_digest);
  for (std::size_t i = 0; i < 2; ++i) {
    for (int r = 0; r < 3; ++r) {
      EXPECT_TRUE(same_vec(h.calibration.accel[i].matrix.row(r).transpose(),
                           header.calibration.accel[i].matrix.row(r).transpose()));
      EXPECT_TRUE(same_vec(h.calibration.gyro[i].matrix.row(r).transpose(),
                           header.calibration.gyro[i].matrix.row(r).transpose()));
    }
    EXPECT_TRUE(same_vec(h.calibration.accel[i].offset, header.calibration.accel[i].offset));
    EXPECT_TRUE(same_vec(h.calibration.gyro[i].offset, header.calibration.gyro[i].offset));
  }
  EXPECT_EQ(h.reference, ReferenceSource::kTruth);
  EXPECT_EQ(h.extra.at("later_key"), "kept as read");
  ASSERT_TRUE(reader.has_reference());

  RecordedPair row;
  std::size_t n = 0;
  while (reader.next(row)) {
    ASSERT_LT(n, rows.size());
    expect_same_pair(row, rows[n]);
    ++n;
  }
  EXPECT_EQ(n, rows.size());
  EXPECT_FALSE(reader.truncated());
}

// The estimators' error model travels with the recording, so a replay is
// told what the daemon was; a recording from before the keys was made with
// the defaults.
TEST(RecordingFormat, TheResidualsTheEstimatorWasToldReachTheReplay) {
  RecordingHeader older;
  parse_header_line("# sample_rate_hz = 400", older, "old.csv:2");
  const PipelineConfig from_older = pipeline_config(older);
  EXPECT_DOUBLE_EQ(from_older.estimators.accel_errors.bias_sigma_mps2, 5e-3 * kStandardGravity);
  EXPECT_DOUBLE_EQ(from_older.estimators.accel_errors.scale_sigma, 0.005);
  EXPECT_DOUBLE_EQ(from_older.estimators.accel_errors.misalignment_sigma_rad, 0.3 * kDegToRad);

  // What a daemon told about a hurried calibration writes, a replay reads.
  PipelineConfig live;
  set_residuals(live.estimators.accel_errors,
                {.bias_mg = 15.0, .scale_percent = 1.0, .misalignment_deg = 1.0});
  live.max_gap_s = 0.5;
  RecordingHeader told;
  set_pipeline(told, live);
  RecordingHeader read;
  const std::string text = format_header(told);
  std::size_t line_start = text.find('\n') + 1;
  for (std::size_t end; (end = text.find('\n', line_start)) != std::string::npos;
       line_start = end + 1) {
    const std::string_view line = std::string_view(text).substr(line_start, end - line_start);
    if (line.starts_with('#')) parse_header_line(line, read, "x");
  }
  const PipelineConfig replayed = pipeline_config(read);
  EXPECT_EQ(replayed.estimators.accel_errors.bias_sigma_mps2,
            live.estimators.accel_errors.bias_sigma_mps2);
  EXPECT_EQ(replayed.estimators.accel_errors.scale_sigma, live.estimators.accel_errors.scale_sigma);
  EXPECT_EQ(replayed.estimators.accel_errors.misalignment_sigma_rad,
            live.estimators.accel_errors.misalignment_sigma_rad);
  EXPECT_EQ(replayed.max_gap_s, 0.5);

  RecordingHeader zero;
  parse_header_line("# accel_bias_sigma_mps2 = 0", zero, "bad.csv:2");
  try {
    const Pipeline refused(pipeline_config(zero));
    ADD_FAILURE() << "a zero residual was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_THAT(e.what(), ::testing::HasSubstr("calibration residuals"));
  }
}

TEST(RecordingFormat, CutOffLastLineIsIgnoredAndCounted) {
  TempFile file("cut.csv");
  RecordingHeader header = awkward_header();
  const std::vector<RecordedPair> rows = sample_rows();
  write_rows(file.path(), header, rows);
  // A crash in the middle of the last row: 20 bytes of it (and its newline) lost.
  const auto size = std::filesystem::file_size(file.path());
  std::filesystem::resize_file(file.path(), size - 21);

  RecordingReader reader(file.path());
  RecordedPair row;
  std::size_t n = 0;
  while (reader.next(row)) expect_same_pair(row, rows[n++]);
  EXPECT_EQ(n, rows.size() - 1);
  EXPECT_TRUE(reader.truncated());

  // Cut exactly after a newline: nothing is partial, nothing is flagged.
  TempFile whole("whole.csv");
  write_rows(whole.path(), header, {rows[0], rows[1]});
  RecordingReader again(whole.path());
  n = 0;
  while (again.next(row)) ++n;
  EXPECT_EQ(n, 2u);
  EXPECT_FALSE(again.truncated());
}

TEST(RecordingFormat, ABadRowInTheMiddleIsAnErrorNamingItsLine) {
  TempFile file("bad.csv");
  const RecordingHeader header = awkward_header();
  write_rows(file.path(), header, sample_rows());
  std::ifstream in(file.path());
  std::vector<std::string> lines;
  for (std::string line; std::getline(in, line);) lines.push_back(line);
  in.close();
  const std::size_t bad = lines.size() - 10;
  lines[bad].replace(lines[bad].find(',') + 1, 1, "x");
  std::ofstream out(file.path(), std::ios::trunc);
  for (const auto& line : lines) out << line << '\n';
  out.close();

  RecordingReader reader(file.path());
  RecordedPair row;
  try {
    while (reader.next(row)) {
    }
    FAIL() << "the bad row was accepted";
  } catch (const RecordingError& error) {
    EXPECT_THAT(error.what(), HasSubstr(fmt::format("bad.csv:{}: column 2 (tick_ns)", bad + 1)));
  }
}

TEST(RecordingFormat, RefusesWhatIsNotARecordingAndWillNotOverwrite) {
  TempFile file("notes.txt");
  {
    std::ofstream out(file.path());
    out << "seq,omega\n1,2\n";
  }
  try {
    RecordingReader reader(file.path());
    FAIL() << "accepted a file that is not a recording";
  } catch (const RecordingError& error) {
    EXPECT_THAT(error.what(), HasSubstr("this is not an omega recording"));
  }
  try {
    RecordingWriter writer(file.path(), awkward_header(), false);
    FAIL() << "overwrote an existing file";
  } catch (const RecordingError& error) {
    EXPECT_THAT(error.what(), HasSubstr("already exists; choose another name, or pass --force"));
  }
  RecordingWriter forced(file.path(), awkward_header(), true);
  forced.close();
  RecordingReader reader(file.path());
  EXPECT_EQ(reader.header().estimator_kind, "centripetal");
  RecordedPair row;
  EXPECT_FALSE(reader.next(row));

  TempFile future("future.csv");
  {
    std::ofstream out(future.path());
    out << "# omega-recording 2\n";
  }
  EXPECT_THROW(RecordingReader{future.path()}, RecordingError);
}

TEST(RecordingFormat, WriterSyncsEverySecondOfTicks) {
  // What is on the disk before close(): every row up to the last flush, and
  // the flush comes once a second of tick time has passed.
  TempFile file("live.csv");
  SimulateOptions options;
  options.seconds = 2.5;
  options.hold_s = 0.0;
  options.rate_hz = 100.0;
  const sim::PairGenerator generator = make_simulation(options);
  RecordingWriter writer(file.path(), simulation_header(options, generator), false);
  const auto rows_on_disk = [&] {
    RecordingReader reader(file.path());
    RecordedPair row;
    std::size_t n = 0;
    while (reader.next(row)) ++n;
    return n;
  };
  EXPECT_EQ(rows_on_disk(), 0u) << "the header alone is on the disk at once";
  for (std::uint64_t k = 0; k < 100; ++k) writer.append(simulated_row(generator, k, Vec3::UnitY()));
  EXPECT_EQ(rows_on_disk(), 0u) << "0.99 s of ticks: still buffered";
  writer.append(simulated_row(generator, 100, Vec3::UnitY()));
  EXPECT_EQ(rows_on_disk(), 101u) << "tick 1.00 s: flushed";
  for (std::uint64_t k = 101; k < 250; ++k)
    writer.append(simulated_row(generator, k, Vec3::UnitY()));
  EXPECT_EQ(rows_on_disk(), 201u);
  writer.close();
  EXPECT_EQ(rows_on_disk(), 250u);
}

}  // namespace
}  // namespace omega::recording
