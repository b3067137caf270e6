# Plant models (csrc/models/<name>/model.c) and their registry, as an
# object library: pyctrl-sim links it today, the FMU wrapper later, and
# the sources never depend on CVODE or libpyctrl.
add_library(pyctrl_models OBJECT
  registry.c
  room/model.c
  neighborhood/model.c neighborhood/scenario.c neighborhood/feeder.c neighborhood/zone.c
  neighborhood/tank.c neighborhood/heatpump.c neighborhood/inverter.c
  weather.c
  building/building.c
  building/model.c
  hydronic/model.c)
target_include_directories(pyctrl_models PUBLIC ${PROJECT_SOURCE_DIR}/csrc/include)
