# Kinematics and the three estimators (pure core).
target_sources(omega_estimators PRIVATE kinematics.cpp article_estimators.cpp fused.cpp
                                         fused_config.cpp consistency_monitor.cpp
                                         stillness_detector.cpp)
