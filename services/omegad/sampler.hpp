// The sampling thread: it owns the rig while it runs, turns every tick into a
// pair, every pair into an estimate, and hands each one to the Publisher. It
// never logs, locks, allocates or waits for anyone once running; everything
// it tells the rest of the daemon goes through atomics and seqlocks:
//  - progress(): pairs processed, for the watchdog;
//  - snapshot(): the drivers' counters, refreshed a few times a second;
//  - a one-slot calibration mailbox in from the server thread.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "omega/pipeline.hpp"
#include "omegad/config.hpp"
#include "omegad/publisher.hpp"
#include "omegad/realtime.hpp"
#include "omegad/sensor_rig.hpp"
#include "omegad/seqlock.hpp"

namespace omega::service {

/// One sensor's health as the sampling thread last saw it.
struct SensorSnapshot {
  Mpu9150Counters counters;
  std::uint64_t state = 0;    ///< Mpu9150State
  std::uint64_t healthy = 0;  ///< 1 when running
  std::array<char, 256> last_error{};
};

struct SamplerSnapshot {
  MonoNs taken_ns = 0;
  std::array<SensorSnapshot, 2> sensors{};
  bool fifo = false;  ///< FIFO mode: the two below are set
  AlignmentStatus alignment;
  FifoReaderCounters reader;
};

/// A calibration for the sampling thread to apply at its next pair.
struct CalibrationUpdate {
  CalibrationSet set;
  bool calibrated = false;  ///< false: the identity (no file)
  std::uint64_t generation = 0;
};

class Sampler {
 public:
  Sampler(const Config& config, SensorRig& rig, const PipelineConfig& pipeline,
          Publisher& publisher);
  ~Sampler();
  Sampler(const Sampler&) = delete;
  Sampler& operator=(const Sampler&) = delete;

  /// Starts the thread, which first applies the real-time settings; returns
  /// once it has, with what could not be done.
  RealtimeOutcome start(bool calibrated);
  /// Stops the trigger and joins the thread.
  void stop();

  [[nodiscard]] std::uint64_t progress() const noexcept {
    return progress_.load(std::memory_order_relaxed);
  }
  /// True once a pair with valid values has been estimated and published.
  [[nodiscard]] bool has_valid_pair() const noexcept {
    return valid_pairs_.load(std::memory_order_acquire) > 0;
  }
  [[nodiscard]] std::uint64_t valid_pairs() const noexcept {
    return valid_pairs_.load(std::memory_order_relaxed);
  }
  /// Times the estimator found its estimate inconsistent with the data and
  /// started acquiring again.
  [[nodiscard]] std::uint64_t inconsistencies() const noexcept {
    return inconsistencies_.load(std::memory_order_relaxed);
  }
  /// Acquisition results other than a pair (timeouts, trigger errors).
  [[nodiscard]] std::uint64_t failed_waits() const noexcept {
    return failed_waits_.load(std::memory_order_relaxed);
  }
  bool snapshot(SamplerSnapshot& out) const noexcept { return snapshot_.load(out); }
  /// The eventfd the sampling thread increments after each pair it publishes,
  /// so the server sends it at once instead of at its next drain (-1: none).
  /// Non-blocking: the write can never wait. Set before start().
  void set_wake_fd(int fd) noexcept { wake_fd_ = fd; }
  [[nodiscard]] double filter_delay_s() const noexcept { return filter_delay_s_; }

  /// Server thread. False while an earlier update is still on its way (try
  /// again later); takes ownership otherwise.
  bool post_calibration(std::unique_ptr<CalibrationUpdate>& update);
  /// Server thread: frees updates the sampling thread has applied; returns
  /// the generation now in effect.
  std::uint64_t collect_calibration();

 private:
  void run();
  void publish(const PipelineOutput& out, const SamplePair& pair);
  void take_snapshot(MonoNs now) noexcept;

  const Config& config_;
  SensorRig& rig_;
  Pipeline pipeline_;
  Publisher& publisher_;
  double filter_delay_s_;
  MonoNs truth_delay_ns_;         ///< tick minus this = the instant the estimate describes
  std::uint64_t snapshot_every_;  ///< pairs between snapshots

  std::thread thread_;
  std::atomic<bool> stopping_{false};
  std::atomic<std::uint64_t> progress_{0};
  std::atomic<std::uint64_t> valid_pairs_{0};
  std::atomic<std::uint64_t> inconsistencies_{0};
  std::atomic<std::uint64_t> failed_waits_{0};
  SeqlockCell<SamplerSnapshot> snapshot_;

  // Calibration hand-off: pending_ server -> sampler, done_ sampler -> server.
  std::atomic<CalibrationUpdate*> pending_{nullptr};
  std::atomic<CalibrationUpdate*> done_{nullptr};
  std::atomic<std::uint64_t> applied_generation_{0};
  bool in_flight_ = false;        ///< server thread only
  bool calibrated_ = false;       ///< sampling thread only
  std::uint64_t generation_ = 0;  ///< sampling thread only: the calibration in effect

  int wake_fd_ = -1;
  RealtimeOutcome realtime_;
  std::atomic<bool> started_{false};
};

}  // namespace omega::service
