omega_add_gtest(test_sim
  SOURCES pendulum_test.cpp motion_test.cpp rig_test.cpp imu_errors_test.cpp pair_generator_test.cpp
          poses_test.cpp
  LIBS omega_sim)
# The calibration routines recovering errors injected with the simulator.
omega_add_gtest(test_sim_calibration
  SOURCES calibration_recovery_test.cpp
  LIBS omega_sim omega_calibration)
