within PyCtrl.Examples.Neighbourhood;
model Dwelling "Dwelling of the case study: zone with floor heating, DHW tank, heat pump and PV, at one feeder node"
  // SPDX-License-Identifier: BSD-3-Clause
  // One dwelling of csrc/models/neighborhood: the parts connected as in
  // model.c (the tank loses into the zone air, the heat pump serves the
  // tank's coil or the slab), the profiles and the command as inputs, what
  // the feeder and the controller need as outputs.
  parameter PyCtrl.Examples.Neighbourhood.Parameters par "Parameters of the plant";
  parameter Real t0(unit="s") = 0 "First of the plant's instants (the profiles' start)";
  parameter Real step(unit="s") = 60.0 "Period of the plant's instants";

  Modelica.Blocks.Interfaces.RealInput T_out(unit="degC") "Outdoor air temperature"
    annotation (Placement(transformation(extent={{-140,80},{-100,120}})));
  Modelica.Blocks.Interfaces.RealInput I_sol(unit="W/m2") "Irradiance on the south windows"
    annotation (Placement(transformation(extent={{-140,50},{-100,90}})));
  Modelica.Blocks.Interfaces.RealInput P_pv_avail(unit="W") "PV power available"
    annotation (Placement(transformation(extent={{-140,20},{-100,60}})));
  Modelica.Blocks.Interfaces.RealInput P_load(unit="W") "Household electric power"
    annotation (Placement(transformation(extent={{-140,-10},{-100,30}})));
  Modelica.Blocks.Interfaces.RealInput dhw(unit="l/min") "Hot water asked at the taps"
    annotation (Placement(transformation(extent={{-140,-40},{-100,0}})));
  Modelica.Blocks.Interfaces.RealInput T_set(unit="degC") "Zone set-point"
    annotation (Placement(transformation(extent={{-140,-70},{-100,-30}})));
  Modelica.Blocks.Interfaces.RealInput Q_int(unit="W") "Internal gains"
    annotation (Placement(transformation(extent={{-140,-100},{-100,-60}})));
  Modelica.Blocks.Interfaces.RealInput dhwCmd(unit="1") "DHW command: >= 0.5 the heat pump charges the tank"
    annotation (Placement(transformation(extent={{-20,-20},{20,20}}, rotation=90, origin={-40,-120})));
  Modelica.Blocks.Interfaces.RealInput dhwCmdPre(unit="1") "pre(dhwCmd), for the heat flows (see HeatPump)"
    annotation (Placement(transformation(extent={{-20,-20},{20,20}}, rotation=90, origin={0,-120})));
  Modelica.Blocks.Interfaces.RealInput V_check(unit="V") "Voltage at the node for the inverter's check"
    annotation (Placement(transformation(extent={{-20,-20},{20,20}}, rotation=90, origin={40,-120})));
  Modelica.Blocks.Interfaces.RealOutput P_net(unit="W") = pv.P_pv - P_load - hp.P_el
    "Net injection into the feeder in the mode in force"
    annotation (Placement(transformation(extent={{100,70},{120,90}})));

  PyCtrl.Examples.Neighbourhood.Zone zone(par=par, t0=t0, step=step) "Air, mass, slab and thermostat"
    annotation (Placement(transformation(extent={{-40,20},{-10,50}})));
  PyCtrl.Examples.Neighbourhood.Tank tank(par=par, t0=t0, step=step) "DHW tank"
    annotation (Placement(transformation(extent={{-40,-50},{-10,-20}})));
  PyCtrl.Examples.Neighbourhood.HeatPump hp(par=par, t0=t0, step=step) "Heat pump"
    annotation (Placement(transformation(extent={{30,-20},{60,10}})));
  PyCtrl.Examples.Neighbourhood.PV pv(par=par, t0=t0, step=step) "PV and inverter"
    annotation (Placement(transformation(extent={{30,40},{60,70}})));

equation
  connect(T_out, zone.T_out);
  connect(I_sol, zone.I_sol);
  connect(Q_int, zone.Q_int);
  connect(T_set, zone.T_set);
  connect(hp.Q_fh, zone.Q_fh);
  connect(tank.port_amb, zone.port_air);
  connect(dhw, tank.dhw);
  connect(hp.Q_tank, tank.Q_hx);
  connect(T_out, hp.T_out);
  connect(tank.T_hx, hp.T_hx);
  connect(zone.T_slabOut, hp.T_slab);
  connect(zone.fhDemand, hp.fhDemand);
  connect(dhwCmd, hp.dhwCmd);
  connect(dhwCmdPre, hp.dhwCmdPre);
  connect(P_pv_avail, pv.P_avail);
  connect(V_check, pv.V_check);

annotation (
  defaultComponentName="dw",
  Documentation(info="<html>
<p>
One dwelling of the neighbourhood: a <a href=\"modelica://PyCtrl.Examples.Neighbourhood.Zone\">Zone</a>
(air, mass, floor-heating slab, thermostat), a 0.3 m3 <a href=\"modelica://PyCtrl.Examples.Neighbourhood.Tank\">Tank</a>
standing in the zone, a <a href=\"modelica://PyCtrl.Examples.Neighbourhood.HeatPump\">HeatPump</a> that charges
the tank's coil when <code>dhwCmd &gt;= 0.5</code> and serves the floor heating otherwise, and a
<a href=\"modelica://PyCtrl.Examples.Neighbourhood.PV\">PV</a> system.  The inputs are the dwelling's
profiles, its command and the voltage at its node; <code>P_net</code> is what it injects into the
feeder.
</p>
</html>"),
  Icon(coordinateSystem(extent={{-100,-100},{100,100}}), graphics={
    Rectangle(extent={{-100,-100},{100,100}}, lineColor={0,0,127}, fillColor={255,255,255}, fillPattern=FillPattern.Solid),
    Polygon(points={{-80,10},{0,80},{80,10},{-80,10}}, lineColor={0,0,0}, fillColor={0,0,160}, fillPattern=FillPattern.Solid),
    Rectangle(extent={{-70,10},{70,-80}}, lineColor={0,0,0}, fillColor={230,230,230}, fillPattern=FillPattern.Solid),
    Rectangle(extent={{-55,-10},{-25,-70}}, lineColor={0,0,0}, fillColor={255,0,0}, fillPattern=FillPattern.VerticalCylinder, radius=10),
    Rectangle(extent={{5,-30},{55,-70}}, lineColor={0,0,0}, fillColor={200,200,200}, fillPattern=FillPattern.Solid),
    Ellipse(extent={{15,-35},{45,-65}}, lineColor={0,0,0}, fillColor={255,255,255}, fillPattern=FillPattern.Solid),
    Text(extent={{-150,150},{150,110}}, textColor={0,0,255}, textString="%name")}));
end Dwelling;
