#include "omegad/recorder.hpp"

#include <fmt/format.h>
#include <sys/stat.h>

#include <chrono>
#include <ctime>
#include <filesystem>

#include "omegad/pipeline_settings.hpp"
#include "omegad/protocol.hpp"
#include "omegad/sensor_rig.hpp"
#include "recording/recorded_pair.hpp"
#include "recording/streams.hpp"

namespace omega::service {
namespace {

/// How often the recorder drains the ring: far inside the ring's 4096 pairs
/// at any rate, and short enough that stop() is prompt.
constexpr auto kDrainPeriod = std::chrono::milliseconds(50);
/// While no pair comes (a stalled trigger), what came is still synced this often.
constexpr auto kIdleFlushPeriod = std::chrono::seconds(1);

Vec3 to_vec(const std::array<double, 3>& a) {
  return Vec3(a[0], a[1], a[2]);
}

bool exists(const std::string& path) {
  struct stat st {};
  return ::stat(path.c_str(), &st) == 0;
}

}  // namespace

recording::RecordingHeader recording_header(const Config& config,
                                            const CalibrationIdentity& identity,
                                            const CalibrationSet* set, std::string source,
                                            recording::ReferenceSource reference) {
  recording::RecordingHeader h;
  h.created_utc = recording::current_utc();
  h.source = std::move(source);
  h.simulated = config.sensors.source == SensorSource::kSimulated;
  h.accel_range = config.sensors.accel_range;
  h.gyro_range = config.sensors.gyro_range;
  h.estimator_kind = std::string(to_string(config.estimator.kind));
  recording::set_pipeline(h,
                          daemon_pipeline_config(config, set != nullptr ? *set : CalibrationSet{}));
  h.reference = reference;
  if (h.simulated)
    h.extra["simulation"] = protocol::to_json(simulation_status(config.simulation)).dump();
  h.calibration_applied = set != nullptr;
  if (set != nullptr) {
    h.calibration_file = identity.file;
    h.calibration_method = identity.method;
    h.calibration_created_utc = identity.created_utc;
    h.calibration_identity = identity.identity;
    h.calibration_digest = identity.digest;
  }
  return h;
}

recording::RecordedPair recorded_pair(const PublishedSample& s,
                                      const recording::RecordingHeader& header) {
  recording::RecordedPair row;
  SamplePair& p = row.pair;
  p.seq = s.seq;
  p.tick_ns = s.t_mono_ns;
  p.flags = s.pair_flags;
  for (std::size_t i = 0; i < 2; ++i) {
    // The SI values are the sampling thread's own, not recomputed: the
    // recording holds exactly what the pipeline was given.
    recording::ChipReading reading;
    reading.counts = recording::raw_imu_of(s.counts[i]);
    reading.accel_mps2 = to_vec(s.raw_accel[i]);
    reading.gyro_radps = to_vec(s.raw_gyro[i]);
    reading.temperature_c = s.temperature_c[i];
    reading.fsync_tag = s.fsync[i];
    reading.read_done_ns = s.read_done_ns[i];
    recording::set_chip_reading(p, i, reading, header);
  }
  recording::set_reference(row, header, s.raw_valid, s.truth_sample_omega);
  return row;
}

recording::ReferenceSource record_reference(const Config& config) {
  switch (config.record.reference) {
    case RecordReference::kAuto:
      return config.sensors.source == SensorSource::kSimulated ? recording::ReferenceSource::kTruth
                                                               : recording::ReferenceSource::kNone;
    case RecordReference::kNone: return recording::ReferenceSource::kNone;
    case RecordReference::kGyro1: return recording::ReferenceSource::kGyro1;
    case RecordReference::kTruth: return recording::ReferenceSource::kTruth;
  }
  return recording::ReferenceSource::kNone;
}

std::string expand_record_path(const std::string& pattern, std::int64_t utc_seconds) {
  std::string path = pattern;
  if (pattern.find('%') != std::string::npos) {
    const auto t = static_cast<std::time_t>(utc_seconds);
    std::tm utc{};
    gmtime_r(&t, &utc);
    std::string out(pattern.size() + 256, '\0');
    const std::size_t n = std::strftime(out.data(), out.size(), pattern.c_str(), &utc);
    if (n > 0) path = out.substr(0, n);
  }
  if (!exists(path)) return path;
  const std::filesystem::path p(path);
  const std::string stem = (p.parent_path() / p.stem()).string();
  const std::string extension = p.extension().string();
  for (int n = 2;; ++n) {
    std::string candidate = fmt::format("{}-{}{}", stem, n, extension);
    if (!exists(candidate)) return candidate;
  }
}

std::string streams_path(const std::string& pair_path) {
  const std::filesystem::path p(pair_path);
  return ((p.parent_path() / p.stem()).string() + ".streams") + p.extension().string();
}

Recorder::Recorder(const Config& config, const Publisher& publisher, std::string release,
                   const CalibrationIdentity& identity, const CalibrationSet* set,
                   std::shared_ptr<spdlog::logger> log, const AlignmentConfig* fifo_alignment)
    : config_(config),
      publisher_(publisher),
      release_(std::move(release)),
      log_(std::move(log)),
      reference_(record_reference(config)) {
  headers_.emplace(0, recording_header(config_, identity, set, "", reference_));
  cursor_ = publisher_.published();
  open_file(0);
  if (fifo_alignment != nullptr) {
    recording::RecordingHeader header = header_;
    header.source += "; the FIFO streams its pairs are made from";
    const std::string path = streams_path(status_.file);
    streams_ = std::make_unique<StreamRecorder>(
        path, recording::format_streams_header(header, *fifo_alignment));
    status_.streams =
        RecorderStatus::Streams{.active = true, .file = path, .events = 0, .error = {}};
    log_->info("recording both chips' FIFO streams to {}", path);
  }
}

Recorder::~Recorder() {
  stop();
}

void Recorder::start() {
  thread_ = std::thread([this] { run(); });
}

void Recorder::stop() {
  if (thread_.joinable()) {
    {
      const std::lock_guard lock(mutex_);
      stopping_ = true;
    }
    wake_.notify_all();
    thread_.join();
  }
  if (streams_) {
    try {
      streams_->close();
    } catch (const recording::RecordingError& error) {
      log_->error("stream recording: {}", error.what());
    }
    drain_streams();  // its final status
  }
  if (writer_) {
    try {
      writer_->close();
    } catch (const recording::RecordingError& error) {
      fail(error.what());
    }
    writer_.reset();
    const std::lock_guard lock(mutex_);
    status_.active = false;
  }
}

void Recorder::calibration_posted(std::uint64_t generation, const CalibrationIdentity& identity,
                                  const CalibrationSet& set) {
  recording::RecordingHeader header = recording_header(config_, identity, &set, "", reference_);
  const std::lock_guard lock(mutex_);
  headers_.insert_or_assign(static_cast<std::uint32_t>(generation), std::move(header));
}

RecorderStatus Recorder::status() const {
  const std::lock_guard lock(mutex_);
  return status_;
}

void Recorder::run() {
  auto last_flush = std::chrono::steady_clock::now();
  std::unique_lock lock(mutex_);
  while (!stopping_) {
    wake_.wait_for(lock, kDrainPeriod, [this] { return stopping_; });
    lock.unlock();
    const std::uint64_t before = cursor_;
    drain();
    drain_streams();
    const auto now = std::chrono::steady_clock::now();
    if (cursor_ != before) {
      last_flush = now;  // the writer syncs by tick time while pairs come
    } else if (now - last_flush >= kIdleFlushPeriod && writer_ && !failed_) {
      try {
        writer_->flush();
      } catch (const recording::RecordingError& error) {
        fail(error.what());
      }
      last_flush = now;
    }
    lock.lock();
  }
  lock.unlock();
  drain();  // what the sampling thread published before it stopped
  drain_streams();
}

void Recorder::drain_streams() {
  if (!streams_) return;  // status_.streams is set with it
  const bool was_active = status_.streams->active;
  const bool active = was_active && streams_->drain();
  if (was_active && !active && !streams_->error().empty()) {
    log_->error("stream recording {} ended: {}", streams_->path(), streams_->error());
  }
  const std::lock_guard lock(mutex_);
  status_.streams->active = active;
  status_.streams->events = streams_->events();
  status_.streams->error = streams_->error();
}

void Recorder::drain() {
  const std::uint64_t published = publisher_.published();
  if (published - cursor_ > Publisher::kCapacity) {
    const std::uint64_t lost = published - cursor_ - Publisher::kCapacity;
    cursor_ += lost;
    log_->warn(
        "recording {}: {} pairs lost (the disk kept the recorder waiting for more than "
        "{} pairs); the recording has a gap there",
        status_.file, lost, Publisher::kCapacity);
    const std::lock_guard lock(mutex_);
    status_.lost += lost;
  }
  PublishedSample sample;
  for (; cursor_ < publisher_.published(); ++cursor_) {
    const RingRead read = publisher_.read(cursor_, sample);
    if (read == RingRead::kNotYet) break;
    if (read == RingRead::kLost) {
      const std::lock_guard lock(mutex_);
      ++status_.lost;
      continue;
    }
    write(sample);
  }
}

void Recorder::write(const PublishedSample& sample) {
  if (failed_) return;
  try {
    if (sample.calibration_generation != generation_) {
      writer_->close();
      writer_.reset();
      open_file(sample.calibration_generation);
    }
    writer_->append(recorded_pair(sample, header_));
    const std::lock_guard lock(mutex_);
    ++status_.rows;
  } catch (const recording::RecordingError& error) {
    fail(error.what());
  }
}

void Recorder::open_file(std::uint32_t generation) {
  recording::RecordingHeader header;
  {
    const std::lock_guard lock(mutex_);
    const auto it = headers_.find(generation);
    if (it == headers_.end()) {
      throw recording::RecordingError(fmt::format(
          "recording: pairs with calibration generation {} came before their calibration",
          generation));
    }
    header = it->second;
  }
  const std::string path = expand_record_path(config_.record.file, std::time(nullptr));
  header.source = fmt::format("omegad {} ([record] of configuration {}){}", release_,
                              config_.source_file.string(),
                              generation > 0 ? ", after a calibration reload" : "");
  writer_.emplace(path, header, false);
  generation_ = generation;
  header_ = std::move(header);
  {
    const std::lock_guard lock(mutex_);
    status_.active = true;
    status_.file = path;
    ++status_.files;
  }
  log_->info("recording every pair to {}{}", path,
             generation > 0 ? " (a new file: the calibration was reloaded)" : "");
}

void Recorder::fail(const std::string& message) {
  if (failed_) return;
  failed_ = true;
  log_->error(
      "recording stopped: {}; the daemon runs on without it (fix the disk or "
      "[record] file, then restart omegad to record again)",
      message);
  const std::lock_guard lock(mutex_);
  status_.active = false;
  status_.error = message;
}

}  // namespace omega::service
