# Tests of this module: omega_add_gtest(...)
omega_add_gtest(test_timing SOURCES clock_fit_test.cpp fifo_alignment_test.cpp LIBS omega_timing)
