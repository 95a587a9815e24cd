# Tests of this module: omega_add_gtest(...)
omega_add_gtest(test_filter SOURCES bessel_test.cpp LIBS omega_filter nlohmann_json::nlohmann_json omega_test_allocation_counter)
