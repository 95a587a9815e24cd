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
#include <nlohmann/json.hpp>
#include <sstream>

#include "omega/calibration_record.hpp"
#include "omega/units.hpp"
#include "omegactl/connection.hpp"
#include "protocol/pipeline_json.hpp"
#include "published/published.hpp"
#include "recording/recorded_pair.hpp"
#include "recording/writer.hpp"

namespace omega::ctl {
namespace {

using nlohmann::json;

volatile std::sig_atomic_t g_record_stop = 0;
void on_record_stop(int) {
  g_record_stop = 1;
}

/// The calibration the daemon has in effect, read from the file STATUS
/// names and proven the same by its digest.
CalibrationRecord calibration_in_effect(const json& calibration) {
  const std::string file = calibration.value("file", "");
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
  const std::string digest = calibration.value("digest", "");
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
recording::RecordingHeader header_for(const json& status, const std::string& socket,
                                      const std::string& version,
                                      recording::ReferenceSource reference) {
  recording::RecordingHeader h;
  h.created_utc = recording::current_utc();
  h.source = fmt::format("omegad {} on {}", version, socket);
  h.simulated = status.value("source", "") == "simulated";
  const json configuration = status.value("configuration", json::object());
  const auto accel_range = parse_accel_range(configuration.value("accel_range", ""));
  const auto gyro_range = parse_gyro_range(configuration.value("gyro_range", ""));
  if (!accel_range || !gyro_range) {
    throw std::runtime_error(fmt::format(
        "the daemon on {} does not say its accel_range and gyro_range; upgrade omegad", socket));
  }
  h.accel_range = *accel_range;
  h.gyro_range = *gyro_range;
  h.estimator_kind = status.value("estimator", json::object()).value("kind", "");
  if (!recording::is_estimator_kind(h.estimator_kind)) {
    throw std::runtime_error(
        fmt::format("the daemon on {} names no estimator kind ({}); upgrade "
                    "omegad",
                    socket, h.estimator_kind));
  }
  PipelineConfig pipeline = protocol::pipeline_from_json(status.value("pipeline", json()));
  const json calibration = status.value("calibration", json::object());
  h.calibration_applied = calibration.value("applied", false);
  if (h.calibration_applied) {
    const CalibrationRecord record = calibration_in_effect(calibration);
    pipeline.calibration = record.set;
    h.calibration_file = calibration.value("file", "");
    h.calibration_method = calibration.value("method", "");
    h.calibration_created_utc = calibration.value("created_utc", "");
    h.calibration_identity = calibration.value("identity", "");
    h.calibration_digest = calibration.value("digest", "");
  }
  recording::set_pipeline(h, pipeline);
  h.reference = reference;
  // The daemon's own view of the simulation, as STATUS gave it.
  if (status.contains("simulation")) h.extra["simulation"] = status["simulation"].dump();
  return h;
}

template <typename T, std::size_t N>
void read_array(const json& value, std::array<T, N>& out) {
  if (!value.is_array() || value.size() != N) throw std::runtime_error("bad raw array");
  for (std::size_t i = 0; i < N; ++i) out[i] = value[i].get<T>();
}

Vec3 read_vec(const json& value) {
  std::array<double, 3> v{};
  read_array(value, v);
  return Vec3(v[0], v[1], v[2]);
}

/// One OMEGA message with "raw" back into the pair the daemon's pipeline saw.
recording::RecordedPair pair_from(const json& m, const recording::RecordingHeader& header,
                                  bool hardware_synchronous) {
  recording::RecordedPair row;
  SamplePair& p = row.pair;
  p.seq = m.at("seq").get<std::uint64_t>();
  p.tick_ns = m.at("t_mono_ns").get<MonoNs>();
  std::uint32_t published = 0;
  for (const auto& flag : m.value("flags", json::array())) {
    if (const auto bit = published_flag_named(flag.get<std::string>())) published |= *bit;
  }
  const std::uint32_t flags = pair_flags_of(published, hardware_synchronous);
  const auto raw = m.find("raw");
  if (raw == m.end()) {
    // The daemon sends no raw pair when a read failed: the pipeline held.
    p.flags = flags | kPairSensorFault;
    return row;
  }
  p.flags = flags;
  std::array<std::array<std::int16_t, 7>, 2> counts{};
  read_array(raw->at("counts")[0], counts[0]);
  read_array(raw->at("counts")[1], counts[1]);
  std::array<double, 2> temperature{};
  read_array(raw->at("temperature_c"), temperature);
  std::array<int, 2> fsync{};
  read_array(raw->at("fsync"), fsync);
  std::array<MonoNs, 2> read_done_ns{};
  read_array(raw->at("read_done_ns"), read_done_ns);
  for (std::size_t i = 0; i < 2; ++i) {
    // The SI values as sent (the daemon's own); saturation as to_si marks it.
    recording::ChipReading reading;
    reading.counts = recording::raw_imu_of(counts[i]);
    reading.accel_mps2 = read_vec(raw->at("accel")[i]);
    reading.gyro_radps = read_vec(raw->at("gyro")[i]);
    reading.temperature_c = temperature[i];
    reading.fsync_tag = static_cast<std::uint8_t>(fsync[i]);
    reading.read_done_ns = read_done_ns[i];
    recording::set_chip_reading(p, i, reading, header);
  }
  recording::set_reference(row, header, true, std::numeric_limits<double>::quiet_NaN());
  return row;
}

}  // namespace

RecordCommand::RecordCommand(CLI::App& app)
    : command_(app.add_subcommand(
          "record", "Record the raw pairs of a running omegad, for omegactl replay")) {
  command_->add_option("FILE", file_, "The recording to write (CSV, docs/recording.md)")
      ->required();
  command_->add_option("--seconds", seconds_, "Stop after this many seconds (default: Ctrl-C)")
      ->check(CLI::PositiveNumber);
  command_->add_option("-c,--config", config_,
                       "Not needed: the settings come from the daemon (accepted, and ignored "
                       "with a note)");
  command_
      ->add_option("--ref", reference_,
                   "ref_omega column: none, or gyro1 (sensor 1's gyro about the sign axis)")
      ->check(CLI::IsMember({"none", "gyro1"}));
  command_->add_flag("--force", force_, "Overwrite FILE if it exists");
}

bool RecordCommand::selected() const {
  return command_->parsed();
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
  const json version = await_class(connection, "VERSION", kReplyTimeoutMs, &g_record_stop).message;
  connection.send_line(R"({"cmd":"status"})");
  const json status = await_class(connection, "STATUS", kReplyTimeoutMs, &g_record_stop).message;
  const bool hardware_synchronous =
      status.value("trigger", json::object()).value("hardware_synchronous", false);
  const recording::RecordingHeader header =
      header_for(status, socket, version.value("release", "?"),
                 reference_ == "gyro1" ? recording::ReferenceSource::kGyro1
                                       : recording::ReferenceSource::kNone);
  recording::RecordingWriter writer(file_, header, force_);
  connection.send_line(R"({"cmd":"watch","raw":true})");

  std::uint64_t lost = 0;
  std::uint64_t faults = 0;
  std::optional<std::uint64_t> last_seq;
  std::optional<MonoNs> first_tick;
  const auto limit_ns = static_cast<MonoNs>(seconds_ * 1e9);
  auto last_flush = std::chrono::steady_clock::now();
  bool done = false;
  while (!done && g_record_stop == 0) {
    const auto line = connection.read_line(200);
    const auto now = std::chrono::steady_clock::now();
    if (now - last_flush >= std::chrono::seconds(1)) {
      // Also when the daemon has nothing to send: what came is on the disk.
      writer.flush();
      last_flush = now;
    }
    if (!line) continue;
    const json m = json::parse(*line, nullptr, false);
    if (m.is_discarded() || !m.is_object()) continue;
    const std::string cls = m.value("class", "");
    if (cls == "ERROR") throw std::runtime_error("omegad: " + m.value("message", *line));
    if (cls != "OMEGA") continue;
    const recording::RecordedPair row = pair_from(m, header, hardware_synchronous);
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
