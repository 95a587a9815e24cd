#include "omega/fifo_pairing.hpp"

#include <algorithm>
#include <cmath>

namespace omega {

FifoPairing::FifoPairing(const AlignmentConfig& config) : aligner_(config) {}

void FifoPairing::add_strobe(MonoNs low_ns, MonoNs high_ns) noexcept {
  if (observer_ != nullptr) observer_->strobe(low_ns, high_ns);
  aligner_.add_strobe(low_ns, high_ns);
}

void FifoPairing::add_batch(const FifoBatch& batch) noexcept {
  if (observer_ != nullptr) observer_->batch(batch);
  aligner_.add_batch(batch);
}

void FifoPairing::read_done(const std::array<MonoNs, 2>& drained_ns) noexcept {
  if (observer_ != nullptr) observer_->read_done(drained_ns);
  drained_ns_ = drained_ns;
  read_ended_ = true;
}

bool FifoPairing::next(SamplePair& out, PairingNote& note) noexcept {
  AlignedPair aligned;
  if (!read_ended_ || !aligner_.next_pair(aligned)) {
    read_ended_ = false;
    return false;
  }
  note = PairingNote{};
  out = SamplePair{};
  out.seq = next_seq_++;
  out.tick_ns = aligned.t_ns;
  out.read_done_ns = drained_ns_;
  out.fsync_tag = aligned.fsync_tag;
  out.raw = aligned.raw;
  out.imu = aligned.imu;
  std::uint32_t flags = aligned.timing_established ? kPairHardwareSync : kPairTimingUnsettled;
  if (out.seq > 0) {
    // Within a stream the indices count the samples; across a restart only
    // the times can tell how many were lost.
    std::int64_t lost = aligned.index - previous_index_ - 1;
    if (aligned.stream_start) {
      const double steps = static_cast<double>(aligned.t_ns - previous_pair_ns_) /
                           aligner_.config().nominal_period_ns;
      lost = std::max<std::int64_t>(1, std::llround(steps) - 1);
    }
    if (lost > 0) {
      flags |= kPairAfterMissedTick;
      note.lost = static_cast<std::uint64_t>(lost);
    }
  }
  previous_pair_ns_ = aligned.t_ns;
  previous_index_ = aligned.index;
  if (aligned.partner_missing || aligned.stale) {
    // No sensor 2 value near this instant, or a frozen output: not data.
    flags |= kPairSensorFault;
  }
  if (aligned.stream_start && out.seq > 0) flags |= kPairSensorRecovered;
  out.flags = flags;
  return true;
}

}  // namespace omega
