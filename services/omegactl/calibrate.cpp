#include "omegactl/calibrate.hpp"

#include <fcntl.h>
#include <fmt/chrono.h>
#include <fmt/format.h>
#include <sys/stat.h>
#include <unistd.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>

#include "omega/estimators.hpp"
#include "omega/units.hpp"
#include "omegactl/connection.hpp"

namespace omega::ctl {
namespace {

using nlohmann::json;

constexpr double kG = kStandardGravity;

std::string_view trim(std::string_view s) {
  while (!s.empty() && (s.front() == ' ' || s.front() == '\t')) s.remove_prefix(1);
  while (!s.empty() && (s.back() == ' ' || s.back() == '\t' || s.back() == '\r'))
    s.remove_suffix(1);
  return s;
}

std::vector<std::string_view> split_cells(std::string_view line) {
  std::vector<std::string_view> cells;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    cells.push_back(
        trim(line.substr(start, comma == std::string_view::npos ? line.npos : comma - start)));
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return cells;
}

std::string vec_text(const Vec3& v, double scale, int decimals) {
  return fmt::format("({:.{}f}, {:.{}f}, {:.{}f})", v.x() * scale, decimals, v.y() * scale,
                     decimals, v.z() * scale, decimals);
}

json vec_json(const Vec3& v, double scale = 1.0) {
  return json::array({v.x() * scale, v.y() * scale, v.z() * scale});
}

}  // namespace

std::optional<Procedure> parse_procedure(std::string_view name) {
  if (name == "six") return Procedure::kSixPosition;
  if (name == "plane") return Procedure::kInPlane;
  if (name == "relative") return Procedure::kRelative;
  return std::nullopt;
}

std::string_view procedure_name(Procedure procedure) {
  switch (procedure) {
    case Procedure::kSixPosition: return "six";
    case Procedure::kInPlane: return "plane";
    case Procedure::kRelative: return "relative";
  }
  return "?";
}

CalibrationMethod method_of(Procedure procedure) {
  switch (procedure) {
    case Procedure::kSixPosition: return CalibrationMethod::kSixPosition;
    case Procedure::kInPlane: return CalibrationMethod::kInPlane;
    case Procedure::kRelative: return CalibrationMethod::kRelative;
  }
  return CalibrationMethod::kRelative;
}

std::vector<PoseRow> parse_pose_csv(std::string_view text, std::string_view source_name) {
  std::vector<PoseRow> rows;
  std::array<std::size_t, 6> column_of{};  // kPoseColumns[j] is in cell column_of[j]
  std::size_t cells_per_row = 0;
  bool have_header = false;
  std::size_t line_number = 0;
  std::size_t start = 0;
  while (start < text.size()) {
    std::size_t end = text.find('\n', start);
    if (end == std::string_view::npos) end = text.size();
    const std::string_view line = trim(text.substr(start, end - start));
    start = end + 1;
    ++line_number;
    if (line.empty() || line.front() == '#') continue;
    const std::vector<std::string_view> cells = split_cells(line);
    if (!have_header) {
      column_of.fill(cells.size());
      for (std::size_t c = 0; c < cells.size(); ++c) {
        const auto known = std::find(kPoseColumns.begin(), kPoseColumns.end(), cells[c]);
        if (known == kPoseColumns.end()) {
          throw InputError(
              fmt::format("{}:{}: column {} is \"{}\"; the header must name exactly the columns "
                          "ref_x,ref_y,ref_z,meas_x,meas_y,meas_z (any order)",
                          source_name, line_number, c + 1, cells[c]));
        }
        const auto j = static_cast<std::size_t>(known - kPoseColumns.begin());
        if (column_of[j] != cells.size()) {
          throw InputError(fmt::format("{}:{}: column {} repeats \"{}\" (also column {})",
                                       source_name, line_number, c + 1, cells[c],
                                       column_of[j] + 1));
        }
        column_of[j] = c;
      }
      for (std::size_t j = 0; j < kPoseColumns.size(); ++j) {
        if (column_of[j] == cells.size()) {
          throw InputError(
              fmt::format("{}:{}: the header has no column \"{}\"; it must name "
                          "ref_x,ref_y,ref_z,meas_x,meas_y,meas_z",
                          source_name, line_number, kPoseColumns[j]));
        }
      }
      cells_per_row = cells.size();
      have_header = true;
      continue;
    }
    if (cells.size() != cells_per_row) {
      throw InputError(fmt::format("{}:{}: {} values, expected {} (one per header column)",
                                   source_name, line_number, cells.size(), cells_per_row));
    }
    std::array<double, 6> values{};
    for (std::size_t j = 0; j < kPoseColumns.size(); ++j) {
      const std::string_view cell = cells[column_of[j]];
      double value = 0.0;
      const auto [ptr, ec] = std::from_chars(cell.data(), cell.data() + cell.size(), value);
      if (cell.empty() || ec != std::errc{} || ptr != cell.data() + cell.size() ||
          !std::isfinite(value)) {
        throw InputError(fmt::format(
            "{}:{}: column {} ({}) is \"{}\"; expected a finite number in g (e.g. 0.9981)",
            source_name, line_number, column_of[j] + 1, kPoseColumns[j], cell));
      }
      values[j] = value;
    }
    rows.push_back(PoseRow{Vec3(values[0], values[1], values[2]),
                           Vec3(values[3], values[4], values[5]), line_number});
  }
  if (!have_header) {
    throw InputError(
        fmt::format("{}: no header row; the first line that is not a comment must be "
                    "ref_x,ref_y,ref_z,meas_x,meas_y,meas_z",
                    source_name));
  }
  if (rows.size() < kMinPoses) {
    throw InputError(
        fmt::format("{}: {} pose rows, at least {} are needed (6 or more to have a "
                    "check on the fit)",
                    source_name, rows.size(), kMinPoses));
  }
  return rows;
}

CalibrationFit solve_poses(Procedure procedure, const std::vector<PoseRow>& rows) {
  std::vector<Vec3> ref;
  std::vector<Vec3> meas;
  for (const PoseRow& row : rows) {
    ref.push_back(row.ref_g * kG);
    meas.push_back(row.meas_g * kG);
  }
  switch (procedure) {
    case Procedure::kSixPosition: {
      // Any set of known references, not only the six ideal ones: eq. 25 is
      // the general sensor-model fit, labelled as the procedure it serves.
      CalibrationFit fit = fit_affine(ref, meas, FitModel::kSensorModel);
      fit.report.method = CalibrationMethod::kSixPosition;
      return fit;
    }
    case Procedure::kInPlane: return fit_in_plane(ref, meas);
    case Procedure::kRelative: return fit_relative_accel(ref, meas);
  }
  throw CalibrationError("unknown procedure");
}

std::string_view to_string(Verdict verdict) {
  switch (verdict) {
    case Verdict::kGood: return "good";
    case Verdict::kMarginal: return "marginal";
    case Verdict::kRedo: return "redo";
  }
  return "?";
}

namespace {

/// Beyond what the estimator assumes by default, the user is told the key
/// that makes its sigma honest about this fit.
std::string residual_advice(double residual_g) {
  const double residual_mg = std::ceil(residual_g * 1e3);
  if (residual_mg <= CalibrationResiduals{}.bias_mg) return {};
  return fmt::format(
      ", or tell the estimator what is left: estimator.residual_bias_mg = {:.0f} in omegad.toml "
      "(docs/configuration.md)",
      residual_mg);
}

}  // namespace

Judgement judge_fit(Procedure procedure, const FitReport& report, std::size_t poses) {
  const double residual_g = report.rms_residual / kG;
  std::size_t worst = 0;
  for (std::size_t i = 1; i < report.pose_residuals.size(); ++i) {
    if (report.pose_residuals[i].norm() > report.pose_residuals[worst].norm()) worst = i;
  }
  if (residual_g > kRedoResidualG) {
    return {
        Verdict::kRedo,
        fmt::format(
            "RMS residual {:.1f} mg is over {:.0f} mg: the poses disagree with any "
            "affine map (worst: pose {}, {:.1f} mg); check that the body was still "
            "and each reference right, and take the poses again",
            residual_g * 1e3, kRedoResidualG * 1e3, worst + 1,
            report.pose_residuals.empty() ? 0.0 : report.pose_residuals[worst].norm() / kG * 1e3)};
  }
  if (procedure != Procedure::kInPlane && report.condition_number > kRedoCondition) {
    return {Verdict::kRedo,
            fmt::format("condition number {:.0f} is over {:.0f}: the poses are too alike for the "
                        "fit to tell the axes apart; add poses with other faces up",
                        report.condition_number, kRedoCondition)};
  }
  if (poses <= kMinPoses) {
    return {Verdict::kMarginal,
            fmt::format("{} poses fit any affine map exactly (residual 0 by construction): "
                        "nothing checks them; take 6 or more",
                        poses)};
  }
  if (residual_g > kGoodResidualG) {
    return {Verdict::kMarginal,
            fmt::format("RMS residual {:.1f} mg is over {:.0f} mg (worst: pose {}); usable, but "
                        "redo the worst pose for a better fit{}",
                        residual_g * 1e3, kGoodResidualG * 1e3, worst + 1,
                        residual_advice(residual_g))};
  }
  if (procedure != Procedure::kInPlane && report.condition_number > kGoodCondition) {
    return {Verdict::kMarginal,
            fmt::format("condition number {:.1f} is over {:.0f}: add poses with other faces up "
                        "for a firmer fit",
                        report.condition_number, kGoodCondition)};
  }
  return {Verdict::kGood,
          fmt::format("RMS residual {:.2f} mg over {} poses{}", residual_g * 1e3, poses,
                      procedure == Procedure::kInPlane
                          ? "; the in-plane condition number is large by construction (its poses "
                            "leave the arm's plane only by noise) and the Y axis is discarded"
                          : fmt::format(", condition number {:.1f}", report.condition_number))};
}

std::string format_fit(Procedure procedure, const CalibrationFit& fit, const Judgement& judgement,
                       std::string_view label) {
  std::string out = fmt::format("{} ({}, {} poses): corrected = K * reading + c\n", label,
                                to_string(method_of(procedure)), fit.report.pose_residuals.size());
  for (int r = 0; r < 3; ++r) {
    out += fmt::format("  K[{}] = [{:10.6f} {:10.6f} {:10.6f}]   c[{}] = {:+.6f} g\n", r,
                       fit.map.matrix(r, 0), fit.map.matrix(r, 1), fit.map.matrix(r, 2), r,
                       fit.map.offset(r) / kG);
  }
  out += fmt::format("  RMS residual {:.3f} mg, condition number {:.4g}\n",
                     fit.report.rms_residual / kG * 1e3, fit.report.condition_number);
  for (std::size_t i = 0; i < fit.report.pose_residuals.size(); ++i) {
    out += fmt::format("    pose {}: residual {} mg\n", i + 1,
                       vec_text(fit.report.pose_residuals[i], 1e3 / kG, 3));
  }
  out += fmt::format("  verdict: {}: {}\n", to_string(judgement.verdict), judgement.reason);
  return out;
}

json fit_json(Procedure procedure, const CalibrationFit& fit, const Judgement& judgement) {
  json matrix = json::array();
  for (int r = 0; r < 3; ++r) {
    matrix.push_back({fit.map.matrix(r, 0), fit.map.matrix(r, 1), fit.map.matrix(r, 2)});
  }
  json residuals = json::array();
  for (const Vec3& v : fit.report.pose_residuals) residuals.push_back(vec_json(v, 1.0 / kG));
  return {{"method", std::string(to_string(method_of(procedure)))},
          {"poses", fit.report.pose_residuals.size()},
          {"matrix", matrix},
          {"offset_g", vec_json(fit.map.offset, 1.0 / kG)},
          {"rms_residual_g", fit.report.rms_residual / kG},
          {"condition_number", fit.report.condition_number},
          {"pose_residuals_g", residuals},
          {"verdict", std::string(to_string(judgement.verdict))},
          {"reason", judgement.reason}};
}

// --- atomic file writing ---------------------------------------------------

namespace {

[[noreturn]] void throw_io(const std::string& what, const std::string& path, int err) {
  throw std::runtime_error(fmt::format(
      "cannot {} {}: {}; check that the directory exists and that you may write there (the "
      "packaged daemon's calibration lives in /var/lib/omegad: run as root or a member of "
      "the omegad group)",
      what, path, std::strerror(err)));
}

void fsync_directory(const std::string& dir) {
  const int fd = open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC);
  if (fd < 0) throw_io("open the directory", dir, errno);
  if (fsync(fd) != 0 && errno != EINVAL) {
    const int err = errno;
    close(fd);
    throw_io("fsync the directory", dir, err);
  }
  close(fd);
}

// Writes text to a fresh temporary file in dir, then renames it to target.
void write_and_rename(const std::string& dir, const std::string& target, std::string_view text,
                      mode_t mode) {
  std::string temp = dir + "/." + std::filesystem::path(target).filename().string() + ".XXXXXX";
  const int fd = mkstemp(temp.data());
  if (fd < 0) throw_io("create a temporary file in", dir, errno);
  auto fail = [&](const char* what) {
    const int err = errno;
    close(fd);
    unlink(temp.c_str());
    throw_io(what, temp, err);
  };
  std::size_t done = 0;
  while (done < text.size()) {
    const ssize_t n = write(fd, text.data() + done, text.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      fail("write");
    }
    done += static_cast<std::size_t>(n);
  }
  if (fchmod(fd, mode) != 0) fail("set the mode of");
  if (fsync(fd) != 0) fail("fsync");
  if (close(fd) != 0) {
    const int err = errno;
    unlink(temp.c_str());
    throw_io("close", temp, err);
  }
  if (rename(temp.c_str(), target.c_str()) != 0) {
    const int err = errno;
    unlink(temp.c_str());
    throw_io("rename the new file onto", target, err);
  }
}

}  // namespace

void write_file_atomically(const std::string& path, std::string_view text) {
  const std::filesystem::path p(path);
  const std::string dir = p.has_parent_path() ? p.parent_path().string() : std::string(".");
  mode_t mode = 0644;  // the daemon, often another user, must read it
  struct stat st {};
  if (stat(path.c_str(), &st) == 0) {
    mode = st.st_mode & 07777;
    std::ifstream in(path, std::ios::binary);
    if (!in) throw_io("read the existing", path, errno);
    std::ostringstream old;
    old << in.rdbuf();
    // The backup first: until the rename below, path still holds the old
    // calibration, so a crash at any point leaves a usable file.
    write_and_rename(dir, path + ".bak", old.str(), mode);
  } else if (errno != ENOENT) {
    throw_io("inspect", path, errno);
  }
  write_and_rename(dir, path, text, mode);
  fsync_directory(dir);
}

// --- stillness -------------------------------------------------------------

Stillness judge_stillness(const PoseSamples& samples) {
  Stillness out;
  std::string moving;
  static constexpr std::array<char, 3> kAxis{'x', 'y', 'z'};
  for (std::size_t s = 0; s < 2; ++s) {
    const std::vector<Vec3>& accel = samples.accel[s];
    const std::vector<Vec3>& gyro = samples.gyro[s];
    if (accel.size() < 2 || gyro.size() != accel.size()) {
      out.reason = fmt::format("too few samples from sensor {} ({})", s + 1, accel.size());
      return out;
    }
    const auto n = static_cast<double>(accel.size());
    Vec3 mean_a = Vec3::Zero();
    Vec3 mean_g = Vec3::Zero();
    Vec3 first_half = Vec3::Zero();
    const std::size_t half = accel.size() / 2;
    for (std::size_t i = 0; i < accel.size(); ++i) {
      mean_a += accel[i];
      mean_g += gyro[i];
      if (i < half) first_half += accel[i];
    }
    mean_a /= n;
    mean_g /= n;
    first_half /= static_cast<double>(half);
    const Vec3 second_half = (mean_a * n - first_half * static_cast<double>(half)) /
                             static_cast<double>(accel.size() - half);
    Vec3 var_a = Vec3::Zero();
    Vec3 var_g = Vec3::Zero();
    for (std::size_t i = 0; i < accel.size(); ++i) {
      var_a += (accel[i] - mean_a).cwiseAbs2();
      var_g += (gyro[i] - mean_g).cwiseAbs2();
    }
    const Vec3 std_a = (var_a / (n - 1.0)).cwiseSqrt() / kG;
    const Vec3 std_g = (var_g / (n - 1.0)).cwiseSqrt() * kRadToDeg;
    const Vec3 drift = (second_half - first_half).cwiseAbs() / kG;
    for (int a = 0; a < 3; ++a) {
      out.accel_std_g = std::max(out.accel_std_g, std_a(a));
      out.gyro_std_degps = std::max(out.gyro_std_degps, std_g(a));
      out.accel_drift_g = std::max(out.accel_drift_g, drift(a));
      if (!moving.empty()) continue;
      const char axis = kAxis[static_cast<std::size_t>(a)];
      if (std_g(a) > kStillGyroStdDegps) {
        moving = fmt::format("sensor {} gyro {} scatters by {:.2f} deg/s (limit {:.2f})", s + 1,
                             axis, std_g(a), kStillGyroStdDegps);
      } else if (std_a(a) > kStillAccelStdG) {
        moving = fmt::format("sensor {} accelerometer {} scatters by {:.1f} mg (limit {:.0f})",
                             s + 1, axis, std_a(a) * 1e3, kStillAccelStdG * 1e3);
      } else if (drift(a) > kStillDriftG) {
        moving = fmt::format(
            "sensor {} accelerometer {} drifted by {:.1f} mg during the pose "
            "(limit {:.0f}): the body was tilting",
            s + 1, axis, drift(a) * 1e3, kStillDriftG * 1e3);
      }
    }
  }
  // A faulted pair carries no estimate and is left out of the averages; a
  // few are harmless to a still pose, many mean the rig is not healthy.
  if (samples.faults * 10 > samples.accel[0].size()) {
    out.reason = fmt::format(
        "{} pairs were faulted (failed reads or misaligned strobes) against {} good ones; check "
        "the wiring and omegactl status",
        samples.faults, samples.accel[0].size());
    return out;
  }
  out.still = moving.empty();
  out.reason = out.still ? "still" : "the body moved: " + moving;
  return out;
}

PoseMeans average_pose(const PoseSamples& samples) {
  PoseMeans means;
  for (std::size_t s = 0; s < 2; ++s) {
    for (const Vec3& v : samples.accel[s]) means.accel[s] += v;
    for (const Vec3& v : samples.gyro[s]) means.gyro[s] += v;
    if (!samples.accel[s].empty()) means.accel[s] /= static_cast<double>(samples.accel[s].size());
    if (!samples.gyro[s].empty()) means.gyro[s] /= static_cast<double>(samples.gyro[s].size());
  }
  return means;
}

// --- calibrate solve -------------------------------------------------------

namespace {

std::string read_whole_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw InputError(fmt::format("cannot read {}: {}", path, std::strerror(errno)));
  }
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
}

std::chrono::sys_seconds now_seconds() {
  return std::chrono::floor<std::chrono::seconds>(std::chrono::system_clock::now());
}

}  // namespace

int command_calibrate_solve(const SolveOptions& options) {
  const std::vector<PoseRow> rows = parse_pose_csv(read_whole_file(options.file), options.file);
  CalibrationFit fit;
  try {
    fit = solve_poses(options.procedure, rows);
  } catch (const CalibrationError& error) {
    throw InputError(fmt::format("{}: {}", options.file, error.what()));
  }
  const Judgement judgement = judge_fit(options.procedure, fit.report, rows.size());
  const std::string label = options.procedure == Procedure::kRelative
                                ? std::string("sensor 2 into sensor 1's axes")
                                : fmt::format("sensor {}", options.sensor);
  if (options.json) {
    json out = fit_json(options.procedure, fit, judgement);
    out["file"] = options.file;
    if (!options.output.empty()) out["written"] = options.output;
    std::printf("%s\n", out.dump().c_str());
  } else {
    std::fputs(format_fit(options.procedure, fit, judgement, label).c_str(), stdout);
  }
  if (!options.output.empty()) {
    if (judgement.verdict == Verdict::kRedo) {
      std::fprintf(stderr, "omegactl: %s not written: the fit must be redone (%s)\n",
                   options.output.c_str(), judgement.reason.c_str());
      return 2;
    }
    CalibrationRecord record;
    record.method = method_of(options.procedure);
    record.created_utc = now_seconds();
    record.addresses = options.addresses;
    record.configuration = options.configuration;
    const std::size_t sensor = options.procedure == Procedure::kRelative
                                   ? 1
                                   : static_cast<std::size_t>(options.sensor - 1);
    record.set.accel[sensor] = fit.map;
    record.accel_fits[sensor].push_back(fit.report);
    write_file_atomically(options.output, write_calibration_toml(record));
    if (!options.json) std::printf("written: %s\n", options.output.c_str());
  }
  return judgement.verdict == Verdict::kRedo ? 2 : 0;
}

// --- guided calibration against omegad ----------------------------------

namespace {

json request_status(const std::string& socket) {
  Connection connection(socket);
  await_class(connection, "VERSION", 3000);
  connection.send_line(R"({"cmd":"status"})");
  return await_class(connection, "STATUS", 3000).message;
}

Vec3 json_vec(const json& v) {
  return Vec3(v.at(0).get<double>(), v.at(1).get<double>(), v.at(2).get<double>());
}

/// What the daemon runs with, for the record and its later check.
CalibrationRecord record_for(const json& status, Procedure procedure, const std::string& identity) {
  CalibrationRecord record;
  record.method = method_of(procedure);
  record.created_utc = now_seconds();
  const json& sensors = status.at("sensors");
  for (std::size_t i = 0; i < 2; ++i) {
    record.addresses[i] = static_cast<std::uint8_t>(
        std::stoul(sensors.at(i).at("address").get<std::string>(), nullptr, 16));
  }
  record.configuration.identity = identity;
  if (status.contains("configuration")) {
    const json& c = status["configuration"];
    record.configuration.accel_range = parse_accel_range(c.value("accel_range", ""));
    record.configuration.gyro_range = parse_gyro_range(c.value("gyro_range", ""));
    if (c.contains("baseline_m")) record.configuration.baseline_m = json_vec(c["baseline_m"]);
  }
  const double chip_rate = status.value("sampling", json::object()).value("chip_rate_hz", 0.0);
  if (chip_rate > 0.0) record.configuration.sample_rate_hz = chip_rate;
  return record;
}

/// The prompt for pose `index` (0-based) of a procedure.
std::string pose_prompt(Procedure procedure, std::size_t index, std::size_t count) {
  static constexpr std::array<std::string_view, 6> kSixNames{"+X", "-X", "+Y", "-Y", "+Z", "-Z"};
  switch (procedure) {
    case Procedure::kSixPosition:
      return fmt::format(
          "Pose {} of {}: set the body on a level surface with its {} axis (sensor 1's) "
          "pointing straight up",
          index + 1, count, kSixNames[index]);
    case Procedure::kInPlane:
      return fmt::format(
          "Pose {} of {}: set the arm at {:+.0f} degrees in the sensors' X-Z plane (X along the "
          "arm towards the pivot, 0 = horizontal)",
          index + 1, count, kArticleArmAnglesDeg[index]);
    case Procedure::kRelative:
      return fmt::format(
          "Pose {} of {}: turn the body to a new orientation (another face or edge down, at "
          "least 20 degrees from the others)",
          index + 1, count);
  }
  return {};
}

/// The expected direction of sensor 1's reading in a six-position pose.
Vec3 six_up_axis(std::size_t index) {
  Vec3 axis = Vec3::Zero();
  axis(static_cast<int>(index / 2)) = index % 2 == 0 ? 1.0 : -1.0;
  return axis;
}

/// Smallest angle between two accepted poses' gravity directions (relative).
constexpr double kMinPoseAngleDeg = 15.0;
/// A six-position pose whose reading is further than this from its axis is
/// the wrong face.
constexpr double kSixPoseToleranceDeg = 30.0;

double angle_deg(const Vec3& a, const Vec3& b) {
  const double c = a.normalized().dot(b.normalized());
  return std::acos(std::clamp(c, -1.0, 1.0)) * kRadToDeg;
}

/// An in-plane pose out of the arm's plane by more than this is refused.
constexpr double kInPlaneMaxTiltDeg = 10.0;

/// Why sensor 1's reading is not in-plane pose `index`, or empty. The five
/// angles are only 15 degrees apart, and an uncalibrated chip's reading can
/// point a few degrees off: the pose must be nearest to the angle asked for.
std::string in_plane_pose_problem(const Vec3& reading, std::size_t index) {
  const double tilt = std::asin(std::clamp(reading.y() / reading.norm(), -1.0, 1.0)) * kRadToDeg;
  if (std::abs(tilt) > kInPlaneMaxTiltDeg) {
    return fmt::format(
        "sensor 1 reads the arm {:.0f} degrees out of its X-Z plane; turn the body so that its Y "
        "axis is level (along the pivot)",
        std::abs(tilt));
  }
  const double arm_deg = std::atan2(reading.z(), reading.x()) * kRadToDeg;
  const double asked = kArticleArmAnglesDeg[index];
  for (const double other : kArticleArmAnglesDeg) {
    if (std::abs(arm_deg - other) < std::abs(arm_deg - asked)) {
      return fmt::format(
          "sensor 1 reads the arm at {:+.0f} degrees, nearer {:+.0f} than the {:+.0f} asked for; "
          "set the arm as the prompt says",
          arm_deg, other, asked);
    }
  }
  return {};
}

class PoseSampler {
 public:
  PoseSampler(const std::string& socket, int timeout_ms)
      : connection_(socket), timeout_ms_(timeout_ms) {
    await_class(connection_, "VERSION", 3000);
  }

  /// N fresh pairs, with a progress display.
  PoseSamples take(std::size_t n, bool tty) {
    connection_.send_line(R"({"cmd":"watch","raw":true})");
    await_class(connection_, "WATCH", 3000);
    PoseSamples samples;
    std::size_t shown = 0;
    if (!tty) std::printf("  sampling %zu pairs ...\n", n);
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms_);
    while (samples.accel[0].size() < n) {
      if (std::chrono::steady_clock::now() > deadline) {
        throw std::runtime_error(fmt::format(
            "only {} of {} pairs arrived within {} ms; is omegad sampling? omegactl status",
            samples.accel[0].size(), n, timeout_ms_));
      }
      const auto line = connection_.read_line(100);
      if (!line) continue;
      const json m = json::parse(*line, nullptr, false);
      if (m.is_discarded() || m.value("class", "") != "OMEGA") continue;
      const json flags = m.value("flags", json::array());
      if (std::find(flags.begin(), flags.end(), "fault") != flags.end() || !m.contains("raw")) {
        ++samples.faults;
        continue;
      }
      const json& raw = m["raw"];
      for (std::size_t s = 0; s < 2; ++s) {
        samples.accel[s].push_back(json_vec(raw.at("accel").at(s)));
        samples.gyro[s].push_back(json_vec(raw.at("gyro").at(s)));
      }
      const std::size_t got = samples.accel[0].size();
      if (tty && (got * 40 / n != shown || got == n)) {
        shown = got * 40 / n;
        std::printf("\r  [%-40s] %zu/%zu", std::string(shown, '#').c_str(), got, n);
        std::fflush(stdout);
      }
    }
    if (tty) std::printf("\n");
    // Stop the stream and drain what was queued before the stop, so the next
    // pose starts on pairs taken after its Enter.
    connection_.send_line(R"({"cmd":"unwatch"})");
    for (;;) {
      const json reply = await_class(connection_, "WATCH", 3000).message;
      if (!reply.value("enable", true)) break;
    }
    return samples;
  }

 private:
  Connection connection_;
  int timeout_ms_;
};

struct AcceptedPose {
  PoseMeans means;
  Stillness stillness;
};

struct GyroBiasFit {
  AffineMap map;     ///< `current` with its offset moved so that a still body reads zero
  Vec3 bias_radps;   ///< the still reading through `current`, removed
  FitReport report;  ///< residuals: each pose's corrected mean
};

/// Every accepted pose is a still body, so each gyro's true rate is zero (the
/// earth's 0.004 deg/s is far below the chip's bias stability): the mean
/// reading over the poses, through the map already in effect, is its bias.
GyroBiasFit fit_still_gyro_bias(const AffineMap& current, const std::vector<AcceptedPose>& poses,
                                std::size_t sensor) {
  GyroBiasFit fit;
  fit.bias_radps = Vec3::Zero();
  for (const AcceptedPose& p : poses) fit.bias_radps += current.apply(p.means.gyro[sensor]);
  fit.bias_radps /= static_cast<double>(poses.size());
  fit.map = current;
  fit.map.offset -= fit.bias_radps;
  fit.report.method = CalibrationMethod::kStillGyroBias;
  double sum = 0.0;
  for (const AcceptedPose& p : poses) {
    const Vec3 residual = fit.map.apply(p.means.gyro[sensor]);
    fit.report.pose_residuals.push_back(residual);
    sum += residual.squaredNorm();
  }
  fit.report.rms_residual = std::sqrt(sum / static_cast<double>(poses.size()));
  return fit;
}

std::optional<CalibrationRecord> read_base_record(const std::string& path,
                                                  const CalibrationRecord& fresh) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return std::nullopt;
  std::ostringstream text;
  text << in.rdbuf();
  CalibrationRecord base;
  try {
    base = parse_calibration_toml(text.str(), path);
  } catch (const CalibrationError& error) {
    std::printf("note: the existing %s is not used as a starting point: %s\n", path.c_str(),
                error.what());
    return std::nullopt;
  }
  if (base.addresses != fresh.addresses) {
    std::printf("note: the existing %s is for other sensor addresses; starting from none\n",
                path.c_str());
    return std::nullopt;
  }
  if (const auto mismatch = configuration_mismatch(base.configuration, fresh.configuration)) {
    std::printf(
        "note: the existing %s was taken with another configuration (%s); starting "
        "from none\n",
        path.c_str(), mismatch->c_str());
    return std::nullopt;
  }
  return base;
}

/// Asks omegad to reload (its reload request) and prints how it went.
bool reload_daemon(const std::string& socket, const json& status, const std::string& written) {
  const json& calibration = status.value("calibration", json::object());
  const std::string configured = calibration.value("file", "");
  std::error_code ec;
  if (configured.empty() || !std::filesystem::equivalent(configured, written, ec)) {
    std::printf(
        "omegad was not told to reload: its calibration.file is \"%s\", not %s; set "
        "calibration.file = \"%s\" in its configuration and restart it\n",
        configured.c_str(), written.c_str(), written.c_str());
    return false;
  }
  json result;
  try {
    result = request_reload(socket);
  } catch (const std::exception& error) {
    std::printf(
        "omegad could not be asked to reload (%s); reload it with sudo systemctl reload "
        "omegad\n",
        error.what());
    return false;
  }
  if (result.value("ok", false)) {
    std::printf("omegad reloaded: %s\n", result.value("message", "").c_str());
    return true;
  }
  std::printf("omegad refused the new file: %s\n", result.value("message", "").c_str());
  return false;
}

}  // namespace

int command_calibrate_guided(const std::string& socket, const GuidedOptions& options) {
  // Ctrl-C must end the procedure even while it waits for Enter (omegactl's
  // handler only sets a flag, and reads restart after it). Nothing is lost:
  // the file is only ever replaced whole, at the end.
  std::signal(SIGINT, SIG_DFL);
  std::signal(SIGTERM, SIG_DFL);
  const bool tty = isatty(STDOUT_FILENO) != 0;
  const json status = request_status(socket);
  CalibrationRecord record = record_for(status, options.procedure, options.identity);
  std::string output = options.output;
  if (output.empty()) {
    output = status.value("calibration", json::object()).value("file", "");
    if (output.empty()) {
      throw InputError(
          "omegad has no calibration.file and no --output was given; pass --output FILE (and "
          "set calibration.file = FILE in omegad's configuration so that it loads it)");
    }
  }
  const std::size_t count = options.procedure == Procedure::kSixPosition ? 6
                            : options.procedure == Procedure::kInPlane ? kArticleArmAnglesDeg.size()
                                                                       : options.poses;
  const std::optional<CalibrationRecord> base = read_base_record(output, record);
  if (base) {
    record.set = base->set;
    record.accel_fits = base->accel_fits;
    record.gyro_fits = base->gyro_fits;
  }
  std::printf(
      "%s calibration of the sensors at 0x%02x/0x%02x, %zu poses of %zu pairs each; "
      "the result goes to %s%s.\n"
      "At each prompt press Enter when the body is still; type \"redo\" to take the "
      "previous pose again.\n",
      std::string(to_string(record.method)).c_str(), record.addresses[0], record.addresses[1],
      count, options.samples, output.c_str(), base ? " (on top of its current calibration)" : "");

  PoseSampler sampler(socket, options.timeout_ms);
  std::vector<AcceptedPose> poses;
  while (poses.size() < count) {
    std::printf("%s, hold it still, then press Enter: ",
                pose_prompt(options.procedure, poses.size(), count).c_str());
    std::fflush(stdout);
    std::string answer;
    if (!std::getline(std::cin, answer)) {
      throw InputError(
          fmt::format("input closed before pose {} was taken; nothing written", poses.size() + 1));
    }
    if (!tty) std::printf("\n");
    if (trim(answer) == "redo") {
      if (!poses.empty()) {
        poses.pop_back();
        std::printf("  pose %zu discarded\n", poses.size() + 1);
      }
      continue;
    }
    const PoseSamples samples = sampler.take(options.samples, tty);
    AcceptedPose pose{average_pose(samples), judge_stillness(samples)};
    if (!pose.stillness.still) {
      std::printf(
          "  pose %zu rejected: %s; hold the body still and press Enter to take it "
          "again\n",
          poses.size() + 1, pose.stillness.reason.c_str());
      continue;
    }
    const Vec3& reading = pose.means.accel[0];
    if (options.procedure == Procedure::kSixPosition) {
      const Vec3 up = six_up_axis(poses.size());
      if (angle_deg(reading, up) > kSixPoseToleranceDeg) {
        std::printf(
            "  pose %zu rejected: sensor 1 reads gravity along (%.2f, %.2f, %.2f) g, "
            "%.0f degrees from the axis asked for; turn the body as the prompt says\n",
            poses.size() + 1, reading.x() / kG, reading.y() / kG, reading.z() / kG,
            angle_deg(reading, up));
        continue;
      }
    }
    if (options.procedure == Procedure::kInPlane) {
      const std::string wrong = in_plane_pose_problem(reading, poses.size());
      if (!wrong.empty()) {
        std::printf("  pose %zu rejected: %s\n", poses.size() + 1, wrong.c_str());
        continue;
      }
    }
    if (options.procedure == Procedure::kRelative) {
      const auto similar = std::find_if(poses.begin(), poses.end(), [&](const AcceptedPose& p) {
        return angle_deg(p.means.accel[0], reading) < kMinPoseAngleDeg;
      });
      if (similar != poses.end()) {
        std::printf(
            "  pose %zu rejected: within %.0f degrees of pose %zu; turn the body "
            "further\n",
            poses.size() + 1, kMinPoseAngleDeg,
            static_cast<std::size_t>(similar - poses.begin()) + 1);
        continue;
      }
    }
    std::printf(
        "  pose %zu accepted: sensor 1 (%.4f, %.4f, %.4f) g, scatter %.1f mg, %.2f "
        "deg/s\n",
        poses.size() + 1, reading.x() / kG, reading.y() / kG, reading.z() / kG,
        pose.stillness.accel_std_g * 1e3, pose.stillness.gyro_std_degps);
    poses.push_back(pose);
  }

  // The fits: one per sensor for six and plane (each into the body axes),
  // one of sensor 2 into sensor 1 for relative.
  Verdict worst = Verdict::kGood;
  std::string worst_reason;
  auto report_fit = [&](const CalibrationFit& fit, const std::string& label) {
    const Judgement j = judge_fit(options.procedure, fit.report, poses.size());
    std::fputs(format_fit(options.procedure, fit, j, label).c_str(), stdout);
    if (static_cast<int>(j.verdict) > static_cast<int>(worst)) {
      worst = j.verdict;
      worst_reason = label + ": " + j.reason;
    }
  };
  try {
    if (options.procedure == Procedure::kRelative) {
      std::vector<Vec3> s1;
      std::vector<Vec3> s2;
      for (const AcceptedPose& p : poses) {
        s1.push_back(record.set.accel[0].apply(p.means.accel[0]));
        s2.push_back(record.set.accel[1].apply(p.means.accel[1]));
      }
      const CalibrationFit fit = fit_relative_accel(s1, s2);
      report_fit(fit, "sensor 2 into sensor 1's axes");
      record.set = compose_relative_accel(record.set, fit.map);
      record.accel_fits[1].push_back(fit.report);
    } else {
      for (std::size_t s = 0; s < 2; ++s) {
        CalibrationFit fit;
        if (options.procedure == Procedure::kSixPosition) {
          SixPositionReadings r;
          r.plus_x = poses[0].means.accel[s];
          r.minus_x = poses[1].means.accel[s];
          r.plus_y = poses[2].means.accel[s];
          r.minus_y = poses[3].means.accel[s];
          r.plus_z = poses[4].means.accel[s];
          r.minus_z = poses[5].means.accel[s];
          fit = fit_six_position_accel(r);
        } else {
          std::vector<Vec3> refs;
          std::vector<Vec3> reads;
          for (std::size_t k = 0; k < poses.size(); ++k) {
            refs.push_back(in_plane_reference_mps2(kArticleArmAnglesDeg[k] * kDegToRad));
            reads.push_back(poses[k].means.accel[s]);
          }
          fit = fit_in_plane(refs, reads);
        }
        report_fit(fit, fmt::format("sensor {}", s + 1));
        record.set.accel[s] = fit.map;
        record.accel_fits[s] = {fit.report};
      }
    }
  } catch (const CalibrationError& error) {
    std::printf("the fit is refused: %s\nnothing written; take the poses again\n", error.what());
    return 2;
  }
  for (std::size_t s = 0; s < 2; ++s) {
    const GyroBiasFit bias = fit_still_gyro_bias(record.set.gyro[s], poses, s);
    std::printf(
        "sensor %zu gyro: bias (%+.3f, %+.3f, %+.3f) deg/s removed, spread over the poses "
        "%.3f deg/s (its scale needs a turntable: calibrate solve --method six)\n",
        s + 1, bias.bias_radps.x() * kRadToDeg, bias.bias_radps.y() * kRadToDeg,
        bias.bias_radps.z() * kRadToDeg, bias.report.rms_residual * kRadToDeg);
    record.set.gyro[s] = bias.map;
    record.gyro_fits[s].push_back(bias.report);
  }
  if (worst == Verdict::kRedo) {
    std::printf("verdict: redo (%s)\nnothing written; take the poses again\n",
                worst_reason.c_str());
    return 2;
  }
  write_file_atomically(output, write_calibration_toml(record));
  std::printf("verdict: %s; written %s atomically (the previous file, if any, is %s.bak)\n",
              std::string(to_string(worst)).c_str(), output.c_str(), output.c_str());
  if (options.reload && !reload_daemon(socket, status, output)) return 1;
  return 0;
}

// --- command line ------------------------------------------------------------

CalibrateCommand::CalibrateCommand(CLI::App& app) {
  command_ = app.add_subcommand(
      "calibrate", "Calibrate the sensors: guided against omegad, or solve a pose table offline");
  command_->require_subcommand(1);
  solve_ = command_->add_subcommand(
      "solve", "Fit a calibration from a CSV of pose averages (ref_x..meas_z, in g)");
  solve_->add_option("-m,--method", solve_method_, "six, plane or relative")
      ->required()
      ->check(CLI::IsMember({"six", "plane", "relative"}));
  solve_
      ->add_option("file", solve_options_.file,
                   "CSV: header ref_x,ref_y,ref_z,meas_x,meas_y,meas_z, one row per pose; for "
                   "relative, ref = sensor 1's average and meas = sensor 2's")
      ->required();
  solve_->add_flag("--json", solve_options_.json, "Print the fit as one JSON object");
  solve_->add_option("-o,--output", solve_options_.output,
                     "Write a calibration file (atomically; the old one kept as FILE.bak)");
  solve_->add_option("--sensor", solve_options_.sensor, "six/plane: the sensor fitted (1 or 2)")
      ->check(CLI::Range(1, 2));
  solve_->add_option("--identity", solve_options_.configuration.identity,
                     "Free-form rig identity recorded in the file");
  solve_
      ->add_option("--accel-range", accel_range_,
                   "Recorded accelerometer range (2g 4g 8g 16g), checked when omegad loads it")
      ->check(CLI::IsMember({"2g", "4g", "8g", "16g"}));
  solve_
      ->add_option("--gyro-range", gyro_range_,
                   "Recorded gyro range (250 500 1000 2000), checked when omegad loads it")
      ->check(CLI::IsMember({"250", "500", "1000", "2000"}));
  solve_->add_option("--baseline", baseline_, "Recorded baseline d = p2 - p1, metres: X Y Z")
      ->expected(3);

  static constexpr std::array<const char*, 3> kNames{"relative", "six", "plane"};
  static constexpr std::array<const char*, 3> kHelp{
      "Guided: sensor 2 into sensor 1's axes from K >= 4 arbitrary still poses (no level "
      "needed)",
      "Guided: six-position accelerometer calibration of both sensors (each axis up, then down)",
      "Guided: the article's five-angle in-plane calibration (arm at 45, 30, 0, -30, -45 deg)"};
  for (std::size_t i = 0; i < guided_.size(); ++i) {
    CLI::App* g = command_->add_subcommand(kNames[i], kHelp[i]);
    g->add_option("-n,--samples", guided_options_.samples, "Pairs averaged per pose (default 500)")
        ->check(CLI::Range(20, 1000000));
    g->add_option("-o,--output", guided_options_.output,
                  "Calibration file to write (default: omegad's calibration.file)");
    g->add_option("--identity", guided_options_.identity,
                  "Free-form rig identity recorded in the file");
    g->add_flag("--no-reload", no_reload_, "Do not signal omegad to load the new file");
    if (i == 0) {
      g->add_option("-k,--poses", guided_options_.poses, "How many poses (default 6, at least 4)")
          ->check(CLI::Range(4, 100));
    }
    guided_[i] = g;
  }
}

bool CalibrateCommand::selected() const {
  return command_->parsed();
}

int CalibrateCommand::run(const std::string& socket) {
  try {
    if (solve_->parsed()) {
      solve_options_.procedure = *parse_procedure(solve_method_);
      if (!accel_range_.empty()) {
        solve_options_.configuration.accel_range = parse_accel_range(accel_range_);
      }
      if (!gyro_range_.empty()) {
        solve_options_.configuration.gyro_range = parse_gyro_range(gyro_range_);
      }
      if (baseline_.size() == 3) {
        solve_options_.configuration.baseline_m = Vec3(baseline_[0], baseline_[1], baseline_[2]);
      }
      return command_calibrate_solve(solve_options_);
    }
    static constexpr std::array<Procedure, 3> kProcedures{
        Procedure::kRelative, Procedure::kSixPosition, Procedure::kInPlane};
    for (std::size_t i = 0; i < guided_.size(); ++i) {
      if (!guided_[i]->parsed()) continue;
      guided_options_.procedure = kProcedures[i];
      guided_options_.reload = !no_reload_;
      return command_calibrate_guided(socket, guided_options_);
    }
  } catch (const std::exception& error) {
    std::fflush(stdout);
    std::fprintf(stderr, "omegactl calibrate: %s\n", error.what());
    return 1;
  }
  return 1;
}

}  // namespace omega::ctl
