# The one reader of TOML values (include/omega/toml_schema.hpp).
target_sources(omega_toml PRIVATE toml_schema.cpp)
