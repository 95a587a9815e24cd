# Recordings: format round trip, truncation, replay against the pipeline, the
# Table 1 metrics, and a recording of the live simulated daemon.
omega_add_gtest(recording_test
  SOURCES format_test.cpp replay_test.cpp metrics_test.cpp smooth_test.cpp streams_test.cpp
  LIBS omega_recording omega_core)

# omegactl record against the real daemon: the test knows where the build put them.
omega_add_gtest(recording_e2e_test
  SOURCES record_e2e_test.cpp daemon_record_e2e_test.cpp
  LIBS omega_recording omega_core tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json fmt::fmt
  LABELS e2e)
target_compile_definitions(recording_e2e_test PRIVATE OMEGAD_BINARY="$<TARGET_FILE:omegad>"
                                                      OMEGACTL_BINARY="$<TARGET_FILE:omegactl>")
add_dependencies(recording_e2e_test omegad omegactl)
