# tests/c/modelica.cmake - ctest for the C wrappers that PyCtrl's Modelica
# external functions call (modelica/PyCtrl/Resources/Include/pyctrl_modelica.h),
# built against a stub ModelicaUtilities.h that longjmps like OpenModelica.
add_executable(test_modelica_wrapper ${CMAKE_CURRENT_LIST_DIR}/test_modelica_wrapper.c)
# The stub directory comes first so that it, not a tool's header, is found.
target_include_directories(test_modelica_wrapper PRIVATE
  ${CMAKE_CURRENT_LIST_DIR}/modelica_stub
  ${PROJECT_SOURCE_DIR}/csrc/include
  ${PROJECT_SOURCE_DIR}/modelica/PyCtrl/Resources/Include)
target_link_libraries(test_modelica_wrapper PRIVATE pyctrl)
add_test(NAME modelica_wrapper COMMAND test_modelica_wrapper)
# The embedded interpreter must import pyctrl from the source tree.
set_tests_properties(modelica_wrapper PROPERTIES
  ENVIRONMENT "PYTHONPATH=${PROJECT_SOURCE_DIR}/python"
  TIMEOUT 120)
