# End to end on the simulated sensors: latency, jitter, CPU and memory of
# omegad with N watching clients (docs/performance.md).
add_executable(omega_latency_bench latency_bench.cpp)
target_link_libraries(omega_latency_bench PRIVATE CLI11::CLI11 tomlplusplus::tomlplusplus omega_warnings)
target_compile_definitions(omega_latency_bench PRIVATE OMEGAD_BINARY="$<TARGET_FILE:omegad>"
                                                       OMEGA_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
add_dependencies(omega_latency_bench omegad)
