# Sources of this module are added to omega_filter with target_sources().
target_sources(omega_filter PRIVATE bessel_design.cpp bessel_filter.cpp)
