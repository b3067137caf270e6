# FMI Co-Simulation export (python/pyctrl/fmu): plants (`pyctrl fmu export`,
# FMI 2.0) and Python controllers (`pyctrl fmu export-controller`, FMI 2.0
# and 3.0, ctrl_*.c).
# Included from csrc/sim/CMakeLists.txt, after the model object library and
# the SUNDIALS search.  FMUs are compiled at export time from installed
# sources, so this file only (1) records what CMake found for SUNDIALS and
# which model sources it builds (fmu_build.json, next to libpyctrl_sim),
# (2) installs those sources, and (3) for the tests, compiles the glue with
# the project's warnings as errors, so that a warning cannot hide until an
# export.

# -- 1. fmu_build.json: read by pyctrl.fmu._build (PYCTRL_LIB_DIR or <package>/_lib)
get_filename_component(PYCTRL_FMU_SUNDIALS_LIB_DIR "${PYCTRL_sundials_cvode_LIBRARY}" DIRECTORY)
get_target_property(PYCTRL_FMU_MODEL_SOURCES pyctrl_models SOURCES)
set(PYCTRL_FMU_MODEL_SOURCES_JSON "")
foreach(src ${PYCTRL_FMU_MODEL_SOURCES})
  get_filename_component(src_abs "${src}" ABSOLUTE BASE_DIR "${PROJECT_SOURCE_DIR}/csrc/models")
  file(RELATIVE_PATH src_rel "${PROJECT_SOURCE_DIR}/csrc/models" "${src_abs}")
  if(PYCTRL_FMU_MODEL_SOURCES_JSON)
    string(APPEND PYCTRL_FMU_MODEL_SOURCES_JSON ", ")
  endif()
  string(APPEND PYCTRL_FMU_MODEL_SOURCES_JSON "\"${src_rel}\"")
endforeach()
get_filename_component(PYCTRL_FMU_SIM_BINARY_DIR "${CMAKE_CURRENT_BINARY_DIR}" DIRECTORY)
set(PYCTRL_FMU_BUILD_JSON "${PYCTRL_FMU_SIM_BINARY_DIR}/fmu_build.json")
file(WRITE "${PYCTRL_FMU_BUILD_JSON}"
  "{\"include_dir\": \"${PYCTRL_CVODE_INCLUDE_DIR}\", \"lib_dir\": \"${PYCTRL_FMU_SUNDIALS_LIB_DIR}\", "
  "\"model_sources\": [${PYCTRL_FMU_MODEL_SOURCES_JSON}]}\n")

# -- 2. the sources an export compiles, in the wheel as pyctrl/csrc/
if(SKBUILD)
  set(PYCTRL_INSTALL_CSRC pyctrl/csrc)
else()
  set(PYCTRL_INSTALL_CSRC share/pyctrl/csrc)
endif()
install(FILES "${PYCTRL_FMU_BUILD_JSON}" DESTINATION ${PYCTRL_INSTALL_LIBDIR})
install(FILES ${PROJECT_SOURCE_DIR}/csrc/include/pyctrl_model.h DESTINATION ${PYCTRL_INSTALL_CSRC}/include)
install(FILES ${PROJECT_SOURCE_DIR}/csrc/sim/integrator.c ${PROJECT_SOURCE_DIR}/csrc/sim/integrator.h
              ${PROJECT_SOURCE_DIR}/csrc/sim/blocks.c ${PROJECT_SOURCE_DIR}/csrc/sim/blocks.h
              ${PROJECT_SOURCE_DIR}/csrc/sim/ranges.c ${PROJECT_SOURCE_DIR}/csrc/sim/ranges.h
        DESTINATION ${PYCTRL_INSTALL_CSRC}/sim)
install(FILES fmi2_cs.c fmu_rules.h model_description.c ctrl_core.c ctrl_core.h ctrl_fmi2.c ctrl_fmi3.c
        DESTINATION ${PYCTRL_INSTALL_CSRC}/fmi)
install(FILES ${PROJECT_SOURCE_DIR}/csrc/include/pyctrl.h DESTINATION ${PYCTRL_INSTALL_CSRC}/include)
install(DIRECTORY ${PROJECT_SOURCE_DIR}/csrc/models/ DESTINATION ${PYCTRL_INSTALL_CSRC}/models
        FILES_MATCHING PATTERN "*.c" PATTERN "*.h" PATTERN "CMakeLists.txt")

# -- 3. test builds: the describer and a room FMU binary, with -Werror
if(PYCTRL_TESTS)
  add_executable(pyctrl-fmu-describe model_description.c $<TARGET_OBJECTS:pyctrl_models>)
  target_include_directories(pyctrl-fmu-describe PRIVATE ${PROJECT_SOURCE_DIR}/csrc/include)
  target_link_libraries(pyctrl-fmu-describe PRIVATE m)

  # The FMI headers come from fmpy (not copied into this repository).
  execute_process(
    COMMAND "${Python_EXECUTABLE}" -c "import fmpy, os; print(os.path.join(os.path.dirname(fmpy.__file__), 'c-code'))"
    OUTPUT_VARIABLE PYCTRL_FMI_INCLUDE_DIR OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE fmpy_rc)
  if(fmpy_rc EQUAL 0 AND EXISTS "${PYCTRL_FMI_INCLUDE_DIR}/fmi2Functions.h")
    file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/room/fmu_config.h"
      "/* CMake test build of the room FMU binary (not an exported FMU). */\n"
      "#define PYCTRL_FMU_MODEL \"room\"\n#define PYCTRL_FMU_GUID \"{cmake-test-build}\"\n")
    add_library(pyctrl_fmu_room MODULE fmi2_cs.c ${PROJECT_SOURCE_DIR}/csrc/sim/integrator.c
                ${PROJECT_SOURCE_DIR}/csrc/sim/blocks.c
                ${PROJECT_SOURCE_DIR}/csrc/sim/ranges.c $<TARGET_OBJECTS:pyctrl_models>)
    set_target_properties(pyctrl_fmu_room PROPERTIES PREFIX "" OUTPUT_NAME room)
    target_include_directories(pyctrl_fmu_room PRIVATE
      ${CMAKE_CURRENT_BINARY_DIR}/room ${PROJECT_SOURCE_DIR}/csrc/include ${PROJECT_SOURCE_DIR}/csrc/sim
      ${PYCTRL_CVODE_INCLUDE_DIR} ${PYCTRL_FMI_INCLUDE_DIR})
    target_link_libraries(pyctrl_fmu_room PRIVATE ${PYCTRL_SUNDIALS_LIBRARIES} m)
    target_link_options(pyctrl_fmu_room PRIVATE -Wl,--no-undefined)

    # The controller FMU glue (pyctrl fmu export-controller), both FMI
    # versions, with a config of the kind the export writes.
    file(WRITE "${CMAKE_CURRENT_BINARY_DIR}/ctrl/ctrl_config.h"
      "/* CMake test build of the controller FMU binaries (not an exported FMU). */\n"
      "#define CTRL_GUID \"{cmake-test-build}\"\n#define CTRL_NU 2\n#define CTRL_NY 1\n"
      "#define CTRL_TARGET \"hysteresis\"\n#define CTRL_SETTINGS \"\"\n#define CTRL_SAMPLE_PERIOD 0.0\n"
      "#define CTRL_LIBPYCTRL \"\"\n#define CTRL_CARRIES_MODULE 0\n#define CTRL_CAN_STATE 1\n")
    foreach(v 2 3)
      if(EXISTS "${PYCTRL_FMI_INCLUDE_DIR}/fmi${v}Functions.h")
        add_library(pyctrl_fmu_ctrl${v} MODULE ctrl_core.c ctrl_fmi${v}.c)
        set_target_properties(pyctrl_fmu_ctrl${v} PROPERTIES PREFIX "" OUTPUT_NAME ctrl_fmi${v})
        target_include_directories(pyctrl_fmu_ctrl${v} PRIVATE
          ${CMAKE_CURRENT_BINARY_DIR}/ctrl ${PROJECT_SOURCE_DIR}/csrc/include ${PYCTRL_FMI_INCLUDE_DIR})
        target_link_libraries(pyctrl_fmu_ctrl${v} PRIVATE Threads::Threads ${CMAKE_DL_LIBS} m)
        target_link_options(pyctrl_fmu_ctrl${v} PRIVATE -Wl,--no-undefined)
      endif()
    endforeach()
  else()
    message(STATUS "pyctrl: fmpy not importable by ${Python_EXECUTABLE}: the FMU glue is not test-compiled")
  endif()
endif()
