// omegactl calibrate: the offline solver (calibrate solve) and the command
// line of all its commands. The pose tables and fits are calibrate_fit.cpp,
// the guided procedures calibrate_guided.cpp, stillness stillness.cpp and
// the atomic write atomic_file.cpp.
#include "omegactl/calibrate.hpp"
#include "omegactl/calibrate_detail.hpp"

#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <cerrno>
#include <chrono>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <stdexcept>

namespace omega::ctl {

// --- calibrate solve -------------------------------------------------------

namespace {

using nlohmann::json;

std::string read_whole_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw InputError(fmt::format("cannot read {}: {}", path, std::strerror(errno)));
  }
  std::ostringstream text;
  text << in.rdbuf();
  return text.str();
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

// --- command line ------------------------------------------------------------

CalibrateCommand::CalibrateCommand(CLI::App& app)
    : Subcommand(app, "calibrate",
                 "Calibrate the sensors: guided against omegad, or solve a pose table offline") {
  command().require_subcommand(1);
  solve_ = command().add_subcommand(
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
    CLI::App* g = command().add_subcommand(kNames[i], kHelp[i]);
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
