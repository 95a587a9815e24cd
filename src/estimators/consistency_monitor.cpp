#include "consistency_monitor.hpp"

#include <algorithm>
#include <cmath>

namespace omega {
namespace {

/// The normal quantile of the monitor's false-alarm odds per update, 1e-9:
/// at ~25 updates/s, once in about a year and a half of running.
constexpr double kInconsistentZ = 6.0;
/// A single update can be far off (a knock); it counts at most this much, so
/// one outlier cannot fire the monitor alone.
constexpr double kNisClip = 25.0;

/// The chi-square quantile for `dof` degrees of freedom at the upper tail of
/// kInconsistentZ (Wilson-Hilferty; within a few % here).
double chi_square_quantile(int dof) {
  const double k = dof;
  const double c = 2.0 / (9.0 * k);
  const double q = 1.0 - c + kInconsistentZ * std::sqrt(c);
  return k * q * q * q;
}

}  // namespace

ConsistencyMonitor::ConsistencyMonitor(int window_updates)
    : window_(std::clamp(window_updates, 8, kMaxWindow)),
      threshold_(chi_square_quantile(window_)) {}

void ConsistencyMonitor::reset() noexcept {
  ring_.fill(0.0);
  sum_ = 0.0;
  next_ = 0;
  seen_ = 0;
  proven_ = false;
}

bool ConsistencyMonitor::add(double nis) noexcept {
  const double clipped = std::min(nis, kNisClip);
  const auto at = static_cast<std::size_t>(next_);
  sum_ += clipped - ring_[at];
  ring_[at] = clipped;
  next_ = (next_ + 1) % window_;
  seen_ = std::min(seen_ + 1, window_);
  if (seen_ < window_) return false;
  if (sum_ > threshold_) return true;
  proven_ = true;
  return false;
}

}  // namespace omega
