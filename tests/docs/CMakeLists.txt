# The command blocks of README.md and docs/*.md, run against this build
# (run_doc_blocks.py says how a block is marked). Only where the tools run
# here and the benches are built, since the pages run both: the README's
# build, on each release. The sanitizer and cross builds leave it out, as
# docs/testing.md says.
if(NOT CMAKE_CROSSCOMPILING AND OMEGA_BUILD_E2E_TESTS AND OMEGA_BUILD_BENCH)
  omega_add_python_test(docs_run_as_written docs 300 ${CMAKE_CURRENT_SOURCE_DIR}/run_doc_blocks.py
                        ${PROJECT_SOURCE_DIR} ${PROJECT_BINARY_DIR})
endif()
