# Sources of this module are added to omega_drivers with target_sources().
target_sources(omega_drivers PRIVATE i2c_status.cpp linux_i2c_bus.cpp fake_i2c_bus.cpp)
