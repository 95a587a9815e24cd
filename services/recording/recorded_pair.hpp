// One recorded pair, built the same way wherever a pair is taken from the
// live daemon: by omegad's recorder from its published samples, and by
// omegactl record from OMEGA messages with "raw". A replay must see exactly
// the pair the live pipeline saw, so the SI values are the daemon's own and
// only the saturation marks are derived from the counts.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>

#include "omega/types.hpp"
#include "recording/format.hpp"

namespace omega::recording {

/// One chip's reading as the daemon's pipeline was given it.
struct ChipReading {
  RawImu counts;
  Vec3 accel_mps2 = Vec3::Zero();  ///< the chip's own axes
  Vec3 gyro_radps = Vec3::Zero();  ///< the chip's own axes
  double temperature_c = 0.0;
  std::uint8_t fsync_tag = 0;
  MonoNs read_done_ns = 0;
};

/// Counts in the order the sample and the protocol carry them: accel x, y,
/// z, temperature, gyro x, y, z. `counts` holds at least seven.
[[nodiscard]] RawImu raw_imu_of(std::span<const std::int16_t> counts);

/// Sets chip `chip` (0 or 1) of `pair` from `reading`; saturation is marked
/// from the counts at the header's ranges, as to_si() marks it.
void set_chip_reading(SamplePair& pair, std::size_t chip, const ChipReading& reading,
                      const RecordingHeader& header);

/// The row's ref_omega as the header's reference source defines it (NaN
/// for none, or for gyro1 when the chips were not read). `truth_omega` is
/// the simulator's rate, used only by the truth reference.
void set_reference(RecordedPair& row, const RecordingHeader& header, bool chips_read,
                   double truth_omega);

}  // namespace omega::recording
