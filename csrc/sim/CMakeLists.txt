# pyctrl-sim: the CVODE simulation harness (libpyctrl_sim + CLI), see
# csrc/include/pyctrl_sim.h.  Included by the top-level CMakeLists.txt.

# SUNDIALS 6 (Debian libsundials-dev): CVODE with the serial vector and
# the dense matrix/linear solver, nothing else.
find_path(PYCTRL_CVODE_INCLUDE_DIR cvode/cvode.h REQUIRED)
foreach(lib sundials_cvode sundials_nvecserial sundials_sunlinsoldense sundials_sunmatrixdense
            sundials_sunlinsolband sundials_sunmatrixband)
  find_library(PYCTRL_${lib}_LIBRARY ${lib} REQUIRED)
  list(APPEND PYCTRL_SUNDIALS_LIBRARIES ${PYCTRL_${lib}_LIBRARY})
endforeach()

add_subdirectory(${PROJECT_SOURCE_DIR}/csrc/models ${CMAKE_CURRENT_BINARY_DIR}/models)

add_library(pyctrl_sim SHARED
  run.c
  integrator.c
  blocks.c
  state_file.c
  describe.c
  error.c
  controller.c
  native_hysteresis.c
  native_dhw.c ${PROJECT_SOURCE_DIR}/csrc/models/neighborhood/feeder_api.c
  spawn_controller.c
  flatjson.c
  writers.c
  signals.c
  forks.c
  orphan.c
  paths.c
  ranges.c
  $<TARGET_OBJECTS:pyctrl_models>)
target_include_directories(pyctrl_sim
  PUBLIC ${PROJECT_SOURCE_DIR}/csrc/include
  PRIVATE ${CMAKE_CURRENT_SOURCE_DIR} ${PYCTRL_CVODE_INCLUDE_DIR})
target_compile_definitions(pyctrl_sim PRIVATE PYCTRL_SIM_BUILDING)
target_link_libraries(pyctrl_sim PRIVATE pyctrl ${PYCTRL_SUNDIALS_LIBRARIES} Threads::Threads m)

add_executable(pyctrl-sim main.c)
target_link_libraries(pyctrl-sim PRIVATE pyctrl_sim)

install(TARGETS pyctrl_sim pyctrl-sim
  LIBRARY DESTINATION ${PYCTRL_INSTALL_LIBDIR}
  RUNTIME DESTINATION ${PYCTRL_INSTALL_LIBDIR})

# The FMI 2.0 export (needs the models and SUNDIALS found above).
add_subdirectory(${PROJECT_SOURCE_DIR}/csrc/fmi ${CMAKE_CURRENT_BINARY_DIR}/fmi)
