# Sources of this module are added to omega_calibration with target_sources().
target_sources(omega_calibration PRIVATE affine_fit.cpp pose_spread.cpp calibration_record.cpp
                                         calibration_record_writer.cpp)
# The record names accelerometer and gyro ranges (omega/units.hpp).
target_link_libraries(omega_calibration PUBLIC omega_units)
