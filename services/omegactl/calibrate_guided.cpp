// The guided procedures against a running omegad (calibrate relative, six,
// plane): poses taken from its raw watch stream, judged still, fitted,
// written atomically, and the daemon asked to reload.
#include "omegactl/calibrate.hpp"

#include <fmt/format.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <limits>
#include <optional>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include "omega/estimators.hpp"
#include "omega/units.hpp"
#include "omegactl/calibrate_detail.hpp"
#include "omegactl/connection.hpp"

namespace omega::ctl {
namespace {

protocol::Status request_status(const std::string& socket) {
  Connection connection(socket);
  await<protocol::Version>(connection);
  connection.send_line(R"({"cmd":"status"})");
  return await<protocol::Status>(connection);
}

/// What the daemon runs with, for the record and its later check.
CalibrationRecord record_for(const protocol::Status& status, Procedure procedure,
                             const std::string& identity) {
  CalibrationRecord record;
  record.method = method_of(procedure);
  record.created_utc = now_seconds();
  if (status.sensors.size() != 2) {
    throw std::runtime_error(fmt::format(
        "omegad's STATUS lists {} sensors, not 2; is omegactl older than omegad? omegactl version",
        status.sensors.size()));
  }
  for (std::size_t i = 0; i < 2; ++i) {
    record.addresses[i] =
        static_cast<std::uint8_t>(std::stoul(status.sensors[i].address, nullptr, 16));
  }
  record.configuration.identity = identity;
  record.configuration.accel_range = parse_accel_range(status.configuration.accel_range);
  record.configuration.gyro_range = parse_gyro_range(status.configuration.gyro_range);
  record.configuration.baseline_m = status.configuration.baseline_m;
  if (status.sampling.chip_rate_hz > 0) {
    record.configuration.sample_rate_hz = status.sampling.chip_rate_hz;
  }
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
    await<protocol::Version>(connection_);
  }

  /// N fresh pairs, with a progress display.
  PoseSamples take(std::size_t n, bool tty) {
    connection_.send_line(protocol::watch_request(std::nullopt, true));
    await<protocol::Watch>(connection_);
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
      const std::optional<Reply> reply = read_message(connection_, 100);
      if (!reply) continue;
      const auto* m = std::get_if<protocol::Omega>(&reply->message);
      if (m == nullptr) continue;
      if (m->has_flag("fault") || !m->raw) {
        ++samples.faults;
        continue;
      }
      for (std::size_t s = 0; s < 2; ++s) {
        samples.accel[s].push_back(protocol::vec3(m->raw->accel[s]));
        samples.gyro[s].push_back(protocol::vec3(m->raw->gyro[s]));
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
    while (await<protocol::Watch>(connection_).enable) {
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

/// The noise on what a fit of `procedure` compares per pose: one sensor's
/// mean, or for relative the difference of both sensors' (sqrt 2 times), the
/// largest over the poses.
double measured_pose_noise(Procedure procedure, const std::vector<AcceptedPose>& poses) {
  double noise = 0.0;
  for (const AcceptedPose& p : poses) noise = std::max(noise, p.stillness.accel_mean_noise_g);
  return (procedure == Procedure::kRelative ? std::sqrt(2.0) : 1.0) * noise * kG;
}

/// The relative fit's inputs: both sensors' means through the maps in effect.
struct RelativeInputs {
  std::vector<Vec3> sensor1;
  std::vector<Vec3> sensor2;
};
RelativeInputs relative_inputs(const CalibrationSet& set, const std::vector<AcceptedPose>& poses) {
  RelativeInputs in;
  for (const AcceptedPose& p : poses) {
    in.sensor1.push_back(set.accel[0].apply(p.means.accel[0]));
    in.sensor2.push_back(set.accel[1].apply(p.means.accel[1]));
  }
  return in;
}

/// The relative fit's offset error so far (m/s^2), or infinity while the
/// poses cannot be fitted at all.
double relative_offset_error(const CalibrationSet& set, const std::vector<AcceptedPose>& poses) {
  const RelativeInputs in = relative_inputs(set, poses);
  try {
    const CalibrationFit fit = fit_relative_accel(in.sensor1, in.sensor2);
    return offset_standard_error(fit.report, measured_pose_noise(Procedure::kRelative, poses));
  } catch (const CalibrationError&) {
    return std::numeric_limits<double>::infinity();
  }
}

/// "sensor 1's -X axis points up", "sensor 1's +X and -Y axes point up
/// equally": a cube direction as the body's pose that reads it.
std::string pose_with_up(const Vec3& direction) {
  static constexpr std::array<char, 3> kAxis{'X', 'Y', 'Z'};
  std::vector<std::string> parts;
  for (int a = 0; a < 3; ++a) {
    if (std::abs(direction(a)) < 0.1) continue;
    parts.push_back(
        fmt::format("{}{}", direction(a) > 0.0 ? '+' : '-', kAxis[static_cast<std::size_t>(a)]));
  }
  if (parts.size() == 1) return fmt::format("sensor 1's {} axis points up", parts[0]);
  std::string out = "sensor 1's ";
  for (std::size_t i = 0; i < parts.size(); ++i) {
    out += parts[i];
    out += i + 2 < parts.size() ? ", " : i + 2 == parts.size() ? " and " : "";
  }
  return out + " axes point up equally";
}

/// Relative poses beyond --poses that the procedure may ask for while the
/// offset is still uncertain.
constexpr std::size_t kMaxExtraRelativePoses = 6;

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
bool reload_daemon(const std::string& socket, const protocol::Status& status,
                   const std::string& written) {
  const std::string& configured = status.calibration.file;
  std::error_code ec;
  if (configured.empty() || !std::filesystem::equivalent(configured, written, ec)) {
    std::printf(
        "omegad was not told to reload: its calibration.file is \"%s\", not %s; set "
        "calibration.file = \"%s\" in its configuration and restart it\n",
        configured.c_str(), written.c_str(), written.c_str());
    return false;
  }
  protocol::Reload result;
  try {
    result = request_reload(socket);
  } catch (const std::exception& error) {
    std::printf(
        "omegad could not be asked to reload (%s); reload it with sudo systemctl reload "
        "omegad\n",
        error.what());
    return false;
  }
  if (result.ok) {
    std::printf("omegad reloaded: %s\n", result.message.c_str());
    return true;
  }
  std::printf("omegad refused the new file: %s\n", result.message.c_str());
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
  const protocol::Status status = request_status(socket);
  CalibrationRecord record = record_for(status, options.procedure, options.identity);
  std::string output = options.output;
  if (output.empty()) {
    output = status.calibration.file;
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
  // Relative poses are the user's choice, and a set that leans one way can
  // fit with a small residual yet leave the offset tens of mg off: past
  // --poses, ask for the poses that pin it down, up to kMaxExtraRelativePoses.
  double offset_error = 0.0;
  const auto need_more = [&] {
    if (poses.size() < count) return true;
    if (options.procedure != Procedure::kRelative) return false;
    offset_error = relative_offset_error(record.set, poses);
    return offset_error > kGoodOffsetErrorG * kG && poses.size() < count + kMaxExtraRelativePoses;
  };
  while (need_more()) {
    std::string prompt;
    if (poses.size() < count) {
      prompt = pose_prompt(options.procedure, poses.size(), count);
    } else {
      const Vec3 up = most_informative_pose_direction(relative_inputs(record.set, poses).sensor2);
      prompt = fmt::format(
          "Pose {} (extra, up to {}): the offset is known only to +-{:.1f} mg so far (limit "
          "{:.0f} mg); turn the body so that {}",
          poses.size() + 1, count + kMaxExtraRelativePoses, offset_error / kG * 1e3,
          kGoodOffsetErrorG * 1e3, pose_with_up(up));
    }
    std::printf("%s, hold it still, then press Enter: ", prompt.c_str());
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
    const Judgement j = judge_fit(options.procedure, fit.report, poses.size(),
                                  measured_pose_noise(options.procedure, poses));
    std::fputs(format_fit(options.procedure, fit, j, label).c_str(), stdout);
    if (static_cast<int>(j.verdict) > static_cast<int>(worst)) {
      worst = j.verdict;
      worst_reason = label + ": " + j.reason;
    }
  };
  try {
    if (options.procedure == Procedure::kRelative) {
      const RelativeInputs in = relative_inputs(record.set, poses);
      const CalibrationFit fit = fit_relative_accel(in.sensor1, in.sensor2);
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

}  // namespace omega::ctl
