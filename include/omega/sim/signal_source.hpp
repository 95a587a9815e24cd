// One simulated sensor as a fake chip sees it: truth plus that chip's errors,
// in the chip's own axes, before quantisation.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "omega/imu_source.hpp"
#include "omega/sim/imu_errors.hpp"
#include "omega/sim/motion.hpp"
#include "omega/sim/rig.hpp"

namespace omega::sim {

/// Sim time in seconds of a CLOCK_MONOTONIC instant, given the instant t0_ns
/// that is sim time 0. Computed from the integer difference, so it is exact
/// to the nanosecond however large t is.
[[nodiscard]] inline double sim_seconds(MonoNs t, MonoNs t0_ns) noexcept {
  return static_cast<double>(t - t0_ns) * 1e-9;
}

struct SourceNoise {
  std::uint64_t seed = 1;  ///< rig seed; each sensor derives its own stream from it
  /// Noise bandwidths (see imu_errors.hpp). A fake chip that models its
  /// low-pass itself wants the Nyquist band of the instants it samples at
  /// (500 Hz for the 1 kHz accelerometer output); one that does not, the
  /// equivalent noise bandwidth of its configured DLPF.
  double accel_bandwidth_hz = 500.0;
  double gyro_bandwidth_hz = 500.0;
};

/// The seed of sensor `sensor`'s noise stream in a rig seeded with `seed`;
/// the pair generator uses the same, so both produce identical samples.
[[nodiscard]] std::uint64_t sensor_noise_seed(std::uint64_t seed, std::size_t sensor) noexcept;

class SimulatedImuSource final : public ImuSignalSource {
 public:
  /// sensor is 0 or 1. t0_ns is the CLOCK_MONOTONIC instant of sim time 0
  /// (the pendulum's release). Throws std::invalid_argument for a null motion,
  /// a bad rig or sensor index, or a bad noise bandwidth.
  SimulatedImuSource(std::shared_ptr<const MotionProfile> motion, const Rig& rig,
                     std::size_t sensor, const ImuErrors& errors, const SourceNoise& noise,
                     MonoNs t0_ns);

  /// Deterministic in t: the same t gives the same sample whatever was asked
  /// before (the noise is keyed by t - t0_ns). Never throws, because a fake
  /// chip samples from noexcept code: outside the profile's span (a pendulum
  /// released once, past its duration_s; a tumble before 0 or past its end)
  /// the body is held at the span's nearest end; should a profile still
  /// throw, the previous sample is repeated. Either way the sample is counted
  /// in out_of_span_samples() so the caller can report it.
  ImuSample sample(MonoNs t) noexcept override;

  /// Samples the profile could not give as asked, since construction.
  [[nodiscard]] std::uint64_t out_of_span_samples() const noexcept { return out_of_span_; }
  [[nodiscard]] double sim_time(MonoNs t) const noexcept { return sim_seconds(t, t0_ns_); }
  /// The truth at t (throws std::out_of_range outside the profile's span).
  [[nodiscard]] RigTruth truth(MonoNs t) const;
  [[nodiscard]] MonoNs t0_ns() const noexcept { return t0_ns_; }
  [[nodiscard]] const ImuErrorModel& model() const noexcept { return model_; }

 private:
  std::shared_ptr<const MotionProfile> motion_;
  Rig rig_;
  std::size_t sensor_;
  ImuErrorModel model_;
  MonoNs t0_ns_;
  std::uint64_t out_of_span_ = 0;
  ImuSample last_;
};

/// Both sensors of a rig, sharing one motion and one rig seed.
[[nodiscard]] std::array<std::unique_ptr<SimulatedImuSource>, 2> make_sources(
    const std::shared_ptr<const MotionProfile>& motion, const Rig& rig,
    const std::array<ImuErrors, 2>& errors, const SourceNoise& noise, MonoNs t0_ns);

}  // namespace omega::sim
