#include "recording/replay.hpp"

#include <fmt/format.h>

#include <cmath>
#include <iterator>
#include <nlohmann/json.hpp>

#include "recording/smooth.hpp"

namespace omega::recording {
namespace {

void append_value(std::string& out, double value) {
  out.push_back(',');
  if (std::isfinite(value)) fmt::format_to(std::back_inserter(out), "{}", value);
}

}  // namespace

std::string estimates_csv_header(bool with_reference) {
  std::string out =
      "seq,t_mono_ns,omega,sigma,omega_c,omega_t,alpha,gyro_1_x,gyro_1_y,gyro_1_z,gyro_2_x,"
      "gyro_2_y,gyro_2_z,flags";
  if (with_reference) out += ",ref_omega";
  out.push_back('\n');
  return out;
}

void append_estimates_row(std::string& out, const PublishedValues& v, bool with_reference,
                          double reference) {
  fmt::format_to(std::back_inserter(out), "{},{}", v.seq, v.t_mono_ns);
  for (const double value : {v.omega, v.sigma, v.omega_c, v.omega_t, v.alpha}) {
    append_value(out, value);
  }
  for (const Vec3& g : v.gyro) {
    for (int i = 0; i < 3; ++i) append_value(out, g(i));
  }
  out.push_back(',');
  bool first = true;
  for (int bit = 0; bit < kPublishedFlagCount; ++bit) {
    if ((v.flags & (1u << bit)) == 0) continue;
    if (!first) out.push_back('|');
    first = false;
    out += published_flag_name(bit);
  }
  if (with_reference) append_value(out, reference);
  out.push_back('\n');
}

PipelineConfig replay_config(const RecordingHeader& header, const ReplayOverrides& overrides) {
  PipelineConfig config = pipeline_config(header);
  if (overrides.filter_order) config.filter_order = *overrides.filter_order;
  if (overrides.filter_cutoff_hz) config.filter_cutoff_hz = *overrides.filter_cutoff_hz;
  if (overrides.estimator_kind && !is_estimator_kind(*overrides.estimator_kind)) {
    throw RecordingError(
        fmt::format("estimator \"{}\" is not known; use fused, centripetal or "
                    "tangential",
                    *overrides.estimator_kind));
  }
  return config;
}

ReplayResult replay(PairReader& reader, const ReplayOverrides& overrides,
                    const std::function<void(const ReplayStep&)>& sink) {
  const RecordingHeader& header = reader.header();
  ReplayResult result;
  result.config = replay_config(header, overrides);
  result.estimator_kind = overrides.estimator_kind.value_or(header.estimator_kind);
  Pipeline pipeline(result.config);

  // The reference goes through the pipeline's own low-pass, so it carries the
  // same delay and attenuation as the estimates (a perfect gyro, filtered alike).
  const bool with_reference = reader.has_reference();
  BesselFilter reference_filter(design_bessel_lowpass(
      result.config.filter_order, result.config.filter_cutoff_hz, result.config.sample_rate_hz));
  bool reference_started = false;
  std::vector<double> reference;
  std::array<std::vector<double>, 3> omega;
  std::array<std::vector<double>, 3> sigma;

  const PublishingContext publishing{.estimator_kind = result.estimator_kind,
                                     .calibrated = header.calibration_applied,
                                     .simulated = header.simulated};
  RecordedPair row;
  ReplayStep step;
  while (reader.next(row)) {
    step.row = &row;
    step.output = pipeline.process(row.pair);
    step.values = published_values(step.output, row.pair.flags, publishing);
    step.reference = std::numeric_limits<double>::quiet_NaN();
    if (with_reference && std::isfinite(row.ref_omega)) {
      if (!reference_started) {
        reference_filter.reset_steady(row.ref_omega);
        reference_started = true;
      }
      step.reference = reference_filter.filter(row.ref_omega);
    }
    if (with_reference) {
      reference.push_back(step.reference);
      const Estimate* estimates[3] = {&step.output.fused, &step.output.centripetal,
                                      &step.output.tangential};
      const bool held = (step.output.pipeline_flags & kPipelineHeld) != 0;
      for (std::size_t e = 0; e < 3; ++e) {
        // A held pair repeats an old estimate, not a measurement of this
        // instant; an estimate not yet converged is one the daemon does not
        // flag "converged", and no user would trust it either.
        const bool trusted = !held && (estimates[e]->flags & kEstNotConverged) == 0;
        omega[e].push_back(trusted ? estimates[e]->omega
                                   : std::numeric_limits<double>::quiet_NaN());
        sigma[e].push_back(estimates[e]->sigma);
      }
    }
    if (sink) sink(step);
    ++result.pairs;
  }
  result.truncated = reader.truncated();
  if (with_reference) {
    result.summary = summarize(reference, omega, sigma, result.config.sample_rate_hz);
  }
  return result;
}

ReplayResult replay_smoothed(PairReader& reader, const ReplayOverrides& overrides,
                             const std::function<void(const ReplayStep&, double, double)>& sink) {
  std::vector<RecordedPair> rows;
  std::vector<ReplayStep> steps;
  std::vector<double> forward_omega;
  std::vector<double> forward_sigma;
  std::vector<double> reference;
  ReplayResult result = replay(reader, overrides, [&](const ReplayStep& step) {
    rows.push_back(*step.row);
    steps.push_back(step);
    steps.back().row = nullptr;
    const Estimate& f = step.output.fused;
    const bool trusted = (step.output.pipeline_flags & kPipelineHeld) == 0 &&
                         (f.flags & (kEstNotConverged | kEstInvalidInput)) == 0;
    forward_omega.push_back(trusted ? f.omega : std::numeric_limits<double>::quiet_NaN());
    forward_sigma.push_back(f.sigma);
    reference.push_back(step.reference);
  });
  std::vector<SamplePair> pairs;
  pairs.reserve(rows.size());
  for (const RecordedPair& row : rows) pairs.push_back(row.pair);
  const SmoothedSeries smoothed =
      smooth_two_filter(pairs, result.config, forward_omega, forward_sigma);
  if (result.summary) {
    const std::size_t half = metrics::half_window(result.config.sample_rate_hz);
    result.summary->smoothed = metrics::accumulate_errors(
        smoothed.omega, smoothed.sigma, reference, metrics::find_extrema(reference, half), half);
  }
  if (sink) {
    for (std::size_t k = 0; k < steps.size(); ++k) {
      steps[k].row = &rows[k];
      sink(steps[k], smoothed.omega[k], smoothed.sigma[k]);
    }
  }
  return result;
}

ReplaySummary summarize(const std::vector<double>& reference,
                        const std::array<std::vector<double>, 3>& omega,
                        const std::array<std::vector<double>, 3>& sigma, double rate_hz) {
  ReplaySummary summary;
  const std::size_t half = metrics::half_window(rate_hz);
  const metrics::Extrema extrema = metrics::find_extrema(reference, half);
  summary.turning_points = extrema.minima.size();
  summary.peaks = extrema.maxima.size();
  for (std::size_t e = 0; e < 3; ++e) {
    summary.estimators[e] =
        metrics::accumulate_errors(omega[e], sigma[e], reference, extrema, half);
  }
  return summary;
}

std::string format_summary(const ReplayResult& r, const std::string& file) {
  std::string out;
  auto it = std::back_inserter(out);
  fmt::format_to(
      it, "{}: {} pairs, {:.1f} s at {:g} Hz; estimator {}, Bessel order {}, {:g} Hz{}\n", file,
      r.pairs, static_cast<double>(r.pairs) / r.config.sample_rate_hz, r.config.sample_rate_hz,
      r.estimator_kind, r.config.filter_order, r.config.filter_cutoff_hz,
      r.truncated ? "; its cut-off last line was ignored" : "");
  if (!r.summary) {
    out += "no ref_omega column: no accuracy summary\n";
    return out;
  }
  const ReplaySummary& s = *r.summary;
  fmt::format_to(it,
                 "Error against ref_omega through the same filter, deg/s ({} turning points, {} "
                 "peaks, +-25 ms windows):\n",
                 s.turning_points, s.peaks);
  fmt::format_to(it, "{:<12} {:>9} {:>9} {:>9} {:>6} {:>8} {:>8}\n", "estimator", "min rate",
                 "max rate", "run RMS", "sign", "2 sigma", "samples");
  for (std::size_t e = 0; e < 3; ++e) {
    const metrics::ErrorSums& m = s.estimators[e];
    fmt::format_to(it, "{:<12} {:>9.3f} {:>9.3f} {:>9.3f} {:>6} {:>7.1f}% {:>8}\n",
                   kEstimatorNames[e], m.min_rms() * kRadToDeg, m.max_rms() * kRadToDeg,
                   m.run_rms() * kRadToDeg, m.sign_errors, 100.0 * m.coverage(), m.run_n);
  }
  if (s.smoothed) {
    const metrics::ErrorSums& m = *s.smoothed;
    fmt::format_to(it, "{:<12} {:>9.3f} {:>9.3f} {:>9.3f} {:>6} {:>7.1f}% {:>8}\n", "smoothed",
                   m.min_rms() * kRadToDeg, m.max_rms() * kRadToDeg, m.run_rms() * kRadToDeg,
                   m.sign_errors, 100.0 * m.coverage(), m.run_n);
  }
  return out;
}

std::string format_summary_json(const ReplayResult& r, const std::string& file) {
  using nlohmann::ordered_json;
  const auto number = [](double v) { return std::isfinite(v) ? ordered_json(v) : ordered_json(); };
  ordered_json j = {{"file", file},
                    {"pairs", r.pairs},
                    {"truncated", r.truncated},
                    {"sample_rate_hz", r.config.sample_rate_hz},
                    {"estimator", r.estimator_kind},
                    {"filter_order", r.config.filter_order},
                    {"filter_cutoff_hz", r.config.filter_cutoff_hz}};
  if (r.summary) {
    const ReplaySummary& s = *r.summary;
    ordered_json estimators = ordered_json::object();
    for (std::size_t e = 0; e < 4; ++e) {
      if (e == 3 && !s.smoothed) break;
      const metrics::ErrorSums& m = e < 3 ? s.estimators[e] : *s.smoothed;
      estimators[e < 3 ? std::string(kEstimatorNames[e]) : "smoothed"] = {
          {"min_rate_rms_degps", number(m.min_rms() * kRadToDeg)},
          {"max_rate_rms_degps", number(m.max_rms() * kRadToDeg)},
          {"run_rms_degps", number(m.run_rms() * kRadToDeg)},
          {"sign_errors", m.sign_errors},
          {"within_2sigma", number(m.coverage())},
          {"samples", m.run_n},
          {"skipped", m.skipped}};
    }
    j["summary"] = {
        {"turning_points", s.turning_points}, {"peaks", s.peaks}, {"estimators", estimators}};
  }
  return j.dump() + "\n";
}

}  // namespace omega::recording
