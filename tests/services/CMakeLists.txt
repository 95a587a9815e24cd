# Tests of the daemon and its clients.
#
# omegad_unit_test: configuration, protocol, what is published, hand-off and
# server in-process.
# omegad_e2e_test, omegad_lifecycle_test: the real binaries on simulated
# sensors in a temporary directory.
omega_add_gtest(omegad_unit_test
  SOURCES config_test.cpp protocol_test.cpp published_test.cpp recorder_test.cpp sampler_test.cpp
          messages_test.cpp seqlock_test.cpp server_test.cpp status_report_test.cpp
  LIBS omega_service omega_test_allocation_counter)

# Tests that run the real binaries: they know where the build put them.
function(omega_add_binary_test name source)
  omega_add_gtest(${name} SOURCES ${source} LABELS e2e
                  LIBS omega_core tomlplusplus::tomlplusplus nlohmann_json::nlohmann_json fmt::fmt)
  target_compile_definitions(${name} PRIVATE OMEGAD_BINARY="$<TARGET_FILE:omegad>"
                                             OMEGACTL_BINARY="$<TARGET_FILE:omegactl>"
                                             OMEGA_RELEASE="${PROJECT_VERSION}")
  add_dependencies(${name} omegad omegactl)
endfunction()

omega_add_binary_test(omegad_e2e_test daemon_e2e_test.cpp)
# GCC 12 at -O1 with the sanitizers calls std::regex's own internals
# maybe-uninitialized, a known false positive of that warning there.
if((OMEGA_SANITIZE OR OMEGA_SANITIZE_THREAD) AND CMAKE_CXX_COMPILER_ID STREQUAL "GNU")
  target_compile_options(omegad_e2e_test PRIVATE -Wno-maybe-uninitialized)
endif()
omega_add_binary_test(omegad_lifecycle_test daemon_lifecycle_test.cpp)
omega_add_binary_test(omegad_faults_test daemon_faults_test.cpp)
omega_add_binary_test(omegad_abuse_test daemon_abuse_test.cpp)

# The Python client, against the real daemon. Without python3 the test is
# still registered, and fails saying why: it must never silently vanish.
if(OMEGA_BUILD_E2E_TESTS)
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    add_test(NAME omegad_python_client
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/python_client_test.py
                     $<TARGET_FILE:omegad> ${PROJECT_SOURCE_DIR})
  else()
    add_test(NAME omegad_python_client
             COMMAND sh -c "echo 'python3 not found: install python3 to test services/clients/python'; exit 1")
  endif()
  set_tests_properties(omegad_python_client PROPERTIES TIMEOUT 120 LABELS e2e RUN_SERIAL TRUE)
endif()
