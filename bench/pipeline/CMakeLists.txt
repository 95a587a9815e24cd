# Cost per pair of the core and of the wire format (Google Benchmark), and
# the instruction count of the pipeline under callgrind (docs/performance.md).
add_executable(omega_pipeline_bench pipeline_bench.cpp)
target_link_libraries(omega_pipeline_bench PRIVATE omega_core omega_service benchmark::benchmark omega_warnings)

add_executable(omega_pipeline_count pipeline_count.cpp)
target_link_libraries(omega_pipeline_count PRIVATE omega_core omega_warnings)
