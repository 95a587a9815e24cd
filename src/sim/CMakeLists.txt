# The rigid-body simulator: motion profiles, the two-sensor rig, the MPU-9150
# error model, the signal source a fake chip samples, and the pair generator.
target_sources(omega_sim PRIVATE
  noise.cpp
  motion.cpp
  pendulum.cpp
  rig.cpp
  imu_errors.cpp
  signal_source.cpp
  pair_generator.cpp
  poses.cpp)
