# libFuzzer targets for every parser of outside input: a client's request
# line, a message as a client reads it, the configuration file, a
# calibration record and a recording.
# packaging/scripts/run-fuzz.sh builds them with clang and runs each for a
# bounded time on its seed corpus (corpus/<name>/) and its regressions
# (regressions/<name>/: inputs that once crashed, kept so they never again).
function(omega_add_fuzzer name source)
  add_executable(${name} ${source})
  target_link_libraries(${name} PRIVATE ${ARGN} omega_warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
endfunction()

omega_add_fuzzer(fuzz_request fuzz_request.cpp omega_service)
omega_add_fuzzer(fuzz_message fuzz_message.cpp omega_protocol)
omega_add_fuzzer(fuzz_config fuzz_config.cpp omega_service)
omega_add_fuzzer(fuzz_calibration fuzz_calibration.cpp omega_core)
omega_add_fuzzer(fuzz_recording fuzz_recording.cpp omega_recording)
