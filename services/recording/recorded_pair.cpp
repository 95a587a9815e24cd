#include "recording/recorded_pair.hpp"

#include <limits>
#include <stdexcept>

#include "omega/units.hpp"

namespace omega::recording {

RawImu raw_imu_of(std::span<const std::int16_t> counts) {
  if (counts.size() < 7) {
    throw std::invalid_argument("a chip's counts are accel xyz, temperature, gyro xyz: 7 values");
  }
  RawImu raw;
  raw.accel = {counts[0], counts[1], counts[2]};
  raw.temperature = counts[3];
  raw.gyro = {counts[4], counts[5], counts[6]};
  return raw;
}

void set_chip_reading(SamplePair& pair, std::size_t chip, const ChipReading& reading,
                      const RecordingHeader& header) {
  pair.raw.at(chip) = reading.counts;
  pair.fsync_tag.at(chip) = reading.fsync_tag;
  pair.read_done_ns.at(chip) = reading.read_done_ns;
  ImuSample& imu = pair.imu.at(chip);
  imu.accel_mps2 = reading.accel_mps2;
  imu.gyro_radps = reading.gyro_radps;
  imu.temperature_c = reading.temperature_c;
  const ImuSample from_counts = to_si(reading.counts, header.accel_range, header.gyro_range);
  imu.accel_saturated = from_counts.accel_saturated;
  imu.gyro_saturated = from_counts.gyro_saturated;
}

void set_reference(RecordedPair& row, const RecordingHeader& header, bool chips_read,
                   double truth_omega) {
  row.ref_omega = std::numeric_limits<double>::quiet_NaN();
  switch (header.reference) {
    case ReferenceSource::kNone: break;
    case ReferenceSource::kTruth: row.ref_omega = truth_omega; break;
    case ReferenceSource::kGyro1:
      if (chips_read) row.ref_omega = row.pair.imu[0].gyro_radps.dot(header.sign_axis);
      break;
  }
}

}  // namespace omega::recording
