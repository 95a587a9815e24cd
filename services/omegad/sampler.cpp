#include "omegad/sampler.hpp"

#include <sys/prctl.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstring>

namespace omega::service {
namespace {

/// The sampling thread sleeps to absolute deadlines; an ordinary thread's
/// default 50 us timer slack would be added to every one of them.
constexpr unsigned long kTimerSlackNs = 1'000;

std::array<double, 3> to_array(const Vec3& v) {
  return {v.x(), v.y(), v.z()};
}

}  // namespace

Sampler::Sampler(const Config& config, SensorRig& rig, const PipelineConfig& pipeline,
                 Publisher& publisher)
    : config_(config),
      rig_(rig),
      pipeline_(pipeline),
      publisher_(publisher),
      filter_delay_s_(pipeline_.filter_delay_s()),
      truth_delay_ns_(static_cast<MonoNs>(std::llround(filter_delay_s_ * 1e9)) -
                      rig.sample_offset_ns()),
      snapshot_every_(
          std::max<std::uint64_t>(1, static_cast<std::uint64_t>(config.sampling.rate_hz) / 10)) {}

Sampler::~Sampler() {
  stop();
  delete pending_.exchange(nullptr);
  delete done_.exchange(nullptr);
}

RealtimeOutcome Sampler::start(bool calibrated) {
  calibrated_ = calibrated;
  thread_ = std::thread([this] { run(); });
  started_.wait(false);
  return realtime_;
}

void Sampler::stop() {
  if (!thread_.joinable()) return;
  stopping_.store(true);
  rig_.trigger().stop();
  thread_.join();
}

bool Sampler::post_calibration(std::unique_ptr<CalibrationUpdate>& update) {
  collect_calibration();
  if (in_flight_) return false;
  pending_.store(update.release(), std::memory_order_release);
  in_flight_ = true;
  return true;
}

std::uint64_t Sampler::collect_calibration() {
  if (CalibrationUpdate* done = done_.exchange(nullptr, std::memory_order_acquire)) {
    delete done;
    in_flight_ = false;
  }
  return applied_generation_.load(std::memory_order_acquire);
}

void Sampler::run() {
  // Named, so that top -H and the latency bench tell it from the server.
  prctl(PR_SET_NAME, "omegad-sampler");
  make_current_thread_realtime(config_.realtime, realtime_);
  if (!realtime_.sched_fifo) prctl(PR_SET_TIMERSLACK, kTimerSlackNs);
  started_.store(true);
  started_.notify_all();

  SamplePair pair;
  std::uint64_t pairs = 0;
  take_snapshot(0);
  while (!stopping_.load(std::memory_order_relaxed)) {
    if (CalibrationUpdate* update = pending_.exchange(nullptr, std::memory_order_acquire)) {
      // Validated by the server thread before it was posted, so this cannot refuse.
      pipeline_.set_calibration(update->set);
      calibrated_ = update->calibrated;
      generation_ = update->generation;
      applied_generation_.store(update->generation, std::memory_order_release);
      done_.store(update, std::memory_order_release);
    }
    const AcquireResult result = rig_.acquisition().next(pair);
    if (result == AcquireResult::kStopped) break;
    if (result != AcquireResult::kPair) {
      failed_waits_.fetch_add(1, std::memory_order_relaxed);
      continue;
    }
    const PipelineOutput out = pipeline_.process(pair);
    publish(out, pair);
    progress_.store(++pairs, std::memory_order_relaxed);
    if (pairs % snapshot_every_ == 0) take_snapshot(pair.tick_ns);
  }
  take_snapshot(pair.tick_ns);
}

void Sampler::publish(const PipelineOutput& out, const SamplePair& pair) {
  const PublishedValues v = published_values(out, pair.flags,
                                             {.estimator_kind = to_string(config_.estimator.kind),
                                              .calibrated = calibrated_,
                                              .simulated = rig_.simulated()});
  PublishedSample s;
  s.seq = v.seq;
  s.t_mono_ns = v.t_mono_ns;
  s.omega = v.omega;
  s.sigma = v.sigma;
  s.omega_c = v.omega_c;
  s.omega_t = v.omega_t;
  s.alpha = v.alpha;
  for (std::size_t i = 0; i < 2; ++i) s.gyro[i] = to_array(v.gyro[i]);
  s.flags = v.flags;
  if ((v.flags & kFlagInconsistent) != 0) inconsistencies_.fetch_add(1, std::memory_order_relaxed);
  s.raw_valid = (pair.flags & kPairSensorFault) == 0;
  for (std::size_t i = 0; i < 2; ++i) {
    s.raw_accel[i] = to_array(pair.imu[i].accel_mps2);
    s.raw_gyro[i] = to_array(pair.imu[i].gyro_radps);
    s.temperature_c[i] = pair.imu[i].temperature_c;
    s.read_done_ns[i] = pair.read_done_ns[i];
    s.fsync[i] = pair.fsync_tag[i];
    const RawImu& raw = pair.raw[i];
    s.counts[i] = {raw.accel[0], raw.accel[1], raw.accel[2], raw.temperature,
                   raw.gyro[0],  raw.gyro[1],  raw.gyro[2],  0};
  }
  Truth truth;
  // The estimate describes the motion one filter delay before the instant
  // the pair's samples were taken.
  if (rig_.truth(out.t_ns - truth_delay_ns_, truth)) {
    s.truth_omega = truth.omega;
    s.truth_alpha = truth.alpha;
  }
  if (rig_.truth(out.t_ns + rig_.sample_offset_ns(), truth)) s.truth_sample_omega = truth.omega;
  s.pair_flags = pair.flags;
  s.calibration_generation = static_cast<std::uint32_t>(generation_);

  publisher_.push(s);
  if (wake_fd_ >= 0) {
    const std::uint64_t one = 1;
    // EFD_NONBLOCK: never waits; it could fail only at a count of 2^64 - 2.
    [[maybe_unused]] const ssize_t n = ::write(wake_fd_, &one, sizeof one);
  }
  if (!v.held) valid_pairs_.fetch_add(1, std::memory_order_release);
}

void Sampler::take_snapshot(MonoNs now) noexcept {
  SamplerSnapshot snap;
  snap.taken_ns = now;
  for (std::size_t i = 0; i < 2; ++i) {
    const Mpu9150& sensor = rig_.sensor(i);
    SensorSnapshot& out = snap.sensors[i];
    out.counters = sensor.counters();
    out.state = static_cast<std::uint64_t>(sensor.state());
    out.healthy = sensor.healthy() ? 1 : 0;
    const std::string_view error = sensor.last_error();
    const std::size_t n = std::min(error.size(), out.last_error.size() - 1);
    std::memcpy(out.last_error.data(), error.data(), n);
    out.last_error[n] = '\0';
  }
  if (const FifoAcquisition* fifo = rig_.fifo()) {
    snap.fifo = true;
    snap.alignment = fifo->alignment();
    snap.reader = fifo->reader_counters();
  }
  snapshot_.store(snap);
}

}  // namespace omega::service
