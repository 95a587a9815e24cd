# The per-pair pipeline: SI -> calibration -> Bessel -> estimators.
target_sources(omega_pipeline PRIVATE pipeline.cpp)
target_sources(omega_pipeline PRIVATE metrics.cpp)
target_sources(omega_pipeline PRIVATE noise_meter.cpp)
