# The I2C bus: the Linux i2c-dev backend (libi2c) and the fake bus.
target_sources(omega_i2c PRIVATE i2c_status.cpp linux_i2c_bus.cpp fake_i2c_bus.cpp)
