within PyCtrl.Examples.Neighbourhood;
model Zone "Thermal zone of a dwelling: air, building mass and floor-heating slab, with the floor-heating thermostat"
  // SPDX-License-Identifier: BSD-3-Clause
  // csrc/models/neighborhood/zone.c: the three states, the deficit and loss
  // integrals, and the proportional thermostat with the heat pump's
  // modulation limits, evaluated at the plant's 60 s instants.
  parameter PyCtrl.Examples.Neighbourhood.Parameters par "Parameters of the plant";
  parameter Real t0(unit="s") = 0 "First instant of the thermostat";
  parameter Real step(unit="s") = 60.0 "Period of the thermostat";

  Modelica.Blocks.Interfaces.RealInput T_out(unit="degC") "Outdoor air temperature"
    annotation (Placement(transformation(extent={{-140,60},{-100,100}})));
  Modelica.Blocks.Interfaces.RealInput I_sol(unit="W/m2") "Irradiance on the south windows"
    annotation (Placement(transformation(extent={{-140,20},{-100,60}})));
  Modelica.Blocks.Interfaces.RealInput Q_int(unit="W") "Internal gains"
    annotation (Placement(transformation(extent={{-140,-20},{-100,20}})));
  Modelica.Blocks.Interfaces.RealInput T_set(unit="degC") "Set-point of the thermostat"
    annotation (Placement(transformation(extent={{-140,-60},{-100,-20}})));
  Modelica.Blocks.Interfaces.RealInput Q_fh(unit="W") "Heat into the slab from the floor heating"
    annotation (Placement(transformation(extent={{-140,-100},{-100,-60}})));
  Modelica.Thermal.HeatTransfer.Interfaces.HeatPort_a port_air "Zone air (the tank's loss enters here)"
    annotation (Placement(transformation(extent={{-10,90},{10,110}})));
  discrete Modelica.Blocks.Interfaces.RealOutput fhDemand(unit="1", start=0, fixed=true)
    "Floor-heating demand as a fraction of the heat pump's nominal output, held over the step"
    annotation (Placement(transformation(extent={{100,50},{120,70}})));
  Modelica.Blocks.Interfaces.RealOutput T_zone(unit="degC") = T_air "Zone air temperature"
    annotation (Placement(transformation(extent={{100,10},{120,30}})));
  Modelica.Blocks.Interfaces.RealOutput T_slabOut(unit="degC") = T_slab "Slab temperature"
    annotation (Placement(transformation(extent={{100,-30},{120,-10}})));

  Real T_air(unit="degC", start=par.T_zone_start, fixed=true) "Zone air temperature";
  Real T_mass(unit="degC", start=par.T_mass_start, fixed=true) "Building mass temperature";
  Real T_slab(unit="degC", start=par.T_slab_start, fixed=true) "Floor-heating slab temperature";
  Real deficit(unit="K.h", start=0, fixed=true) "Integral of max(T_set - T_zone, 0)";
  Real E_loss(unit="kWh", start=0, fixed=true) "Zone heat loss to outdoors since the start";
  Real Q_sol(unit="W") = par.A_sol*I_sol "Solar gains through the south windows";
  Real loss_air(unit="W") = par.UA_air*(T_air - T_out) "Loss of the air to outdoors";
  Real loss_mass(unit="W") = par.UA_mass*(T_mass - T_out) "Loss of the mass to outdoors";
  discrete Real demand(unit="1", start=0, fixed=true) "Thermostat output before the modulation limits";
  discrete Boolean running(start=false, fixed=true) "Heat pump running for the floor heating";

equation
  port_air.T = T_air;
  par.C_air*der(T_air) = par.G_am*(T_mass - T_air) + par.G_as*(T_slab - T_air) - loss_air
    + par.f_sol_air*Q_sol + par.f_int_air*Q_int + port_air.Q_flow;
  par.C_mass*der(T_mass) = -par.G_am*(T_mass - T_air) - loss_mass + (1.0 - par.f_sol_air)*Q_sol
    + (1.0 - par.f_int_air)*Q_int;
  par.C_slab*der(T_slab) = -par.G_as*(T_slab - T_air) + Q_fh;
  der(deficit) = noEvent(if T_set > T_air then T_set - T_air else 0.0)/3600.0;
  der(E_loss) = (loss_air + loss_mass)/3.6e6;

  // The unit modulates by steps once a minute: a demand held over the step
  // keeps the ODE smooth between instants.
  when sample(t0, step) then
    demand = min(max((T_set + 0.5*par.FH_band - T_air)/par.FH_band, 0.0), 1.0);
    running = if pre(running) then demand >= par.mod_min else demand >= par.mod_restart;
    fhDemand = if running then demand else 0.0;
  end when;

annotation (
  defaultComponentName="zone",
  Documentation(info="<html>
<p>
A low-energy, massive dwelling heated by floor heating (<code>zone.c</code> of the C plant):
</p>
<pre>
  C_air  der(T_air)  = G_am (T_mass - T_air) + G_as (T_slab - T_air) + UA_air (T_out - T_air)
                       + f_sol_air Q_sol + f_int_air Q_int + Q_tank_loss
  C_mass der(T_mass) = G_am (T_air - T_mass) + UA_mass (T_out - T_mass)
                       + (1 - f_sol_air) Q_sol + (1 - f_int_air) Q_int
  C_slab der(T_slab) = G_as (T_air - T_slab) + Q_fh
  Q_sol = A_sol I_sol
</pre>
<p>
<code>Q_tank_loss</code> enters through <code>port_air</code> (the DHW tank stands inside the heated
volume).  Also <code>der(deficit) = max(T_set - T_air, 0)/3600</code> (K h) and the loss to outdoors
<code>E_loss</code> (kWh).
</p>
<p>
The thermostat is proportional with a band of <code>FH_band</code> centred on the set-point,
<code>demand = clamp((T_set + FH_band/2 - T_air)/FH_band, 0, 1)</code>, evaluated every
<code>step</code> from <code>t0</code>, with the heat pump's modulation limits: a running unit stops
below <code>mod_min</code>, a stopped one restarts at <code>mod_restart</code>.
</p>
</html>"),
  Icon(coordinateSystem(extent={{-100,-100},{100,100}}), graphics={
    Rectangle(extent={{-100,-100},{100,100}}, lineColor={0,0,127}, fillColor={255,255,255}, fillPattern=FillPattern.Solid),
    Polygon(points={{-80,20},{0,80},{80,20},{-80,20}}, lineColor={0,0,0}, fillColor={200,120,90}, fillPattern=FillPattern.Solid),
    Rectangle(extent={{-70,20},{70,-70}}, lineColor={0,0,0}, fillColor={230,230,230}, fillPattern=FillPattern.Solid),
    Rectangle(extent={{-70,-60},{70,-70}}, lineColor={0,0,0}, fillColor={255,120,0}, fillPattern=FillPattern.Solid),
    Line(points={{-60,-65},{-40,-62},{-20,-68},{0,-62},{20,-68},{40,-62},{60,-65}}, color={255,0,0}),
    Text(extent={{-150,-110},{150,-150}}, textColor={0,0,255}, textString="%name")}));
end Zone;
