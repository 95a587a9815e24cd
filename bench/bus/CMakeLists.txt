# I2C bus budget: bus time per sample pair on the timed fake bus.
add_executable(omega_bus_bench bus_budget.cpp)
target_link_libraries(omega_bus_bench PRIVATE omega_mpu9150 omega_warnings CLI11::CLI11)
