#include "omegad/status_report.hpp"

#include <fmt/format.h>

#include "omegad/protocol.hpp"

namespace omega::service {
namespace {

using nlohmann::ordered_json;

std::string plural(std::uint64_t n, std::string_view one, std::string_view many) {
  return fmt::format("{} {}", n, n == 1 ? one : many);
}

ordered_json duration_json(const DurationStats& d) {
  return {{"count", d.count},
          {"min", d.min_ns},
          {"median", d.median_ns},
          {"p99", d.p99_ns},
          {"max", d.max_ns}};
}

ordered_json sampling_json(const StatusFacts& f) {
  const Config& config = f.config;
  const SyncTimingPlan& timing = f.plan.timing;
  return {{"rate_hz", config.sampling.rate_hz},
          {"measured_rate_hz", f.pair_rate_hz},
          {"chip_rate_hz", config.sensors.sample_rate_hz},
          {"bus_khz", config.sensors.bus_khz},
          {"max_pair_rate_hz", timing.max_pair_rate_hz},
          {"read_delay_us", static_cast<double>(timing.read_delay_ns) / 1e3},
          {"strobe_width_us", static_cast<double>(timing.strobe_width_ns) / 1e3},
          {"filter_delay_s", f.filter_delay_s},
          {"pairs_estimated", f.pairs_estimated},
          {"valid_pairs", f.valid_pairs}};
}

ordered_json acquisition_json(const AcquisitionCounters& c) {
  return {{"ticks", c.ticks},
          {"pairs", c.pairs},
          {"misaligned_pairs", c.misaligned_pairs},
          {"late_pairs", c.late_pairs},
          {"missed_ticks", c.missed_ticks},
          {"overruns", c.overruns},
          {"sensor_faults", c.sensor_faults},
          {"recoveries", c.recoveries},
          {"timeouts", c.timeouts},
          {"trigger_errors", c.trigger_errors},
          {"irregular_ticks", c.irregular_ticks}};
}

ordered_json sensors_json(const StatusFacts& f) {
  const AcquisitionCounters& c = f.counters;
  ordered_json sensors = ordered_json::array();
  for (std::size_t i = 0; i < 2; ++i) {
    ordered_json sensor;
    sensor["address"] = fmt::format("0x{:02x}", f.config.sensors.addresses[i]);
    sensor["read_failures"] = c.read_failures[i];
    sensor["not_ready"] = c.not_ready[i];
    sensor["stale_reads"] = c.stale[i];
    if (f.sensors != nullptr) {
      const SensorSnapshot& n = f.sensors->sensors[i];
      sensor["healthy"] = n.healthy != 0;
      sensor["state"] = to_string(static_cast<Mpu9150State>(n.state));
      sensor["reads"] = n.counters.reads;
      sensor["bad_transfers"] = n.counters.bad_transfers;
      sensor["register_checks"] = n.counters.register_checks;
      sensor["bad_registers"] = n.counters.bad_registers;
      sensor["resets"] = n.counters.resets;
      sensor["recoveries"] = n.counters.recoveries;
      sensor["data_ready_misses"] = n.counters.data_ready_misses;
      if (n.last_error[0] != '\0') sensor["last_error"] = std::string(n.last_error.data());
    }
    sensors.push_back(sensor);
  }
  return sensors;
}

ordered_json estimator_json(const StatusFacts& f) {
  ordered_json estimator = {{"kind", to_string(f.config.estimator.kind)}};
  if (f.latest != nullptr) {
    estimator["converged"] = (f.latest->flags & kFlagConverged) != 0;
    estimator["sign_unknown"] = (f.latest->flags & kFlagSignUnknown) != 0;
  }
  estimator["inconsistencies"] = f.inconsistencies;
  const CalibrationResiduals& residuals = f.config.estimator.residuals;
  estimator["residuals"] = {{"bias_mg", residuals.bias_mg},
                            {"scale_percent", residuals.scale_percent},
                            {"misalignment_deg", residuals.misalignment_deg}};
  return estimator;
}

ordered_json calibration_json(const StatusFacts& f) {
  const CalibrationIdentity& id = f.calibration;
  ordered_json calibration = {{"file", id.file}, {"applied", id.applied}};
  if (id.applied) {
    calibration["method"] = id.method;
    calibration["created_utc"] = id.created_utc;
    if (!id.identity.empty()) calibration["identity"] = id.identity;
    calibration["digest"] = id.digest;
    calibration["loaded_utc"] = id.loaded_utc;
  }
  if (f.last_reload != nullptr) calibration["last_reload"] = *f.last_reload;
  return calibration;
}

ordered_json record_json(const RecorderStatus& r) {
  ordered_json record = {{"active", r.active},
                         {"file", r.file},
                         {"files", r.files},
                         {"rows", r.rows},
                         {"lost", r.lost}};
  if (!r.error.empty()) record["error"] = r.error;
  return record;
}

ordered_json realtime_json(const RealtimeOutcome& r) {
  ordered_json realtime = {
      {"sched_fifo", r.sched_fifo}, {"pinned", r.pinned}, {"memory_locked", r.memory_locked}};
  if (!r.problems.empty()) realtime["problems"] = r.problems;
  return realtime;
}

ordered_json simulation_json(const StatusFacts& f) {
  ordered_json simulation = simulation_status(f.config.simulation);
  if (f.faults == nullptr) return simulation;
  ordered_json list = ordered_json::array();
  for (const FaultProgress& p : *f.faults) {
    ordered_json fault = {
        {"kind", to_string(p.spec.kind)}, {"sensor", p.spec.sensor},     {"at_s", p.spec.at_s},
        {"for_s", p.spec.for_s},          {"phase", to_string(p.phase)}, {"ticks", p.ticks}};
    if (p.applied_ns != 0) fault["applied_mono_ns"] = p.applied_ns;
    if (p.cleared_ns != 0) fault["cleared_mono_ns"] = p.cleared_ns;
    list.push_back(fault);
  }
  simulation["faults"] = list;
  return simulation;
}

}  // namespace

ordered_json status_report(const StatusFacts& f) {
  const Config& config = f.config;
  ordered_json s;
  s["release"] = f.release;
  s["proto"] = kProtocolVersion;
  s["uptime_s"] = f.uptime_s;
  s["ready"] = f.ready;
  s["source"] = to_string(config.sensors.source);
  s["pid"] = f.pid;
  // What a new calibration record must be taken with to be accepted
  // (calibration_file.cpp).
  const Vec3& baseline = config.estimator.baseline_m;
  s["configuration"] = {{"accel_range", to_string(config.sensors.accel_range)},
                        {"gyro_range", to_string(config.sensors.gyro_range)},
                        {"baseline_m", {baseline.x(), baseline.y(), baseline.z()}}};
  // Every setting a client needs to run this pipeline on the same pairs
  // (omegactl record); the calibration is the file "calibration" names.
  s["pipeline"] = f.pipeline;
  s["sampling"] = sampling_json(f);
  s["output"] = {{"max_rate_hz", config.output.max_rate_hz}, {"messages_per_s", f.message_rate_hz}};
  s["trigger"] = {{"mode", to_string(config.trigger.mode)},
                  {"hardware_synchronous", f.hardware_synchronous}};
  s["acquisition"] = acquisition_json(f.counters);
  s["tick_interval_error_ns"] = duration_json(f.counters.tick_interval_error);
  s["skew_ns"] = duration_json(f.counters.skew);
  s["sensors"] = sensors_json(f);
  s["estimator"] = estimator_json(f);
  s["calibration"] = calibration_json(f);
  if (f.record != nullptr) s["record"] = record_json(*f.record);
  s["realtime"] = realtime_json(f.realtime);
  if (f.simulated) s["simulation"] = simulation_json(f);
  return s;
}

FaultSummary summarize_faults(const FaultCounts& now, const FaultCounts& before) {
  const AcquisitionCounters& c = now.acquisition;
  const AcquisitionCounters& b = before.acquisition;
  FaultSummary out;
  // `cause`, when given, says why, in brackets after the count.
  auto note = [&out](std::uint64_t n, std::string_view one, std::string_view many,
                     const std::string& cause = {}) {
    if (n == 0) return;
    out.faults.push_back(plural(n, one, many) + (cause.empty() ? "" : " (" + cause + ")"));
    out.kinds += one;
  };
  note(c.read_failures[0] + c.read_failures[1] - b.read_failures[0] - b.read_failures[1],
       "failed read", "failed reads");
  note(c.not_ready[0] + c.not_ready[1] - b.not_ready[0] - b.not_ready[1],
       "read of a sensor being reset", "reads of a sensor being reset");
  note(c.stale[0] + c.stale[1] - b.stale[0] - b.stale[1], "stale read", "stale reads");
  note(c.overruns - b.overruns, "overrun", "overruns");
  // Which cause: a host that read too late, or a strobe a chip never saw.
  const std::uint64_t late = c.late_pairs - b.late_pairs;
  note(c.misaligned_pairs - b.misaligned_pairs, "misaligned pair", "misaligned pairs",
       late == 0
           ? std::string()
           : plural(late, "pair", "pairs") + " read after the tag window: the host woke late");
  note(c.missed_ticks - b.missed_ticks, "missed tick", "missed ticks");
  note(c.recoveries - b.recoveries, "sensor recovery", "sensor recoveries");
  note(now.inconsistencies - before.inconsistencies,
       "estimate inconsistent with the data (reacquiring)",
       "estimates inconsistent with the data (reacquiring)");
  return out;
}

}  // namespace omega::service
