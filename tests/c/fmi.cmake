# FMI 2.0 export: the modelDescription.xml generator on the room (the
# runtime behaviour of FMUs is tested with fmpy in tests/test_fmu.py).
if(TARGET pyctrl-fmu-describe)
  add_test(NAME fmi_describe_room
    COMMAND pyctrl-fmu-describe room 0.1.0 0 604800 900 1e-06 fmi2_cs.c)
  set_tests_properties(fmi_describe_room PROPERTIES
    PASS_REGULAR_EXPRESSION "name=\"T_a\" valueReference=\"14\" causality=\"output\"")
  add_test(NAME fmi_describe_unknown_model COMMAND pyctrl-fmu-describe nosuch 0.1.0 0 1 1 1e-06)
  set_tests_properties(fmi_describe_unknown_model PROPERTIES WILL_FAIL TRUE)
endif()
