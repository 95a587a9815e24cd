// The offline half of omegactl calibrate: pose tables read, fits solved and
// judged for a person (good / marginal / redo and why), as text and JSON.
#include <fmt/format.h>

#include <algorithm>
#include <charconv>
#include <cmath>
#include <string>
#include <vector>

#include "omega/estimators.hpp"
#include "omega/units.hpp"
#include "omegactl/calibrate.hpp"
#include "omegactl/calibrate_detail.hpp"

namespace omega::ctl {
namespace {

using nlohmann::json;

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

double residual_pose_noise(const FitReport& report) {
  const std::size_t n = report.pose_residuals.size();
  if (n <= kMinPoses) return 0.0;
  double sum_sq = 0.0;
  for (const Vec3& r : report.pose_residuals) sum_sq += r.squaredNorm();
  return std::sqrt(sum_sq / (3.0 * static_cast<double>(n - kMinPoses)));
}

double offset_standard_error(const FitReport& report, double measured_pose_noise) {
  const double noise = std::max(measured_pose_noise, residual_pose_noise(report));
  return report.offset_noise_gain * noise;
}

namespace {

Judgement judge_fit_quality(Procedure procedure, const FitReport& report, std::size_t poses,
                            double offset_error) {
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
  if (offset_error > kGoodOffsetErrorG * kG) {
    return {Verdict::kMarginal,
            fmt::format("the offset is known only to +-{:.1f} mg (1 sigma; limit {:.0f} mg): the "
                        "poses lean one way, so the offset and the matrix are hard to tell apart; "
                        "add poses with the other faces up, or take more samples per pose",
                        offset_error / kG * 1e3, kGoodOffsetErrorG * 1e3)};
  }
  return {Verdict::kGood,
          fmt::format("RMS residual {:.2f} mg over {} poses{}", residual_g * 1e3, poses,
                      procedure == Procedure::kInPlane
                          ? "; the in-plane condition number is large by construction (its poses "
                            "leave the arm's plane only by noise) and the Y axis is discarded"
                          : fmt::format(", condition number {:.1f}", report.condition_number))};
}

}  // namespace

Judgement judge_fit(Procedure procedure, const FitReport& report, std::size_t poses,
                    double measured_pose_noise) {
  const double offset_error =
      procedure == Procedure::kInPlane ? 0.0 : offset_standard_error(report, measured_pose_noise);
  Judgement j = judge_fit_quality(procedure, report, poses, offset_error);
  j.offset_error = offset_error;
  return j;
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
  if (judgement.offset_error > 0.0) {
    out +=
        fmt::format("  offset known to +-{:.2f} mg (1 sigma)\n", judgement.offset_error / kG * 1e3);
  }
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
          {"offset_error_g",
           judgement.offset_error > 0.0 ? json(judgement.offset_error / kG) : json(nullptr)},
          {"verdict", std::string(to_string(judgement.verdict))},
          {"reason", judgement.reason}};
}

}  // namespace omega::ctl
