# libpyctrl: the embedded-CPython controller library (ABI in csrc/include/pyctrl.h).
add_library(pyctrl SHARED pyctrl.c error.c handles.c interrupt.c state.c)
target_include_directories(pyctrl PUBLIC ${PROJECT_SOURCE_DIR}/csrc/include)
target_compile_definitions(pyctrl PRIVATE PYCTRL_BUILDING
  PYCTRL_DEFAULT_PYTHON="${Python_EXECUTABLE}"
  PYCTRL_VERSION="${PROJECT_VERSION}")
# Link libpython itself: a host that is not Python (an OpenModelica
# executable) then needs no LD_PRELOAD, and numpy's extension modules find
# the interpreter's symbols.
target_link_libraries(pyctrl PRIVATE Python::Python Threads::Threads ${CMAKE_DL_LIBS} m)
# Linked once with its final run path ($ORIGIN and libpython's folder, the
# same in the build and the install).  Otherwise CMake pads the build run
# path with a trailing ':' to make room for rewriting it at install time,
# and that empty entry means "the current directory" to the dynamic loader:
# the copy in modelica/PyCtrl/Resources, which omc links against, is never
# installed, so it kept the padding.
set_target_properties(pyctrl PROPERTIES BUILD_WITH_INSTALL_RPATH ON)
install(TARGETS pyctrl LIBRARY DESTINATION ${PYCTRL_INSTALL_LIBDIR})

# Where Modelica tools look: LibraryDirectory = modelica://PyCtrl/Resources/Library.
# The dev build keeps the in-tree package usable with loadFile().
# Not for sanitizer builds: an ASan-built library there would break every
# normal host that loads the package.
if(NOT PYCTRL_SANITIZE)
add_custom_command(TARGET pyctrl POST_BUILD
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PYCTRL_MODELICA_DIR}/Resources/Library/linux64
  COMMAND ${CMAKE_COMMAND} -E copy $<TARGET_FILE:pyctrl> ${PYCTRL_MODELICA_DIR}/Resources/Library/linux64/
  COMMAND ${CMAKE_COMMAND} -E copy ${PROJECT_SOURCE_DIR}/csrc/include/pyctrl.h ${PYCTRL_MODELICA_DIR}/Resources/Include/pyctrl.h)
endif()
