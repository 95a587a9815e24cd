# The command blocks of README.md and docs/*.md, run against this build
# (run_doc_blocks.py says how a block is marked). Only where the tools run
# here and the benches are built, since the pages run both: the README's
# build, on each release. The sanitizer and cross builds leave it out, as
# docs/testing.md says. Without python3 the test is still registered, and
# fails saying why.
if(NOT CMAKE_CROSSCOMPILING AND OMEGA_BUILD_E2E_TESTS AND OMEGA_BUILD_BENCH)
  find_package(Python3 COMPONENTS Interpreter)
  if(Python3_Interpreter_FOUND)
    add_test(NAME docs_run_as_written
             COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/run_doc_blocks.py
                     ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
  else()
    add_test(NAME docs_run_as_written
             COMMAND sh -c "echo 'python3 not found: install python3 to run the docs'; exit 1")
  endif()
  set_tests_properties(docs_run_as_written PROPERTIES TIMEOUT 300 LABELS docs)
endif()
