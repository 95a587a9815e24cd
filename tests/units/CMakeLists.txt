omega_add_gtest(test_units SOURCES units_test.cpp LIBS omega_units)
omega_add_gtest(test_clock SOURCES clock_test.cpp LIBS omega_clock)
