within PyCtrl.Examples.Neighbourhood;
record Parameters "Parameters of the neighbourhood plant, one set for all dwellings (the C plant's names, units and defaults)"
  // SPDX-License-Identifier: BSD-3-Clause
  // The parameter table of csrc/models/neighborhood/model.c in one record, so
  // that every component takes the same set and a test can hold the two
  // declarations against each other (tests/test_omc_neighbourhood.py).
  extends Modelica.Icons.Record;
  // dwelling
  parameter Real C_air(unit="J/K") = 2.0e6 "Heat capacity of zone air and furniture";
  parameter Real C_mass(unit="J/K") = 3.0e7 "Heat capacity of the massive walls and floors (about 230 kJ/K per m2 of 130 m2)";
  parameter Real C_slab(unit="J/K") = 1.2e7 "Heat capacity of the floor-heating screed (100 m2, 6 cm)";
  parameter Real G_am(unit="W/K") = 1500.0 "Conductance zone air - building mass (internal surfaces)";
  parameter Real G_as(unit="W/K") = 1000.0 "Conductance slab - zone air (about 10 W/m2K over 100 m2)";
  parameter Real UA_air(unit="W/K") = 61.0 "Loss coefficient air - outdoors: 26 m2 windows at 1.2, ventilation with heat recovery, infiltration (zone.c)";
  parameter Real UA_mass(unit="W/K") = 63.4 "Loss coefficient mass - outdoors: opaque walls, roof, floor on ground at U 0.24 (zone.c)";
  parameter Real A_sol(unit="m2") = 3.0 "Effective solar aperture of the south windows (area x g x shading)";
  parameter Real f_sol_air(unit="1") = 0.3 "Fraction of the solar gains on the air (rest on the mass)";
  parameter Real f_int_air(unit="1") = 0.5 "Convective fraction of the internal gains (rest on the mass)";
  parameter Real FH_band(unit="K") = 1.0 "Proportional band of the floor-heating thermostat, centred on T_set";
  parameter Real T_zone_start(unit="degC") = 20.0 "Initial zone air temperature";
  parameter Real T_mass_start(unit="degC") = 20.0 "Initial building mass temperature";
  parameter Real T_slab_start(unit="degC") = 22.0 "Initial slab temperature";
  // tank
  parameter Real V_tank(unit="m3") = 0.3 "DHW tank volume";
  parameter Real H_tank(unit="m") = 1.8 "DHW tank height";
  parameter Real UA_tank(unit="W/K") = 1.6 "DHW tank loss coefficient (U = 0.4 W/m2K + 0.5 W/K connections)";
  parameter Real k_water(unit="W/(m.K)") = 0.6 "Thermal conductivity of water (conduction between layers)";
  parameter Real K_mix(unit="W/K") = 24.0 "Buoyancy mixing coefficient: Q = K_mix n^1.5 max(T_below - T_above, 0)";
  parameter Real T_cold(unit="degC") = 10.0 "Cold water temperature";
  parameter Real T_mix(unit="degC") = 45.0 "Set temperature of the thermostatic mixing valve";
  parameter Real hx_first(unit="1") = 6.0 "Top layer of the heat pump's heat exchanger (it spans hx_first..10)";
  parameter Real T_tank_start(unit="degC") = 55.0 "Initial temperature of every tank layer";
  // heat pump
  parameter Real Q_nom(unit="W") = 2600.0 "Nominal heat output of the heat pump";
  parameter Real m_hp(unit="kg/s") = 0.125 "Water flow through the condenser (Q_nom over c_p x 5 K, the EN 14511 rating rise)";
  parameter Real UA_hx(unit="W/K") = 2400.0 "Tank coil, water to tank (IDEAS StorageTank_OneIntHX: 4.1 m2, 1/(1/867 + 1/3300 + 1/4000) W/m2K)";
  parameter Real UA_fh(unit="W/K") = 1600.0 "Floor-heating pipes, water to slab (100 m2 over 0.061 m2K/W: pipe wall, pipe plane, water film)";
  parameter Real T_cond_min(unit="degC") = 35.0 "Lowest condenser leaving-water temperature (the map's lowest water line)";
  parameter Real T_cond_max(unit="degC") = 75.0 "Highest condenser leaving-water temperature: no tank charging above it";
  parameter Real mod_min(unit="1") = 0.2 "Floor-heating demand below which a running heat pump stops";
  parameter Real mod_restart(unit="1") = 0.35 "Floor-heating demand at which a stopped heat pump restarts";
  // PV and grid
  parameter Real V_source(unit="V") = 230.0 "Feeder source voltage (node 1)";
  parameter Real V_trip(unit="V") = 253.0 "Inverter overvoltage trip threshold";
  parameter Real t_off(unit="s") = 300.0 "Time an inverter stays off after a trip";
annotation (Documentation(info="<html>
<p>
The parameters of the C plant <code>neighborhood</code> of <code>pyctrl-sim</code>
(<code>csrc/models/neighborhood/model.c</code>), with its names, units, defaults and descriptions.
Every dwelling has the same set.  <code>hx_first</code> is a layer number (1 = top); it is a
<code>Real</code> as in the C plant and read as an integer.
</p>
</html>"));
end Parameters;
