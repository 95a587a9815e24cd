// The pure core's per-pair pipeline: what the daemon, `omegactl replay` and the
// tests all run, on the same pairs, with the same results.
//
// Stages, per pair:
//   1. the pair's SI values (pair.imu[i], made by omega::to_si);
//   2. per-sensor calibration (CalibrationSet: K x + c, into body axes);
//   3. the same Bessel low-pass on both sensors, accelerometer and gyro,
//      started in steady state on the first pair;
//   4. the three estimators (estimators.hpp). They start once the filter has
//      forgotten its start (settle_s(): the steady state is that of one
//      noisy sample, which the filter then takes this long to average away);
//      until then every estimate is NaN with kEstNotConverged and the output
//      carries kPipelineSettling.
// Stages 2 and 3 are both linear and the filter has unit DC gain, so
// filter(K x + c) = K filter(x) + c: the pipeline filters the SI values and
// applies the calibration to the filtered values. The result is the same, and
// a new calibration (set_calibration) takes effect on the next pair without
// restarting the filters or the estimators' history of the signal.
//
// Time: dt comes from tick_ns differences between accepted pairs. Missed ticks
// are filled for the filter by linear interpolation, so the filter keeps its
// time base (and its constant group delay); the estimators see one longer
// step. A gap longer than max_gap_s, or a tick that does not advance, restarts
// the filters and the estimators (kPipelineRestarted).
//
// Invalid pairs (kPairSensorFault, and kPairTagMismatch unless configured
// otherwise, or non-finite values) never reach the filters or estimators:
// the previous estimates are held, with kEstInvalidInput.
//
// Saturation: an accelerometer channel at full scale corrupts the filtered
// signal for as long as the filter remembers it; every estimate is flagged
// kEstSaturatedInput from that pair until the filter has settled again
// (settle_s()), and the fused estimator coasts over that span.
//
// Noise: the accelerometers' white noise is measured on the unfiltered
// readings (noise_meter.hpp), anew from each (re)start; a board noisier than
// the configured density widens the fused estimator's noise
// (EstimatorInput::accel_noise_scale).
//
// Delay: the filter delays every signal by its group delay; the estimates
// describe the motion filter_delay_s() before t_ns.
//
// Deterministic: no clocks, no randomness, no allocation per pair. The same
// pairs in the same order give bit-identical outputs.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>

#include "omega/affine.hpp"
#include "omega/bessel.hpp"
#include "omega/estimate.hpp"
#include "omega/estimators.hpp"
#include "omega/kinematics.hpp"
#include "omega/noise_meter.hpp"
#include "omega/types.hpp"

namespace omega {

struct PipelineConfig {
  double sample_rate_hz = 1000.0;
  int filter_order = 4;
  double filter_cutoff_hz = 10.0;
  Vec3 baseline_m = Vec3::Zero();  ///< p2 - p1, body axes; must be set (>= 1 mm)
  Vec3 sign_axis = Vec3::UnitY();
  CalibrationSet calibration;
  /// Estimator tunings; the defaults fit an MPU-9150 pair calibrated to
  /// about 5 mg bias, 0.5 % scale and 0.3 deg misalignment.
  EstimatorConfig estimators;
  /// Gaps (missed ticks) longer than this restart filters and estimators.
  double max_gap_s = 0.25;
  /// Treat pairs whose FSYNC tags disagree as invalid (held): their two
  /// samples may come from different ticks, and the difference would then
  /// include the motion between them.
  bool hold_on_tag_mismatch = true;
};

enum PipelineFlag : std::uint32_t {
  kPipelineRestarted = 1u << 0,      ///< filters and estimators (re)started on this pair
  kPipelineGap = 1u << 1,            ///< ticks were missed before this pair
  kPipelineHeld = 1u << 2,           ///< pair invalid: outputs are the previous ones
  kPipelineGyroSaturated = 1u << 3,  ///< a gyro channel is (or recently was) at full scale
  kPipelineSettling = 1u << 4,       ///< filters still settling after a (re)start: no estimates
};

struct PipelineOutput {
  std::uint64_t seq = 0;
  MonoNs t_ns = 0;               ///< the pair's tick
  std::uint32_t pair_flags = 0;  ///< the pair's PairFlag bits, passed through
  Estimate fused, centripetal, tangential;
  std::array<Vec3, 2> accel_mps2{};  ///< calibrated + filtered, body axes
  std::array<Vec3, 2> gyro_radps{};  ///< calibrated + filtered, body axes
  std::uint32_t pipeline_flags = 0;  ///< PipelineFlag bits
  double dt_s = 0.0;                 ///< since the previous accepted pair (0 after a restart)
};

class Pipeline {
 public:
  /// Throws std::invalid_argument, saying which setting is wrong and what is
  /// allowed: a bad rate, filter order or cut-off, a missing or too short
  /// baseline, a sign axis along the baseline, a non-finite or singular
  /// calibration, or a bad estimator tuning.
  explicit Pipeline(const PipelineConfig& config);

  PipelineOutput process(const SamplePair& pair) noexcept;
  /// Takes effect on the next pair. A calibration with non-finite entries is
  /// refused: returns false and keeps the current one (validate_calibration()
  /// says why).
  bool set_calibration(const CalibrationSet& calibration) noexcept;
  /// Back to the state after construction: the next pair starts everything.
  void reset() noexcept;
  [[nodiscard]] const PipelineConfig& config() const noexcept { return config_; }

  [[nodiscard]] const BaselineFrame& frame() const noexcept { return context_.frame; }
  /// Group delay of the low-pass: estimates describe the motion this long before t_ns.
  [[nodiscard]] double filter_delay_s() const noexcept { return filter_delay_s_; }
  /// How long the filter remembers an input: the wait before estimating
  /// after a (re)start, and how long saturation keeps flagging estimates.
  [[nodiscard]] double settle_s() const noexcept;
  /// The accelerometers' noise as measured on the unfiltered readings.
  [[nodiscard]] const NoiseMeter& noise_meter() const noexcept { return noise_meter_; }
  /// The fused estimator, for diagnostics (estimated differential errors).
  [[nodiscard]] const FusedEstimator& fused_estimator() const noexcept { return fused_; }

 private:
  void restart_filters(const std::array<ImuSample, 2>& imu);
  void filter_pair(const std::array<ImuSample, 2>& imu);
  PipelineOutput held(const SamplePair& pair) const noexcept;

  PipelineConfig config_;
  BesselCoefficients coefficients_;
  double filter_delay_s_ = 0.0;
  EstimatorContext context_;
  std::array<BesselFilter3, 2> accel_filters_;
  std::array<BesselFilter3, 2> gyro_filters_;
  std::array<Vec3, 2> accel_filtered_{};  ///< SI, sensor axes (before calibration)
  std::array<Vec3, 2> gyro_filtered_{};
  std::array<Vec3, 2> accel_last_input_{};  ///< for interpolating missed ticks
  std::array<Vec3, 2> gyro_last_input_{};
  CentripetalEstimator centripetal_;
  TangentialEstimator tangential_;
  FusedEstimator fused_;
  NoiseMeter noise_meter_;
  bool started_ = false;
  MonoNs last_tick_ns_ = 0;
  int accel_saturation_left_ = 0;  ///< pairs until the filter has forgotten a saturated input
  int gyro_saturation_left_ = 0;
  int settle_pairs_ = 0;
  int settling_left_ = 0;  ///< pairs until the estimators start
  std::optional<PipelineOutput> last_output_;
};

/// Checks a calibration for use: every entry finite. Singular matrices are
/// allowed: the article's in-plane calibration has a zero Y row by design.
/// Returns an empty string when it is usable, else what is wrong and where.
[[nodiscard]] std::string validate_calibration(const CalibrationSet& calibration);

}  // namespace omega
