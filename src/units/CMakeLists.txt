target_sources(omega_core PRIVATE units.cpp)
