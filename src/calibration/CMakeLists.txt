# Sources of this module are added to omega_calibration with target_sources().
target_sources(omega_calibration PRIVATE affine_fit.cpp pose_spread.cpp)
