# Faulty Python controllers in a C host (tests/c/test_faulty.c; the Python-host
# and pyctrl-sim sides are tests/test_faulty.py).
add_executable(test_faulty ${CMAKE_CURRENT_LIST_DIR}/test_faulty.c)
target_link_libraries(test_faulty PRIVATE pyctrl Threads::Threads)
add_test(NAME faulty COMMAND test_faulty)
set_tests_properties(faulty PROPERTIES
  ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/python:${PROJECT_SOURCE_DIR}/tests/fixtures"
  TIMEOUT 120)
