# omegactl calibrate and omegactl plot.
#
# calibrate_cli_unit_test: the pose-table reader, the verdict, the stillness
# test and the atomic writer, from omegactl's own command library.
# calibrate_cli_test: the real omegactl binary on the article's tables, and
# the guided relative calibration against the real omegad on simulated
# sensors. plot_cli_test: omegactl plot writes a valid SVG and PNG.
omega_add_gtest(calibrate_cli_unit_test SOURCES calibrate_unit_test.cpp LIBS omegactl_commands)

function(omega_add_cli_test name)
  # e2e: they run omegactl (and omegad) as child processes.
  omega_add_gtest(${name} SOURCES ${ARGN} LABELS e2e
                  LIBS omega_core tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json fmt::fmt)
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests/services)
  target_compile_definitions(${name} PRIVATE OMEGAD_BINARY="$<TARGET_FILE:omegad>"
                                             OMEGACTL_BINARY="$<TARGET_FILE:omegactl>")
  add_dependencies(${name} omegad omegactl)
endfunction()

omega_add_cli_test(calibrate_cli_test calibrate_solve_test.cpp calibrate_guided_test.cpp)
omega_add_cli_test(plot_cli_test plot_test.cpp)
