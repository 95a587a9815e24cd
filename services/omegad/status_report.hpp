// What omegad says about itself: the body of a STATUS message
// (docs/protocol.md) and the fault line of each status interval, shaped from
// facts the daemon gathers. No clock, no I/O: the daemon reads its parts,
// these functions only lay the facts out, so the schema can be tested
// without a running daemon.
#pragma once

#include <cstdint>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "acquisition/sync_acquisition.hpp"
#include "omegad/calibration_file.hpp"
#include "omegad/config.hpp"
#include "omegad/fault_schedule.hpp"
#include "omegad/realtime.hpp"
#include "omegad/recorder.hpp"
#include "omegad/sample.hpp"
#include "omegad/sampler.hpp"
#include "omegad/sensor_rig.hpp"
#include "protocol/messages.hpp"

namespace omega::service {

/// Everything STATUS reports, as the daemon found it at the request. The
/// pointers are null for what does not exist (yet): no pair sampled, no
/// reload attempted, no [record] file, not simulated.
struct StatusFacts {
  const Config& config;
  const RigPlan& plan;
  std::string_view release;
  long long pid = 0;
  double uptime_s = 0.0;
  bool ready = false;
  /// The pipeline's settings, encoded once at start-up (protocol::pipeline_json).
  const nlohmann::ordered_json& pipeline;
  double pair_rate_hz = 0.0;     ///< measured over the last status interval
  double message_rate_hz = 0.0;  ///< likewise, messages sent to clients
  double filter_delay_s = 0.0;
  std::uint64_t pairs_estimated = 0;
  std::uint64_t valid_pairs = 0;
  bool hardware_synchronous = false;
  AcquisitionCounters counters;
  const SamplerSnapshot* sensors = nullptr;
  const PublishedSample* latest = nullptr;
  std::uint64_t inconsistencies = 0;
  const CalibrationIdentity& calibration;
  const protocol::Reload* last_reload = nullptr;
  const RecorderStatus* record = nullptr;
  const RealtimeOutcome& realtime;
  bool simulated = false;
  /// With [[simulation.faults]]: each fault's progress.
  const std::vector<FaultProgress>* faults = nullptr;
};

/// The STATUS message, "clients" excepted (the server adds what it alone knows).
[[nodiscard]] protocol::Status status_report(const StatusFacts& facts);

/// The counters a fault line is the difference of.
struct FaultCounts {
  AcquisitionCounters acquisition;
  std::uint64_t inconsistencies = 0;
};

/// The faults of one status interval, e.g. "3 overruns", in a fixed order;
/// `kinds` names which kinds occurred, so a repeat of the same kinds can be
/// told from a new one.
struct FaultSummary {
  std::vector<std::string> faults;
  std::string kinds;
};
[[nodiscard]] FaultSummary summarize_faults(const FaultCounts& now, const FaultCounts& before);

}  // namespace omega::service
