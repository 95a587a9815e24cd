# Sources of this module are added to omega_drivers with target_sources().
