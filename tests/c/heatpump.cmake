# The neighbourhood heat pump (csrc/models/neighborhood/heatpump.c) as a
# filter program for tests/test_heatpump_map.py, which checks its map and
# operating point; the ctest only checks that it answers.
if(TARGET pyctrl_models)
  add_executable(nbh_hp_probe ${CMAKE_CURRENT_SOURCE_DIR}/nbh_hp_probe.c $<TARGET_OBJECTS:pyctrl_models>)
  target_include_directories(nbh_hp_probe PRIVATE ${PROJECT_SOURCE_DIR}/csrc/models/neighborhood
                             ${PROJECT_SOURCE_DIR}/csrc/include)
  target_link_libraries(nbh_hp_probe PRIVATE m)
  add_test(NAME nbh_hp_probe_answers
    COMMAND sh -c "echo 'cop 50 7' | $<TARGET_FILE:nbh_hp_probe>")
  set_tests_properties(nbh_hp_probe_answers PROPERTIES PASS_REGULAR_EXPRESSION "^2\\.5[89]")
endif()
