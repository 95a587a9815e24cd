# Bench programs: accuracy, bus budget, performance. Not unit tests.
add_subdirectory(accuracy)
add_subdirectory(restart)
add_subdirectory(bus)
add_subdirectory(pipeline)
add_subdirectory(latency)
