within PyCtrl.Examples.BaseClasses;
partial model PartialZone "Zone of the three-zone building: air, furniture, south wall with window, north wall, floor, roof"
  // SPDX-License-Identifier: BSD-3-Clause
  // The zone of csrc/models/building/building.h.  The zones at the ends of
  // the row extend this with their end wall (WestEndZone, EastEndZone).
  parameter Real width(unit="m") "Width of the zone (east-west)";
  parameter Real depth(unit="m") "Depth of the zone (north-south)";
  parameter Real height(unit="m") "Height of the zone";
  parameter Real A_win(unit="m2") "Window area (south)";
  parameter Real U_win(unit="W/(m2.K)") "Window U-value (glazing and frame)";
  parameter Real g_win(unit="1") "Window solar energy transmittance (g-value)";
  parameter Real h_in(unit="W/(m2.K)") "Inside surface coefficient";
  parameter Real h_out(unit="W/(m2.K)") "Outside surface coefficient";
  parameter Real alpha_wall(unit="1") "Solar absorptance of the exterior wall surface";
  parameter Real alpha_roof(unit="1") "Solar absorptance of the roof surface";
  parameter Real n_vent(unit="1/h") "Air changes per hour (ventilation and infiltration)";
  parameter Real rho_cp_air(unit="J/(m3.K)") "Volumetric heat capacity of air";
  parameter Real C_furn(unit="J/K") "Heat capacity of furniture and internal mass";
  parameter Real G_furn(unit="W/K") "Conductance between zone air and furniture";
  parameter Real T_start(unit="degC") "Initial air and furniture temperature";
  parameter ExteriorWallLayers extLayers "Layers of the exterior walls";
  parameter FloorLayers floorLayers "Layers of the floor";
  parameter RoofLayers roofLayers "Layers of the roof";
  final parameter Real C_air(unit="J/K") = rho_cp_air*width*depth*height "Heat capacity of the zone air";
  final parameter Real G_leak(unit="W/K") = U_win*A_win + rho_cp_air*width*depth*height*n_vent/3600
    "Window conductance plus ventilation";
  final parameter Real win_gain(unit="m2") = g_win*A_win "Solar aperture of the window, g*A_win";

  input Real T_out(unit="degC") "Outdoor dry-bulb temperature";
  input Real T_ground(unit="degC") "Ground temperature below the soil layer";
  input Real I[5](each unit="W/m2") "Irradiance on the south, north, west, east facades and the roof";
  input Real Q_flow(unit="W") "Heat into the air from outside the zone (heater, internal walls)";

  Real T_air(unit="degC", start=T_start, fixed=true) "Air temperature";
  Real T_furn(unit="degC", start=T_start, fixed=true) "Furniture temperature";
  Real Q_sun(unit="W") "Sun absorbed by the zone's exterior surfaces and transmitted by its window";
  Real Q_out(unit="W") "Heat leaving the envelope: to outdoor air, by ventilation, to the ground";
  Real U(unit="J") "Heat stored in the air, furniture and the zone's own constructions";

  PyCtrl.Examples.BaseClasses.Construction wall_s(
    A=width*height - A_win, d={extLayers.plaster.d, extLayers.brick_in.d, extLayers.insulation.d, extLayers.brick_out.d},
    lambda={extLayers.plaster.lambda, extLayers.brick_in.lambda, extLayers.insulation.lambda, extLayers.brick_out.lambda},
    rho={extLayers.plaster.rho, extLayers.brick_in.rho, extLayers.insulation.rho, extLayers.brick_out.rho},
    c={extLayers.plaster.c, extLayers.brick_in.c, extLayers.insulation.c, extLayers.brick_out.c},
    nCells={1, 3, 3, 2}, h_a=h_in, R_b=1/h_out, alpha_b=alpha_wall,
    T_a=T_air, T_b=T_out, I_b=I[1]) "South wall (less the window)"
    annotation (Placement(transformation(extent={{-10,60},{10,80}})));
  PyCtrl.Examples.BaseClasses.Construction wall_n(
    A=width*height, d=wall_s.d, lambda=wall_s.lambda, rho=wall_s.rho, c=wall_s.c,
    nCells={1, 3, 3, 2}, h_a=h_in, R_b=1/h_out, alpha_b=alpha_wall,
    T_a=T_air, T_b=T_out, I_b=I[2]) "North wall"
    annotation (Placement(transformation(extent={{-10,-80},{10,-60}})));
  PyCtrl.Examples.BaseClasses.Construction floor(
    A=width*depth,
    d={floorLayers.screed.d, floorLayers.concrete.d, floorLayers.insulation.d, floorLayers.soil.d},
    lambda={floorLayers.screed.lambda, floorLayers.concrete.lambda, floorLayers.insulation.lambda, floorLayers.soil.lambda},
    rho={floorLayers.screed.rho, floorLayers.concrete.rho, floorLayers.insulation.rho, floorLayers.soil.rho},
    c={floorLayers.screed.c, floorLayers.concrete.c, floorLayers.insulation.c, floorLayers.soil.c},
    nCells={2, 2, 2, 3}, h_a=h_in, R_b=0,
    T_a=T_air, T_b=T_ground) "Floor on ground"
    annotation (Placement(transformation(extent={{-40,-40},{-20,-20}})));
  PyCtrl.Examples.BaseClasses.Construction roof(
    A=width*depth,
    d={roofLayers.plaster.d, roofLayers.concrete.d, roofLayers.insulation.d, roofLayers.membrane.d},
    lambda={roofLayers.plaster.lambda, roofLayers.concrete.lambda, roofLayers.insulation.lambda, roofLayers.membrane.lambda},
    rho={roofLayers.plaster.rho, roofLayers.concrete.rho, roofLayers.insulation.rho, roofLayers.membrane.rho},
    c={roofLayers.plaster.c, roofLayers.concrete.c, roofLayers.insulation.c, roofLayers.membrane.c},
    nCells={1, 3, 4, 1}, h_a=h_in, R_b=1/h_out, alpha_b=alpha_roof,
    T_a=T_air, T_b=T_out, I_b=I[5]) "Flat roof"
    annotation (Placement(transformation(extent={{20,20},{40,40}})));

protected
  Real Q_end(unit="W") "Heat from the air into the end wall (0 without one)";
  Real Q_sun_end(unit="W") "Sun absorbed by the end wall (0 without one)";
  Real Q_out_end(unit="W") "Heat lost through the end wall's outer face (0 without one)";
  Real U_end(unit="J") "Heat stored in the end wall (0 without one)";

equation
  C_air*der(T_air) = Q_flow - (wall_s.Q_a + wall_n.Q_a + floor.Q_a + roof.Q_a + Q_end)
                     + G_leak*(T_out - T_air) + G_furn*(T_furn - T_air);
  // The sun through the window falls on the furniture.
  C_furn*der(T_furn) = G_furn*(T_air - T_furn) + win_gain*I[1];
  Q_sun = wall_s.Q_sun + wall_n.Q_sun + roof.Q_sun + Q_sun_end + win_gain*I[1];
  // Sun absorbed outside but not conducted in is lost outside, as is what
  // the soil and the ventilation carry away.
  Q_out = (wall_s.Q_sun - wall_s.Q_b) + (wall_n.Q_sun - wall_n.Q_b) + (roof.Q_sun - roof.Q_b) - floor.Q_b
          + Q_out_end - G_leak*(T_out - T_air);
  U = C_air*T_air + C_furn*T_furn + wall_s.U + wall_n.U + floor.U + roof.U + U_end;

annotation (
  Documentation(info="<html>
<p>
A zone of the three-zone building of the C models <code>building</code> and <code>hydronic</code>:
</p>
<pre>
  C_air der(T_air) = sum_w G_in,w (T_w,1 - T_air) + G_f (T_f - T_air)
                     + (U_win A_win + G_vent)(T_out - T_air) + Q_flow
  C_f   der(T_f)   = G_f (T_air - T_f) + g A_win I_south     (sun on furniture)
</pre>
<p>
with its south wall (less the window), north wall, floor on ground and roof as
<a href=\"modelica://PyCtrl.Examples.BaseClasses.Construction\">Construction</a>s.
<code>Q_flow</code> brings the heater and the internal walls.  Extending classes add an end wall or
set <code>Q_end = Q_sun_end = Q_out_end = U_end = 0</code>.
</p>
</html>"),
  Icon(coordinateSystem(extent={{-100,-100},{100,100}}), graphics={
    Rectangle(extent={{-80,60},{80,-80}}, lineColor={0,0,0}, fillColor={230,230,230}, fillPattern=FillPattern.Solid,
      lineThickness=1),
    Polygon(points={{-90,60},{0,100},{90,60},{-90,60}}, lineColor={0,0,0}, fillColor={200,120,90},
      fillPattern=FillPattern.Solid),
    Rectangle(extent={{-30,20},{30,-30}}, lineColor={0,0,127}, fillColor={170,213,255}, fillPattern=FillPattern.Solid),
    Text(extent={{-150,-90},{150,-130}}, textColor={0,0,255}, textString="%name")}));
end PartialZone;
