# pyctrl-sim tests: libpyctrl_sim's C API (test_sim_run) and the CLI on the
# room with native:hysteresis for a week at 900 s, its CSV checked by
# test_sim_run --check-csv.  Exit statuses and the Python-side cases are in
# tests/test_sim_cli.py.
if(TARGET pyctrl_sim)
  set(PYCTRL_SIM_TEST_DIR ${CMAKE_CURRENT_BINARY_DIR}/sim-cwd)
  file(MAKE_DIRECTORY ${PYCTRL_SIM_TEST_DIR})
  set(PYCTRL_SIM_TEST_ENV "PYTHONPATH=${PROJECT_SOURCE_DIR}/python:${PROJECT_SOURCE_DIR}/tests/fixtures")

  add_executable(test_sim_run ${CMAKE_CURRENT_SOURCE_DIR}/test_sim_run.c)
  target_link_libraries(test_sim_run PRIVATE pyctrl_sim m)
  add_test(NAME sim_api COMMAND test_sim_run)
  set_tests_properties(sim_api PROPERTIES
    ENVIRONMENT "${PYCTRL_SIM_TEST_ENV}"
    WORKING_DIRECTORY ${PYCTRL_SIM_TEST_DIR})

  add_test(NAME sim_cli_room_week
    COMMAND pyctrl-sim room --controller native:hysteresis --period 900 --stop-time 604800
            --output ${PYCTRL_SIM_TEST_DIR}/cli_room_week.csv)
  add_test(NAME sim_cli_room_week_check
    COMMAND test_sim_run --check-csv ${PYCTRL_SIM_TEST_DIR}/cli_room_week.csv 673)
  set_tests_properties(sim_cli_room_week PROPERTIES FIXTURES_SETUP sim_cli_room_week_csv)
  set_tests_properties(sim_cli_room_week_check PROPERTIES FIXTURES_REQUIRED sim_cli_room_week_csv)

  # Bad input is refused with a message naming the argument (status 2 is
  # checked by pytest; here the message).
  add_test(NAME sim_cli_bad_period
    COMMAND pyctrl-sim room --controller native:hysteresis --period -1 --stop-time 10
            --output ${PYCTRL_SIM_TEST_DIR}/never.csv)
  set_tests_properties(sim_cli_bad_period PROPERTIES
    WILL_FAIL TRUE)
  add_test(NAME sim_cli_bad_period_message
    COMMAND pyctrl-sim room --controller native:hysteresis --period -1 --stop-time 10
            --output ${PYCTRL_SIM_TEST_DIR}/never.csv)
  set_tests_properties(sim_cli_bad_period_message PROPERTIES
    PASS_REGULAR_EXPRESSION "--period must be > 0, got -1")
endif()
