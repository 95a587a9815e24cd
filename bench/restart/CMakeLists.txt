# The restart benchmark: the pipeline started on a body already moving.
add_executable(omega_restart_bench restart_bench.cpp)
target_link_libraries(omega_restart_bench PRIVATE omega_core omega_warnings)
