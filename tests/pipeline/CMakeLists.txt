# The pipeline on simulated pairs: its mechanics, and the fused estimator's accuracy.
omega_add_gtest(test_pipeline SOURCES pipeline_test.cpp LIBS omega_pipeline omega_sim)
omega_add_gtest(test_fused_accuracy SOURCES fused_accuracy_test.cpp LIBS omega_pipeline omega_sim)
omega_add_gtest(test_relative_calibration SOURCES relative_calibration_test.cpp
                LIBS omega_pipeline omega_sim omega_calibration)
omega_add_gtest(test_fused_restart SOURCES fused_restart_test.cpp LIBS omega_pipeline omega_sim)
