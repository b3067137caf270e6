# The drop-in for the Modelica Buildings library's Python coupling
# (Buildings.Utilities.IO.Python_3_12, and the obsolete Python_3_8): its C
# library's symbols on libpyctrl, and a linker script named like the
# libpython that Buildings' annotations link, so that "-lpython3.12" resolves
# to the Python libpyctrl embeds.  `pyctrl buildings install` puts both where
# omc finds them before Buildings' own.
foreach(ver 3_12 3_8)
  string(REPLACE "_" "." dotted ${ver})
  set(lib ModelicaBuildingsPython_${ver})
  add_library(${lib} SHARED buildings_python.c)
  target_link_libraries(${lib} PRIVATE pyctrl ${CMAKE_DL_LIBS})
  target_compile_definitions(${lib} PRIVATE
    PYCTRL_PYTHON_MAJOR=${Python_VERSION_MAJOR}
    PYCTRL_PYTHON_MINOR=${Python_VERSION_MINOR}
    BUILDINGS_LIBPYTHON="libpython${dotted}.so.1.0")
  # libpyctrl is found beside this library in the wheel (pyctrl/_lib), and
  # at ../lib in the build tree (csrc/lib).  The copy that `pyctrl buildings
  # install` puts in a user's folder gets the absolute folder of libpyctrl
  # written over this run path; the last entry only reserves room for it
  # (the dynamic loader follows no symbolic link for $ORIGIN).
  string(REPEAT "_" 400 room)
  set_target_properties(${lib} PROPERTIES BUILD_WITH_INSTALL_RPATH ON
    INSTALL_RPATH "$ORIGIN;$ORIGIN/../lib;${PYCTRL_PYTHON_LIBDIR};/pyctrl-runpath-room${room}")
  install(TARGETS ${lib} LIBRARY DESTINATION ${PYCTRL_INSTALL_LIBDIR})
  # AS_NEEDED: the model's own code calls no Python, so the executable needs
  # no libpython at all; libpyctrl brings its own.
  file(GENERATE OUTPUT ${CMAKE_CURRENT_BINARY_DIR}/libpython${dotted}.so
    CONTENT "/* pyctrl Buildings drop-in stub: -lpython${dotted} resolves to the Python of libpyctrl */\nINPUT(AS_NEEDED(${Python_LIBRARIES}))\n")
  install(FILES ${CMAKE_CURRENT_BINARY_DIR}/libpython${dotted}.so DESTINATION ${PYCTRL_INSTALL_LIBDIR}/buildings)
endforeach()
