// The recording format (docs/recording.md): a CSV file of synchronised raw
// pairs, after a header of "# key = value" lines that holds everything a
// replay needs to run the same pipeline (rate, ranges, filter, estimator,
// geometry, the calibration's identity and its maps).
//
// Every double is written in the shortest form that reads back to the same
// bits, so a replay sees exactly the pairs the live pipeline saw.
#pragma once

#include <cmath>
#include <cstdint>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <string_view>

#include "omega/affine.hpp"
#include "omega/pipeline.hpp"
#include "omega/types.hpp"
#include "omega/units.hpp"

namespace omega::recording {

inline constexpr int kFormatVersion = 1;
/// The first line of every recording; the version follows it.
inline constexpr std::string_view kMagic = "# omega-recording ";

/// Thrown with a message that names the file (and line), the problem and the fix.
class RecordingError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Where ref_omega comes from.
enum class ReferenceSource : std::uint8_t {
  kNone,   ///< no ref_omega column
  kTruth,  ///< the simulator's rate about sign_axis at the tick
  kGyro1,  ///< sensor 1's raw gyro about sign_axis (its own axes, uncalibrated)
};

struct RecordingHeader {
  int version = kFormatVersion;
  std::string created_utc;  ///< ISO 8601
  std::string source;       ///< who wrote it: "omegad 0.1.0 (...)", "omegactl simulate ..."
  bool simulated = false;   ///< the pairs come from simulated sensors
  double sample_rate_hz = 1000.0;
  AccelRange accel_range = AccelRange::k2g;
  GyroRange gyro_range = GyroRange::k250dps;
  int filter_order = 4;
  double filter_cutoff_hz = 10.0;
  std::string estimator_kind = "fused";  ///< fused, centripetal or tangential
  Vec3 baseline_m = Vec3::Zero();
  Vec3 sign_axis = Vec3::UnitY();
  double accel_noise_bandwidth_hz = 0.0;  ///< the estimators' noise model; 0: their default
  /// The estimators' error model (AccelErrorModel's residuals, SI, as the
  /// pipeline had them); a recording without these keys was made with the
  /// defaults.
  double accel_bias_sigma_mps2 = AccelErrorModel{}.bias_sigma_mps2;
  double accel_scale_sigma = AccelErrorModel{}.scale_sigma;
  double accel_misalignment_sigma_rad = AccelErrorModel{}.misalignment_sigma_rad;
  double max_gap_s = 0.25;
  bool hold_on_tag_mismatch = true;
  /// The fused estimator's gyro witness (FusedConfig::sign_from_gyro); a
  /// recording without these keys was made without it.
  bool sign_from_gyro = false;
  double gyro_bias_bound_radps = FusedConfig{}.gyro_bias_bound_radps;
  // The calibration in effect when the recording started.
  bool calibration_applied = false;
  std::string calibration_file;
  std::string calibration_method;
  std::string calibration_created_utc;
  std::string calibration_identity;
  std::string calibration_digest;
  CalibrationSet calibration;
  ReferenceSource reference = ReferenceSource::kNone;
  /// Keys this version does not know, kept as read (a later writer's additions).
  std::map<std::string, std::string> extra;
};

/// One row: the pair, and the reference when the recording has one.
struct RecordedPair {
  SamplePair pair;
  double ref_omega = std::numeric_limits<double>::quiet_NaN();  ///< rad/s
};

[[nodiscard]] std::string_view to_string(ReferenceSource source) noexcept;
[[nodiscard]] bool is_estimator_kind(std::string_view kind) noexcept;

/// A sample's sat_i mask (docs/recording.md): 1 an accelerometer count at
/// full scale, 2 a gyro count, 3 both. The stream recording's frames use it too.
[[nodiscard]] int saturation_mask(const ImuSample& sample) noexcept;
/// Sets the sample's saturation marks from `mask`; false when it is not 0..3.
[[nodiscard]] bool set_saturation(ImuSample& sample, int mask) noexcept;

/// The header lines and the column line, each ended by '\n'.
[[nodiscard]] std::string format_header(const RecordingHeader& header);
/// The "# key = value" lines alone, without the first line and the columns
/// (a stream recording's header holds them too).
void append_header_keys(std::string& out, const RecordingHeader& header);
/// One data row, ended by '\n', appended to `out`.
void append_row(std::string& out, const RecordedPair& row, bool with_reference);

/// The settings of the pipeline that made (or will replay) this recording.
/// Throws omega::recording::RecordingError when the header cannot make one.
[[nodiscard]] PipelineConfig pipeline_config(const RecordingHeader& header);
/// The header's pipeline settings (rate, filter, frame, noise and error
/// model, gap and tag rules, calibration) from `config`: the inverse of
/// pipeline_config(), so a replay runs the pipeline the writer ran.
void set_pipeline(RecordingHeader& header, const PipelineConfig& config);

/// Parsing, for the reader (exposed for tests). `line` excludes the newline.
/// Both throw RecordingError naming `where` (e.g. "run.csv:12").
void parse_header_line(std::string_view line, RecordingHeader& header, const std::string& where);
/// Checks the column line against the header; returns whether ref_omega is present.
bool parse_column_line(std::string_view line, const RecordingHeader& header,
                       const std::string& where);
[[nodiscard]] RecordedPair parse_row(std::string_view line, bool with_reference,
                                     const std::string& where);

}  // namespace omega::recording
