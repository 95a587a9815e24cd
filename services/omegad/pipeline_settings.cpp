#include "omegad/pipeline_settings.hpp"

#include "omegad/sensor_rig.hpp"

namespace omega::service {

PipelineConfig daemon_pipeline_config(const Config& config, const CalibrationSet& calibration) {
  PipelineConfig pipeline;
  pipeline.sample_rate_hz = config.sampling.rate_hz;
  pipeline.filter_order = config.filter.order;
  pipeline.filter_cutoff_hz = config.filter.cutoff_hz;
  pipeline.baseline_m = config.estimator.baseline_m;
  pipeline.sign_axis = config.estimator.sign_axis;
  pipeline.calibration = calibration;
  pipeline.estimators.accel_errors.noise_bandwidth_hz = accel_noise_bandwidth_hz(config.sensors);
  set_residuals(pipeline.estimators.accel_errors, config.estimator.residuals);
  pipeline.estimators.fused.sign_from_gyro = config.estimator.sign_from_gyro;
  pipeline.estimators.fused.gyro_bias_bound_radps =
      config.estimator.gyro_bias_bound_dps * kDegToRad;
  return pipeline;
}

}  // namespace omega::service
