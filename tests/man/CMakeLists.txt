# The man pages (packaging/man) against what the tools and the documentation
# say: every option of omegad's and omegactl's --help, every omegactl command,
# every key of docs/configuration.md. It runs the built omegad and omegactl
# (--help and --version only), so not in a cross build, whose binaries run
# here only under QEMU.
if(NOT CMAKE_CROSSCOMPILING AND TARGET omegad AND TARGET omegactl)
  omega_add_python_test(man_pages_match_the_tools man 120
                        ${CMAKE_CURRENT_SOURCE_DIR}/check_man_pages.py
                        $<TARGET_FILE:omegad> $<TARGET_FILE:omegactl>
                        ${PROJECT_SOURCE_DIR}/packaging/man ${PROJECT_SOURCE_DIR}/docs/configuration.md)
endif()
