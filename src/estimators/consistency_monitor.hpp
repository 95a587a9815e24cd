// The fused estimator's consistency monitor: the normalised innovations
// (NIS) of its centripetal updates, summed over a sliding window, follow a
// chi-square law with that many degrees of freedom while the filter's model
// holds (the updates are spaced one noise-correlation span apart, so nearly
// independent). A sum beyond its 1e-9 upper quantile says the filter and the
// measurements disagree beyond chance: a wrong branch, a knock, a calibration
// that no longer fits. Until a whole window has been seen consistent, the
// filter has not proven itself. Pure: no I/O, no allocation.
#pragma once

#include <array>
#include <cstddef>

namespace omega {

class ConsistencyMonitor {
 public:
  /// The longest window, in updates.
  static constexpr int kMaxWindow = 256;

  /// window_updates: the window in updates, clamped to 8..kMaxWindow.
  explicit ConsistencyMonitor(int window_updates);

  /// One update's NIS. True when the window's sum is beyond chance.
  bool add(double nis) noexcept;
  /// A whole window has been seen, and it was consistent.
  [[nodiscard]] bool proven() const noexcept { return proven_; }
  /// Forgets every update (a new filter).
  void reset() noexcept;
  [[nodiscard]] int window() const noexcept { return window_; }
  /// The chi-square sum above which add() reports inconsistency.
  [[nodiscard]] double threshold() const noexcept { return threshold_; }

 private:
  int window_;
  double threshold_;
  std::array<double, kMaxWindow> ring_{};
  double sum_ = 0.0;
  int next_ = 0;
  int seen_ = 0;
  bool proven_ = false;
};

}  // namespace omega
