# Tests of this module: omega_add_gtest(...)
