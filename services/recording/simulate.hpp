// Simulated recordings: the article's pendulum and rig (sim::article_pendulum,
// sim::article_rig) through sim::PairGenerator, written in the recording
// format with the simulator's truth as ref_omega.
#pragma once

#include <cstdint>

#include "omega/sim/pair_generator.hpp"
#include "recording/format.hpp"
#include "recording/writer.hpp"

namespace omega::recording {

struct SimulateOptions {
  double seconds = 10.0;  ///< after the release
  double rate_hz = 1000.0;
  double baseline_m = 0.533;  ///< the article's D1; sensor 1 at 1.77 m from the pivot
  double release_deg = 30.0;
  double damping_per_s = 0.0;
  double hold_s = 1.0;  ///< held at the release angle first, so the estimators start at rest
  std::uint64_t seed = 1;
  bool with_errors = true;  ///< residual calibration errors (5 mg, 0.5 %, 0.3 deg) and noise
  AccelRange accel_range = AccelRange::k2g;
  GyroRange gyro_range = GyroRange::k250dps;
};

/// Throws std::invalid_argument naming the bad option and what is allowed.
[[nodiscard]] sim::PairGenerator make_simulation(const SimulateOptions& options);
/// The header of a simulated recording (reference = truth).
[[nodiscard]] RecordingHeader simulation_header(const SimulateOptions& options,
                                                const sim::PairGenerator& generator);
/// Pairs in the simulation: (hold_s + seconds) * rate_hz.
[[nodiscard]] std::uint64_t simulation_pairs(const SimulateOptions& options);
/// Row seq of the simulation, with its truth about the sign axis.
[[nodiscard]] RecordedPair simulated_row(const sim::PairGenerator& generator, std::uint64_t seq,
                                         const Vec3& sign_axis);

}  // namespace omega::recording
