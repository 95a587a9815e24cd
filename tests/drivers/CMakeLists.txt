# Tests of this module: omega_add_gtest(...)
omega_add_gtest(i2c_bus_test SOURCES i2c_fake_bus_test.cpp i2c_linux_bus_test.cpp LIBS omega_drivers)
omega_add_gtest(mpu9150_test SOURCES mpu9150_bringup_test.cpp mpu9150_health_test.cpp mpu9150_sampling_test.cpp mpu9150_fake_test.cpp LIBS omega_drivers)
