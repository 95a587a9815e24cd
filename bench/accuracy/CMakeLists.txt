# The accuracy benchmark: the article's nine runs through simulator and pipeline.
add_executable(omega_accuracy_bench accuracy_bench.cpp)
target_link_libraries(omega_accuracy_bench PRIVATE omega_core omega_warnings)
