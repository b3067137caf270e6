# The neighbourhood plant (csrc/models/neighborhood): the feeder's table
# and its exported function in C, and pyctrl-sim's answers for the model
# that need no scenario (its description, and the message when the
# scenario is missing).  The runs with a scenario are in
# tests/test_neighborhood_plant.py, which writes its own.
if(TARGET pyctrl_sim)
  add_executable(test_nbh_feeder ${CMAKE_CURRENT_SOURCE_DIR}/test_nbh_feeder.c
                 ${PROJECT_SOURCE_DIR}/csrc/models/neighborhood/feeder.c)
  target_include_directories(test_nbh_feeder PRIVATE ${PROJECT_SOURCE_DIR}/csrc/models/neighborhood
                             ${PROJECT_SOURCE_DIR}/csrc/include)
  target_link_libraries(test_nbh_feeder PRIVATE pyctrl_sim m)
  add_test(NAME nbh_feeder COMMAND test_nbh_feeder)

  add_test(NAME nbh_describe COMMAND pyctrl-sim neighborhood --describe)
  set_tests_properties(nbh_describe PROPERTIES
    PASS_REGULAR_EXPRESSION "\"measurements\": \\[\"time\", \"T_out\", \"T_top\\[1\\]\"")

  set(PYCTRL_NBH_TEST_DIR ${CMAKE_CURRENT_BINARY_DIR}/nbh-cwd)
  file(MAKE_DIRECTORY ${PYCTRL_NBH_TEST_DIR})
  add_test(NAME nbh_no_scenario
    COMMAND pyctrl-sim neighborhood --controller native:dhw_reference --period 60
            --start-time 6566400 --stop-time 6570000 --output ${PYCTRL_NBH_TEST_DIR}/never.csv)
  set_tests_properties(nbh_no_scenario PROPERTIES
    PASS_REGULAR_EXPRESSION "scenario is not set.*pyctrl neighborhood scenario")
endif()
