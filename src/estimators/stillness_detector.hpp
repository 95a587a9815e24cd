// The fused estimator's stillness test (src/estimators/fused.cpp): is the
// body at rest, or moving? Rest is a property of the data, not of a filter,
// so one detector serves the start-up decision and the zero-rate updates of
// every filter. Pure: no I/O, no allocation. Private to the estimators.
#pragma once

#include <cstdint>

#include "omega/types.hpp"
#include "rate_ekf.hpp"

namespace omega::fused_detail {

/// What a finished block said.
enum class Verdict : std::uint8_t {
  kNone,    ///< inside a block
  kMoving,  ///< a block ended that was not still
  kStill,   ///< a still block, not yet enough of them
  kRest,    ///< a run of still blocks that agree: at rest
};

/// The noise a block is judged against, as the estimator knows it when the
/// block ends (measured noise scale and the calibration residuals at the
/// current specific force).
struct StillnessNoise {
  double y_sigma = 0.0;              ///< per-sample sigma of the filtered y
  double accel_sigma = 0.0;          ///< per-sample sigma of the filtered a1
  double y_psd = 0.0;                ///< PSD of y: a block mean's noise
  double accel_psd = 0.0;            ///< PSD of a1
  double systematic_variance = 0.0;  ///< calibration residuals of an alpha channel
  double rest_rate = 0.0;            ///< the rate rest cannot be told from
};

/// Block-wise stillness test. A block is still when
///  - every channel of y and of a1 stays within a band of kStillRange
///    per-sample noise sigmas (nothing moves fast inside it),
///  - its mean alpha (y2, y3) is within kStillShift sigmas of zero, the
///    sigma being the calibration residual plus the noise of a block mean
///    (a turning point is not rest: alpha is large there), and
///  - its mean centripetal signal is compatible with rest.
/// The body is at rest once `blocks_for_rest` consecutive blocks are, with
/// block means of y and a1 that agree within kStillShift sigmas of a block
/// mean's noise (a slow rotation about a non-vertical axis turns a1).
class StillnessDetector {
 public:
  /// block_samples: samples per block (at least 2).
  StillnessDetector(int block_samples, int blocks_for_rest, double sample_rate_hz);

  /// Adds one sample (y, its regressor u, sensor 1's a1); true when it
  /// completes a block, which judge() then rules on.
  bool add(const Vec3& y, const Row& u, const Vec3& accel1) noexcept;
  /// The verdict on the block add() completed.
  Verdict judge(const StillnessNoise& noise) noexcept;
  /// Forgets every block (a new acquisition).
  void reset() noexcept;

  /// Means of the first block of the current still run: what the body reads
  /// at rest, for the zero-rate update.
  [[nodiscard]] const Vec3& reference_y() const noexcept { return reference_y_; }
  [[nodiscard]] const Row& reference_u() const noexcept { return reference_u_; }

 private:
  /// Range (max - min) of a still block, in filtered-noise sigmas.
  static constexpr double kStillRange = 6.0;
  /// The largest shift of a block mean from zero (alpha) or from the run's
  /// first block, in sigmas of a block mean.
  static constexpr double kStillShift = 3.0;

  int block_samples_;
  int blocks_for_rest_;
  double sample_rate_hz_;

  int count_ = 0;   ///< samples in the current block
  int blocks_ = 0;  ///< consecutive still blocks that agree
  Vec3 y_min_ = Vec3::Zero(), y_max_ = Vec3::Zero(), y_sum_ = Vec3::Zero();
  Vec3 a_min_ = Vec3::Zero(), a_max_ = Vec3::Zero();
  Row u_sum_ = Row::Zero();
  Vec3 reference_y_ = Vec3::Zero();
  Row reference_u_ = Row::Zero();
};

}  // namespace omega::fused_detail
