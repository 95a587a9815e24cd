// Sample pairs straight from the simulator, for core tests and benches that
// do not run the drivers: what acquisition would deliver from two ideally
// triggered chips (no bus, no chip low-pass), together with the truth.
#pragma once

#include <array>
#include <cstdint>
#include <memory>

#include "omega/sim/imu_errors.hpp"
#include "omega/sim/motion.hpp"
#include "omega/sim/rig.hpp"
#include "omega/types.hpp"
#include "omega/units.hpp"

namespace omega::sim {

struct PairGeneratorConfig {
  double sample_rate_hz = 1000.0;  ///< 1 Hz to 1 MHz; the period is 1e9 / rate rounded to the ns
  MonoNs t0_ns = 0;                ///< tick of seq 0 = sim time 0
  AccelRange accel_range = AccelRange::k2g;   ///< the chip's reset default
  GyroRange gyro_range = GyroRange::k250dps;  ///< the chip's reset default
  std::uint64_t noise_seed = 1;
  double noise_bandwidth_hz = 0.0;  ///< 0: Nyquist, sample_rate_hz / 2
};

struct SimPair {
  SamplePair pair;                    ///< raw counts, SI from those counts, tick, seq, flags
  std::array<ImuSample, 2> analog{};  ///< before quantisation, each sensor's axes
  RigTruth truth;                     ///< at the tick
};

class PairGenerator {
 public:
  /// Throws std::invalid_argument (null motion, bad rig, a rate out of range,
  /// a bad bandwidth).
  PairGenerator(std::shared_ptr<const MotionProfile> motion, const Rig& rig,
                const std::array<ImuErrors, 2>& errors, const PairGeneratorConfig& config);

  /// Pair number seq, at sim time seq * period_ns() (tick t0_ns + seq * period_ns()). Pure: any
  /// order, any number of times, same result. pair.flags = kPairHardwareSync, both FSYNC tags 1,
  /// read_done_ns = tick_ns (there is no bus).
  [[nodiscard]] SimPair at(std::uint64_t seq) const;
  /// at(next seq), starting from 0.
  SimPair next() { return at(next_seq_++); }

  [[nodiscard]] MonoNs period_ns() const noexcept { return period_ns_; }
  [[nodiscard]] MonoNs tick_of(std::uint64_t seq) const noexcept;
  [[nodiscard]] double time_of(std::uint64_t seq) const noexcept;
  [[nodiscard]] const Rig& rig() const noexcept { return rig_; }
  [[nodiscard]] const MotionProfile& motion() const noexcept { return *motion_; }
  [[nodiscard]] const ImuErrorModel& model(std::size_t sensor) const { return models_.at(sensor); }
  [[nodiscard]] const PairGeneratorConfig& config() const noexcept { return config_; }

 private:
  std::shared_ptr<const MotionProfile> motion_;
  Rig rig_;
  PairGeneratorConfig config_;
  MonoNs period_ns_;
  std::array<ImuErrorModel, 2> models_;
  std::uint64_t next_seq_ = 0;
};

}  // namespace omega::sim
