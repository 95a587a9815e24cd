# Sources of this module are added to omega_drivers with target_sources().
target_sources(omega_drivers PRIVATE mpu9150_plan.cpp mpu9150.cpp fake_ak8975.cpp fake_mpu9150.cpp)
