# libpyctrl C-ABI tests: state in memory, errors, bad input, threads.
add_executable(test_core ${CMAKE_CURRENT_SOURCE_DIR}/test_core.c)
target_link_libraries(test_core PRIVATE pyctrl Threads::Threads)
add_test(NAME core COMMAND test_core)
# The embedded interpreter must find the source-tree package and the fixtures;
# the working directory is a fresh folder so that the test can check nothing is written there.
set(PYCTRL_TEST_PYTHONPATH "${PROJECT_SOURCE_DIR}/python:${PROJECT_SOURCE_DIR}/tests/fixtures")
file(MAKE_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/core-cwd)
set_tests_properties(core PROPERTIES
  ENVIRONMENT "PYTHONPATH=${PYCTRL_TEST_PYTHONPATH}"
  WORKING_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/core-cwd)

# Short soaks (the long ones are bench/run_soak.sh): resident memory must stay
# flat within 1 MiB after warm-up.
foreach(mode one many cycles)
  if(mode STREQUAL "cycles")
    set(calls 10000)
  else()
    set(calls 100000)
  endif()
  add_test(NAME soak_${mode} COMMAND bench_soak ${mode} ${calls} --limit-kib 1024)
  set_tests_properties(soak_${mode} PROPERTIES ENVIRONMENT "PYTHONPATH=${PYCTRL_TEST_PYTHONPATH}")
endforeach()
