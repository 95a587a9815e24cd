# Recordings: format round trip, truncation, replay against the pipeline, the
# Table 1 metrics, and a recording of the live simulated daemon.
omega_add_gtest(recording_test
  SOURCES format_test.cpp replay_test.cpp metrics_test.cpp
  LIBS omega_recording omega_core)
