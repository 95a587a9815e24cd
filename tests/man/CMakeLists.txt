# The man pages (packaging/man) against what the tools and the documentation
# say: every option of omegad's and omegactl's --help, every omegactl command,
# every key of docs/configuration.md. It runs the built omegad and omegactl
# (--help and --version only), so not in a cross build, whose binaries run
# here only under QEMU. Without python3 the test is still registered, and
# fails saying why: it must never silently vanish.
if(NOT CMAKE_CROSSCOMPILING AND TARGET omegad AND TARGET omegactl)
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    add_test(NAME man_pages_match_the_tools
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/check_man_pages.py
                     $<TARGET_FILE:omegad> $<TARGET_FILE:omegactl>
                     ${PROJECT_SOURCE_DIR}/packaging/man ${PROJECT_SOURCE_DIR}/docs/configuration.md)
  else()
    add_test(NAME man_pages_match_the_tools
             COMMAND sh -c "echo 'python3 not found: install python3 to check the man pages'; exit 1")
  endif()
  set_tests_properties(man_pages_match_the_tools PROPERTIES TIMEOUT 120 LABELS man)
endif()
