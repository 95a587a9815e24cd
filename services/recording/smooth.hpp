// The fixed-interval smoother of `omegactl replay --smooth`: a two-filter
// smoother built from the pipeline itself. The forward filter is the live
// (causal) fused estimate. The backward filter is the same Pipeline run on
// the recording in reverse: under t -> -t a body's accelerometer readings
// stay what they are (centripetal -w^2 r and tangential alpha x r are both
// even) while its rate changes sign, so the reversed pairs, gyros negated,
// are those of a real motion with rate -omega(-t), and the pipeline's fused
// estimate of it, negated, is a second estimate of omega that has seen only
// the future. The two are combined by inverse-variance weighting.
//
// Time: the Bessel low-pass delays the forward estimates by its group delay
// tau and, run backwards, advances the backward ones by tau; the backward
// series is read 2 tau earlier (interpolated) so both describe the instant
// the causal estimate describes, and the smoothed value is compared with
// the same reference.
//
// The backward pass starts on whatever the body does at the end of the
// recording, often a full swing, and the fused estimator started on a moving
// body can settle on a wrong rate (it is built to start at rest). Where the
// two disagree by more than 4 combined sigmas the causal estimate is kept
// alone, so the smoother is never worse than it by more than that gate lets
// through. Both filters see the same calibration residuals,
// so their errors are not independent: the smoothed sigma assumes they are
// and is a lower bound (docs/accuracy.md shows how far off it is).
#pragma once

#include <cstddef>
#include <vector>

#include "omega/pipeline.hpp"

namespace omega::recording {

struct SmoothedSeries {
  std::vector<double> omega;  ///< rad/s; NaN where the causal estimate is missing
  std::vector<double> sigma;
  std::size_t combined = 0;      ///< pairs where the backward estimate was used
  std::size_t inconsistent = 0;  ///< pairs where it was refused (4 sigma apart)
};

/// `pairs` in recorded order; `forward_omega`/`forward_sigma` the causal
/// fused estimate for each (NaN where there is none to trust). Throws
/// std::invalid_argument when the lengths differ.
[[nodiscard]] SmoothedSeries smooth_two_filter(const std::vector<SamplePair>& pairs,
                                               const PipelineConfig& config,
                                               const std::vector<double>& forward_omega,
                                               const std::vector<double>& forward_sigma);

}  // namespace omega::recording
