# C tests (ctest).  Each area adds its tests in its own tests/c/<area>.cmake,
# so that the files stay small and owned by one module.
file(GLOB PYCTRL_TEST_FRAGMENTS ${CMAKE_CURRENT_SOURCE_DIR}/*.cmake)
foreach(fragment ${PYCTRL_TEST_FRAGMENTS})
  include(${fragment})
endforeach()
