target_sources(omega_units PRIVATE units.cpp)
