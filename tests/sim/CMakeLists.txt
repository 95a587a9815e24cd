omega_add_gtest(test_sim
  SOURCES pendulum_test.cpp motion_test.cpp rig_test.cpp imu_errors_test.cpp pair_generator_test.cpp poses_test.cpp
  LIBS omega_sim)
