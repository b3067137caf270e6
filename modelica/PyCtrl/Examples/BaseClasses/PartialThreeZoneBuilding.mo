within PyCtrl.Examples.BaseClasses;
partial model PartialThreeZoneBuilding "Three zones in a row with windows, multi-layer walls, floor on ground and roof in finite volumes (150 thermal states)"
  // SPDX-License-Identifier: BSD-3-Clause
  // The building part shared by the C models "building" and "hydronic"
  // (csrc/models/building/building.{h,c}): the same parameters (names,
  // defaults, units, descriptions), equations and weather.  An extending
  // model says how heat enters the zones (Q_zone) and adds its own losses to
  // the plant room (Q_plant_loss).
  parameter String weatherFile = "" "TMY3 .mos weather file; empty: the analytic default (weather_* parameters)";
  parameter Real zone_width(unit="m") = 5.0 "Width of each zone (east-west)";
  parameter Real zone_depth(unit="m") = 6.0 "Depth of each zone (north-south)";
  parameter Real zone_height(unit="m") = 2.7 "Height of each zone";
  parameter Real A_win1(unit="m2") = 4.0 "Window area of zone 1 (south)";
  parameter Real A_win2(unit="m2") = 4.0 "Window area of zone 2 (south)";
  parameter Real A_win3(unit="m2") = 4.0 "Window area of zone 3 (south)";
  parameter Real U_win(unit="W/(m2.K)") = 1.8 "Window U-value (glazing and frame)";
  parameter Real g_win(unit="1") = 0.6 "Window solar energy transmittance (g-value)";
  parameter Real h_in(unit="W/(m2.K)") = 7.7 "Inside surface coefficient (convection and radiation)";
  parameter Real h_out(unit="W/(m2.K)") = 25.0 "Outside surface coefficient";
  parameter Real alpha_wall(unit="1") = 0.6 "Solar absorptance of the exterior wall surface";
  parameter Real alpha_roof(unit="1") = 0.8 "Solar absorptance of the roof surface";
  parameter Real albedo(unit="1") = 0.2 "Ground reflectance for irradiance on walls";
  parameter Real n_vent(unit="1/h") = 0.5 "Air changes per hour (ventilation and infiltration)";
  parameter Real rho_cp_air(unit="J/(m3.K)") = 1200.0 "Volumetric heat capacity of air";
  parameter Real C_furn(unit="J/K") = 5.0e5 "Heat capacity of furniture and internal mass per zone";
  parameter Real G_furn(unit="W/K") = 150.0 "Conductance between zone air and furniture";
  // Shared with hydronic (which does not use it), as in the C parameter list.
  parameter Real Q_nom(unit="W") = 2000.0 "Nominal heater power per zone (building model: Q = y * Q_nom)";
  parameter Real T_ground(unit="degC") = 10.0 "Undisturbed ground temperature below the soil layer";
  parameter Real T_start(unit="degC") = 20.0
    "Initial zone air and furniture temperature (walls: steady profile to outside)";
  parameter PyCtrl.Examples.BaseClasses.ExteriorWallLayers ext "Exterior wall layers (ext.plaster.d, ...)";
  parameter PyCtrl.Examples.BaseClasses.InternalWallLayers int "Internal wall layers (int.plaster.d, ...)";
  parameter PyCtrl.Examples.BaseClasses.FloorLayers floor "Floor layers (floor.screed.d, ...)";
  parameter PyCtrl.Examples.BaseClasses.RoofLayers roof "Roof layers (roof.plaster.d, ...)";
  parameter Real weather_latitude(unit="deg") = 50.8 "Latitude for the default weather (a file gives its own)";
  parameter Real weather_longitude(unit="deg") = 4.36 "Longitude for the default weather (east positive)";
  parameter Real weather_time_zone(unit="h") = 1.0 "Time zone of local standard time for the default weather";
  parameter Real weather_T_mean(unit="degC") = 10.5 "Default weather: yearly mean outdoor temperature";
  parameter Real weather_T_year_amp(unit="K") = 7.0 "Default weather: seasonal amplitude (coldest Jan 15)";
  parameter Real weather_T_day_amp(unit="K") = 3.0 "Default weather: daily amplitude (warmest 15:00)";
  parameter Real weather_clearness(unit="1") = 0.55 "Default weather: fraction of the clear-sky beam that passes";

  PyCtrl.Examples.BaseClasses.Weather weather(
    fileName=weatherFile, latitude=weather_latitude, longitude=weather_longitude, time_zone=weather_time_zone,
    T_mean=weather_T_mean, T_year_amp=weather_T_year_amp, T_day_amp=weather_T_day_amp,
    clearness=weather_clearness, nSurf=5, tilt={90, 90, 90, 90, 0}, azimuth={0, 180, 90, -90, 0},
    albedo=albedo) "Weather and the irradiance on the south, north, west, east facades and the roof"
    annotation (Placement(transformation(extent={{-90,60},{-70,80}})));
  PyCtrl.Examples.BaseClasses.WestEndZone zone1(
    width=zone_width, depth=zone_depth, height=zone_height, A_win=A_win1, U_win=U_win, g_win=g_win, h_in=h_in,
    h_out=h_out, alpha_wall=alpha_wall, alpha_roof=alpha_roof, n_vent=n_vent, rho_cp_air=rho_cp_air,
    C_furn=C_furn, G_furn=G_furn, T_start=T_start, extLayers=ext, floorLayers=floor, roofLayers=roof,
    T_out=weather.T_dry, T_ground=T_ground, I=weather.I, Q_flow=Q_zone[1] - wall_12.Q_a)
    "Zone 1 (west end)"
    annotation (Placement(transformation(extent={{-70,-10},{-50,10}})));
  PyCtrl.Examples.BaseClasses.MiddleZone zone2(
    width=zone_width, depth=zone_depth, height=zone_height, A_win=A_win2, U_win=U_win, g_win=g_win, h_in=h_in,
    h_out=h_out, alpha_wall=alpha_wall, alpha_roof=alpha_roof, n_vent=n_vent, rho_cp_air=rho_cp_air,
    C_furn=C_furn, G_furn=G_furn, T_start=T_start, extLayers=ext, floorLayers=floor, roofLayers=roof,
    T_out=weather.T_dry, T_ground=T_ground, I=weather.I, Q_flow=Q_zone[2] - wall_12.Q_b - wall_23.Q_a)
    "Zone 2 (middle)"
    annotation (Placement(transformation(extent={{-10,-10},{10,10}})));
  PyCtrl.Examples.BaseClasses.EastEndZone zone3(
    width=zone_width, depth=zone_depth, height=zone_height, A_win=A_win3, U_win=U_win, g_win=g_win, h_in=h_in,
    h_out=h_out, alpha_wall=alpha_wall, alpha_roof=alpha_roof, n_vent=n_vent, rho_cp_air=rho_cp_air,
    C_furn=C_furn, G_furn=G_furn, T_start=T_start, extLayers=ext, floorLayers=floor, roofLayers=roof,
    T_out=weather.T_dry, T_ground=T_ground, I=weather.I, Q_flow=Q_zone[3] - wall_23.Q_b)
    "Zone 3 (east end)"
    annotation (Placement(transformation(extent={{50,-10},{70,10}})));
  PyCtrl.Examples.BaseClasses.Construction wall_12(
    A=zone_depth*zone_height, d={int.plaster.d, int.brick.d, int.plaster.d},
    lambda={int.plaster.lambda, int.brick.lambda, int.plaster.lambda}, rho={int.plaster.rho, int.brick.rho, int.plaster.rho},
    c={int.plaster.c, int.brick.c, int.plaster.c}, nCells={1, 7, 1}, h_a=h_in, R_b=1/h_in,
    T_a=zone1.T_air, T_b=zone2.T_air) "Internal wall zone 1 | zone 2"
    annotation (Placement(transformation(extent={{-40,-10},{-20,10}})));
  PyCtrl.Examples.BaseClasses.Construction wall_23(
    A=zone_depth*zone_height, d=wall_12.d, lambda=wall_12.lambda, rho=wall_12.rho, c=wall_12.c, nCells={1, 7, 1},
    h_a=h_in, R_b=1/h_in, T_a=zone2.T_air, T_b=zone3.T_air) "Internal wall zone 2 | zone 3"
    annotation (Placement(transformation(extent={{20,-10},{40,10}})));

  Real E_sun(unit="kWh", start=0, fixed=true)
    "Solar energy absorbed by walls and roof and transmitted by windows since the start";
  Real E_out(unit="kWh", start=0, fixed=true)
    "Heat that left the model since the start: to outdoor air, by ventilation, to the ground (and the plant room)";
  Real T1(unit="degC") = zone1.T_air "Zone 1 air temperature (measurement 1)";
  Real T2(unit="degC") = zone2.T_air "Zone 2 air temperature (measurement 2)";
  Real T3(unit="degC") = zone3.T_air "Zone 3 air temperature (measurement 3)";
  Real T_out(unit="degC") = weather.T_dry "Outdoor dry-bulb temperature";
  Real GHI(unit="W/m2") = weather.GHI "Global horizontal irradiance";
  Real DNI(unit="W/m2") = weather.DNI "Direct normal irradiance";
  Real DHI(unit="W/m2") = weather.DHI "Diffuse horizontal irradiance";
  Real I_south(unit="W/m2") = weather.I[1] "Irradiance on the south facade (windows)";
  Real Q_sun_win(unit="W") = (zone1.win_gain + zone2.win_gain + zone3.win_gain)*weather.I[1]
    "Solar gains through the three windows";
  Real U_building(unit="kWh") = (zone1.U + zone2.U + zone3.U + wall_12.U + wall_23.U)/3.6e6
    "Heat stored in the building, sum of C*T (relative to 0 degC)";
  Real Q_zone[3](each unit="W") "Heat into each zone's air from the heating system (set by the extending model)";
  Real Q_plant_loss(unit="W") "Losses of the heating system to the plant room, counted in E_out (set by the extending model)";

equation
  assert(zone_width > 0 and zone_depth > 0 and zone_height > 0, "zone_width, zone_depth and zone_height must be > 0");
  assert(A_win1 >= 0 and A_win2 >= 0 and A_win3 >= 0, "A_win1, A_win2 and A_win3 must be >= 0");
  assert(max({A_win1, A_win2, A_win3}) < zone_width*zone_height,
    "a window area A_win1..3 leaves no south wall (facade zone_width*zone_height)");
  der(E_sun) = (zone1.Q_sun + zone2.Q_sun + zone3.Q_sun)/3.6e6;
  der(E_out) = (zone1.Q_out + zone2.Q_out + zone3.Q_out + Q_plant_loss)/3.6e6;

annotation (
  Documentation(info="<html>
<p>
The building of the C models <code>building</code> and <code>hydronic</code> of <code>pyctrl-sim</code>
(<code>csrc/models/building/building.h</code>, which states the equations). Plan, north up:
</p>
<pre>
                  +--------+--------+--------+
              W   | zone 1 | zone 2 | zone 3 |   E
                  +--win---+--win---+--win---+
                                     S
</pre>
<p>
Each zone is <code>zone_width</code> x <code>zone_depth</code> x <code>zone_height</code>, with a south window;
zone 1 has exterior walls S, N, W, zone 2 S, N, zone 3 S, N, E; internal walls 1|2 and 2|3; all zones a floor on
ground and a flat roof: 16 constructions of 9 finite volumes each, plus the air and furniture of each zone,
150 thermal states, and the energy accumulators <code>E_sun</code>, <code>E_out</code> (kWh).
Exterior surfaces see sol-air (<code>T_out + alpha I/h_out</code>) with the irradiance of their plane
(isotropic sky, ground albedo); long-wave exchange with the sky is neglected.
</p>
<p>
Names: the C parameters keep their names; the dotted layer parameters (<code>ext.plaster.d</code>, ...) are the
fields of the records <code>ext</code>, <code>int</code>, <code>floor</code>, <code>roof</code>.  The C states
<code>zoneN.T_air</code>, <code>zoneN.T_furn</code>, <code>zoneN.wall_s.T[j]</code>, <code>wall_12.T[j]</code>,
... have the same names here.  The C string parameter <code>weather</code> is <code>weatherFile</code>; it reads
TMY3 <code>.mos</code> files (not EPW) and <code>\"\"</code> selects the analytic default as in C.
</p>
<p>
With <code>E_heat</code> (of the extending model) the balance <code>E_heat + E_sun - E_out = U(t) - U(0)</code> holds.
</p>
</html>"),
  Icon(coordinateSystem(extent={{-100,-100},{100,100}}), graphics={
    Rectangle(extent={{-90,40},{-30,-60}}, lineColor={0,0,0}, fillColor={230,230,230}, fillPattern=FillPattern.Solid),
    Rectangle(extent={{-30,40},{30,-60}}, lineColor={0,0,0}, fillColor={230,230,230}, fillPattern=FillPattern.Solid),
    Rectangle(extent={{30,40},{90,-60}}, lineColor={0,0,0}, fillColor={230,230,230}, fillPattern=FillPattern.Solid),
    Rectangle(extent={{-95,50},{95,40}}, lineColor={0,0,0}, fillColor={200,120,90}, fillPattern=FillPattern.Solid),
    Text(extent={{-150,100},{150,60}}, textColor={0,0,255}, textString="%name")}));
end PartialThreeZoneBuilding;
