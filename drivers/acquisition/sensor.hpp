// What acquisition needs from one IMU: a sample read, and a bounded slice of
// health work per cycle. The MPU-9150 driver implements it; tests may too.
#pragma once

#include <cstdint>

#include "omega/types.hpp"

namespace omega {

struct SensorRead {
  RawImu raw;
  ImuSample si;
  std::uint8_t fsync_tag = 0;  ///< the latched FSYNC bit, where EXT_SYNC_SET put it
  MonoNs done_ns = 0;          ///< when the block read completed
  /// FIFO frames only: this frame and the ones before it repeat bit for bit
  /// (Mpu9150Config::repeats_before_stale): a frozen output, not data.
  bool stale = false;
};

enum class SensorReadStatus : std::uint8_t {
  kOk,
  kFailed,     ///< the transfer failed; counted by the sensor
  kNotReady,   ///< the sensor is being reset or reconfigured; no data this cycle
  kRecovered,  ///< read OK, first one after a reset/reconfigure
  /// The transfer worked but brought the sample already read (no new sample
  /// since: a stuck chip, or reads faster than it samples). Not data for this
  /// cycle: used as new, a repeated sample would be silently wrong.
  kStale,
};

class Sensor {
 public:
  virtual ~Sensor() = default;
  /// One block read of accel, temperature and gyro. Never throws, never blocks
  /// longer than the bus transfer.
  virtual SensorReadStatus read(SensorRead& out) noexcept = 0;
  /// Called once per cycle after the reads: checks one configuration register,
  /// or advances a recovery (reset, reconfigure) by one bounded step.
  virtual void service() noexcept = 0;
  [[nodiscard]] virtual bool healthy() const noexcept = 0;
};

}  // namespace omega
