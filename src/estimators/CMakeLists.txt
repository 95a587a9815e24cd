# Sources of this module are added to omega_core with target_sources().
