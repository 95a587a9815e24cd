# Tests of this module: omega_add_gtest(...)
omega_add_gtest(test_calibration
  SOURCES affine_fit_test.cpp article_in_plane_test.cpp relative_test.cpp calibration_record_test.cpp
  LIBS omega_calibration)
