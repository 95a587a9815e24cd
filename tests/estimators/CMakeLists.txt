# Kinematics and the estimators, against the simulator's exact truth.
omega_add_gtest(test_kinematics SOURCES kinematics_test.cpp LIBS omega_estimators omega_sim)
omega_add_gtest(test_estimators SOURCES estimators_test.cpp LIBS omega_estimators omega_sim)
