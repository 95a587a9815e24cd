# Tests of the daemon and its clients.
#
# omegad_unit_test: configuration, protocol, hand-off and server in-process.
omega_add_gtest(omegad_unit_test
  SOURCES config_test.cpp protocol_test.cpp seqlock_test.cpp server_test.cpp
  LIBS omega_service)
