#include "omegactl/record.hpp"

#include <fmt/format.h>

#include <CLI/CLI.hpp>
#include <cerrno>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <optional>
#include <sstream>
#include <variant>

#include "omega/calibration_record.hpp"
#include "omega/units.hpp"
#include "omegactl/connection.hpp"
#include "protocol/messages.hpp"
#include "protocol/pipeline_json.hpp"
#include "published/published.hpp"
#include "recording/recorded_pair.hpp"
#include "recording/writer.hpp"

namespace omega::ctl {
namespace {

volatile std::sig_atomic_t g_record_stop = 0;
void on_record_stop(int) {
  g_record_stop = 1;
}

/// The calibration the daemon has in effect, read from the file STATUS
/// names and proven the same by its digest.
CalibrationRecord calibration_in_effect(const protocol::Status::Calibration& calibration) {
  const std::string& file = calibration.file;
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    throw std::runtime_error(fmt::format(
        "the daemon uses the calibration {}, which cannot be read here: {}; record as a user "
        "who can read it",
        file, std::strerror(errno)));
  }
  std::ostringstream text;
  text << in.rdbuf();
  const std::string bytes = text.str();
  const std::string& digest = calibration.digest;
  if (fnv1a64_hex(bytes) != digest) {
    throw std::runtime_error(fmt::format(
        "{} has changed since the daemon loaded it (digest {} here, {} in the daemon): reload "
        "the daemon (omegactl reload) or restore the file, then record",
        file, fnv1a64_hex(bytes), digest));
  }
  try {
    return parse_calibration_toml(bytes, file);
  } catch (const CalibrationError& error) {
    throw std::runtime_error(
        fmt::format("the daemon's calibration cannot be read here: {}", error.what()));
  }
}

/// The header: the pipeline's settings as the daemon's STATUS gives them,
/// and the calibration in effect, so a replay runs the daemon's pipeline.
recording::RecordingHeader header_for(const protocol::Status& status, const std::string& socket,
                                      const std::string& version,
                                      recording::ReferenceSource reference) {
  recording::RecordingHeader h;
  h.created_utc = recording::current_utc();
  h.source = fmt::format("omegad {} on {}", version, socket);
  h.simulated = status.source == "simulated";
  const auto accel_range = parse_accel_range(status.configuration.accel_range);
  const auto gyro_range = parse_gyro_range(status.configuration.gyro_range);
  if (!accel_range || !gyro_range) {
    throw std::runtime_error(fmt::format(
        "the daemon on {} does not say its accel_range and gyro_range; upgrade omegad", socket));
  }
  h.accel_range = *accel_range;
  h.gyro_range = *gyro_range;
  h.estimator_kind = status.estimator.kind;
  if (!recording::is_estimator_kind(h.estimator_kind)) {
    throw std::runtime_error(
        fmt::format("the daemon on {} names no estimator kind ({}); upgrade "
                    "omegad",
                    socket, h.estimator_kind));
  }
  PipelineConfig pipeline = protocol::pipeline_from_json(status.pipeline);
  const protocol::Status::Calibration& calibration = status.calibration;
  h.calibration_applied = calibration.applied;
  if (h.calibration_applied) {
    const CalibrationRecord record = calibration_in_effect(calibration);
    pipeline.calibration = record.set;
    h.calibration_file = calibration.file;
    h.calibration_method = calibration.method;
    h.calibration_created_utc = calibration.created_utc;
    h.calibration_identity = calibration.identity.value_or("");
    h.calibration_digest = calibration.digest;
  }
  recording::set_pipeline(h, pipeline);
  h.reference = reference;
  // The daemon's own view of the simulation, as STATUS gave it.
  if (status.simulation) h.extra["simulation"] = protocol::to_json(*status.simulation).dump();
  return h;
}

/// One OMEGA message with "raw" back into the pair the daemon's pipeline saw.
recording::RecordedPair pair_from(const protocol::Omega& m,
                                  const recording::RecordingHeader& header,
                                  bool hardware_synchronous) {
  recording::RecordedPair row;
  SamplePair& p = row.pair;
  p.seq = m.seq;
  p.tick_ns = m.t_mono_ns;
  std::uint32_t published = 0;
  for (const std::string& flag : m.flags) {
    if (const auto bit = published_flag_named(flag)) published |= *bit;
  }
  const std::uint32_t flags = pair_flags_of(published, hardware_synchronous);
  if (!m.raw) {
    // The daemon sends no raw pair when a read failed: the pipeline held.
    p.flags = flags | kPairSensorFault;
    return row;
  }
  p.flags = flags;
  const protocol::RawPair& raw = *m.raw;
  for (std::size_t i = 0; i < 2; ++i) {
    // The SI values as sent (the daemon's own); saturation as to_si marks it.
    std::array<std::int16_t, 7> counts{};
    for (std::size_t k = 0; k < 7; ++k) counts[k] = static_cast<std::int16_t>(raw.counts[i][k]);
    recording::ChipReading reading;
    reading.counts = recording::raw_imu_of(counts);
    reading.accel_mps2 = protocol::vec3(raw.accel[i]);
    reading.gyro_radps = protocol::vec3(raw.gyro[i]);
    reading.temperature_c = raw.temperature_c[i];
    reading.fsync_tag = static_cast<std::uint8_t>(raw.fsync[i]);
    reading.read_done_ns = raw.read_done_ns[i];
    recording::set_chip_reading(p, i, reading, header);
  }
  recording::set_reference(row, header, true, std::numeric_limits<double>::quiet_NaN());
  return row;
}

}  // namespace

RecordCommand::RecordCommand(CLI::App& app)
    : Subcommand(app, "record", "Record the raw pairs of a running omegad, for omegactl replay") {
  command()
      .add_option("FILE", file_, "The recording to write (CSV, docs/recording.md)")
      ->required();
  command()
      .add_option("--seconds", seconds_, "Stop after this many seconds (default: Ctrl-C)")
      ->check(CLI::PositiveNumber);
  command().add_option("-c,--config", config_,
                       "Not needed: the settings come from the daemon (accepted, and ignored "
                       "with a note)");
  command()
      .add_option("--ref", reference_,
                  "ref_omega column: none, or gyro1 (sensor 1's gyro about the sign axis)")
      ->check(CLI::IsMember({"none", "gyro1"}));
  command().add_flag("--force", force_, "Overwrite FILE if it exists");
}

int RecordCommand::run(const std::string& socket) {
  std::signal(SIGINT, on_record_stop);
  std::signal(SIGTERM, on_record_stop);
  if (!config_.empty()) {
    std::fprintf(stderr,
                 "omegactl: note: --config %s is not read: the pipeline's settings come from the "
                 "daemon's STATUS\n",
                 config_.c_str());
  }
  Connection connection(socket);
  const auto version = await<protocol::Version>(connection, kReplyTimeoutMs, &g_record_stop);
  connection.send_line(R"({"cmd":"status"})");
  const auto status = await<protocol::Status>(connection, kReplyTimeoutMs, &g_record_stop);
  const bool hardware_synchronous = status.trigger.hardware_synchronous;
  const recording::RecordingHeader header =
      header_for(status, socket, version.release,
                 reference_ == "gyro1" ? recording::ReferenceSource::kGyro1
                                       : recording::ReferenceSource::kNone);
  recording::RecordingWriter writer(file_, header, force_);
  connection.send_line(protocol::watch_request(std::nullopt, true));

  std::uint64_t lost = 0;
  std::uint64_t faults = 0;
  std::optional<std::uint64_t> last_seq;
  std::optional<MonoNs> first_tick;
  const auto limit_ns = static_cast<MonoNs>(seconds_ * 1e9);
  auto last_flush = std::chrono::steady_clock::now();
  bool done = false;
  while (!done && g_record_stop == 0) {
    const std::optional<Reply> reply = read_message(connection, 200);
    const auto now = std::chrono::steady_clock::now();
    if (now - last_flush >= std::chrono::seconds(1)) {
      // Also when the daemon has nothing to send: what came is on the disk.
      writer.flush();
      last_flush = now;
    }
    if (!reply) continue;
    if (const auto* error = std::get_if<protocol::Error>(&reply->message)) {
      throw std::runtime_error("omegad: " + error->message);
    }
    const auto* m = std::get_if<protocol::Omega>(&reply->message);
    if (m == nullptr) continue;
    const recording::RecordedPair row = pair_from(*m, header, hardware_synchronous);
    if (!first_tick) first_tick = row.pair.tick_ns;
    if (limit_ns > 0 && row.pair.tick_ns - *first_tick >= limit_ns) break;
    if (last_seq && row.pair.seq != *last_seq + 1) lost += row.pair.seq - *last_seq - 1;
    last_seq = row.pair.seq;
    if ((row.pair.flags & kPairSensorFault) != 0) ++faults;
    writer.append(row);
  }
  writer.close();
  std::printf("%llu pairs (%.1f s) written to %s", static_cast<unsigned long long>(writer.rows()),
              static_cast<double>(writer.rows()) / header.sample_rate_hz, file_.c_str());
  if (faults > 0) std::printf("; %llu with a failed read", static_cast<unsigned long long>(faults));
  std::printf("\n");
  if (lost > 0) {
    std::fprintf(stderr,
                 "omegactl: %llu pairs were lost on the way (this client was too slow, or the "
                 "daemon dropped them): replay differs from the live estimates after each gap\n",
                 static_cast<unsigned long long>(lost));
    return 3;
  }
  return 0;
}

}  // namespace omega::ctl
