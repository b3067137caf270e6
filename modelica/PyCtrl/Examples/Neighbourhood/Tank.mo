within PyCtrl.Examples.Neighbourhood;
model Tank "Stratified DHW tank: layers with conduction, buoyancy, draw-off through a mixing valve and an internal heat exchanger"
  // SPDX-License-Identifier: BSD-3-Clause
  // csrc/models/neighborhood/tank.c (its header says why the coil sits in
  // the lower half and why the valve is set once a minute), plus the cold
  // draw count of model.c.
  parameter PyCtrl.Examples.Neighbourhood.Parameters par "Parameters of the plant";
  parameter Real t0(unit="s") = 0 "First instant of the mixing valve";
  parameter Real step(unit="s") = 60.0 "Period of the mixing valve";
  constant Integer nLayers = 10 "Layers, 1 = top";
  constant Integer sensorBottom = 8 "Layer of the bottom sensor";
  constant Real cp(unit="J/(kg.K)") = 4180.0 "Specific heat of water";
  constant Real rho(unit="kg/m3") = 1000.0 "Density of water (converts the taps' l/min)";
  final parameter Integer hxFirst = integer(par.hx_first) "Top layer of the heat exchanger";
  final parameter Real C_layer(unit="J/K") = rho*cp*par.V_tank/nLayers "Heat capacity of a layer";
  final parameter Real G_cond(unit="W/K") = par.k_water*(par.V_tank/par.H_tank)/(par.H_tank/nLayers)
    "Conduction between neighbouring layers, k A / dz";
  final parameter Real G_mix(unit="W/K") = par.K_mix*nLayers^1.5 "Buoyancy conductance when a layer is warmer than the one above";
  final parameter Real UA_layer(unit="W/K") = par.UA_tank/nLayers "Loss coefficient of a layer";

  Modelica.Blocks.Interfaces.RealInput dhw(unit="l/min") "Hot water asked at the taps, at T_mix"
    annotation (Placement(transformation(extent={{-140,20},{-100,60}})));
  Modelica.Blocks.Interfaces.RealInput Q_hx(unit="W") "Heat from the heat pump into the coil"
    annotation (Placement(transformation(extent={{-140,-60},{-100,-20}})));
  Modelica.Thermal.HeatTransfer.Interfaces.HeatPort_a port_amb "Room the tank stands in (its losses leave here)"
    annotation (Placement(transformation(extent={{-10,90},{10,110}})));
  Modelica.Blocks.Interfaces.RealOutput T_top(unit="degC") = T[1] "Temperature at the top sensor (layer 1)"
    annotation (Placement(transformation(extent={{100,50},{120,70}})));
  Modelica.Blocks.Interfaces.RealOutput T_bottom(unit="degC") = T[sensorBottom] "Temperature at the bottom sensor (layer 8)"
    annotation (Placement(transformation(extent={{100,10},{120,30}})));
  Modelica.Blocks.Interfaces.RealOutput T_hx(unit="degC") = noEvent(max(T[hxFirst:nLayers])) "Warmest layer of the heat exchanger"
    annotation (Placement(transformation(extent={{100,-30},{120,-10}})));

  Real T[nLayers](each unit="degC", each start=par.T_tank_start, each fixed=true) "Layer temperatures, 1 = top";
  Real E_loss(unit="kWh", start=0, fixed=true) "Heat loss into the room since the start";
  Real E_draw(unit="kWh", start=0, fixed=true) "Heat drawn at the taps (above cold water) since the start";
  Real mc(unit="W/K") = rho*dhw/60000.0*hotFraction*cp "Heat capacity flow of the hot water drawn";
  Real E(unit="kWh") = sum(T .- par.T_cold)*C_layer/3.6e6 "Heat stored above cold water";
  discrete Real hotFraction(unit="1", start=1, fixed=true) "Hot-water fraction of the mixing valve, held over the step";
  discrete Boolean drawActive(start=false, fixed=true) "Taps open in this step";
  discrete Boolean drawCold(start=false, fixed=true) "The current draw was delivered below T_mix at one of its instants";
  discrete Integer coldDraws(start=0, fixed=true) "Draw events delivered below T_mix so far";
protected
  Real q_layer[nLayers](each unit="W") "Heat into each layer";
  discrete Boolean newCold(start=false, fixed=true) "A draw becomes cold at this instant";

equation
  for i in 1:nLayers loop
    q_layer[i] = UA_layer*(port_amb.T - T[i]) + mc*((if i < nLayers then T[i + 1] else par.T_cold) - T[i])
      + (if i > 1 then G_cond*(T[i - 1] - T[i]) - G_mix*noEvent(max(T[i] - T[i - 1], 0.0)) else 0.0)
      + (if i < nLayers then G_cond*(T[i + 1] - T[i]) + G_mix*noEvent(max(T[i + 1] - T[i], 0.0)) else 0.0)
      + (if i >= hxFirst then Q_hx/(nLayers - hxFirst + 1) else 0.0);
    C_layer*der(T[i]) = q_layer[i];
  end for;
  // into the tank through the port: minus the loss
  port_amb.Q_flow = UA_layer*sum(port_amb.T .- T);
  der(E_loss) = -port_amb.Q_flow/3.6e6;
  der(E_draw) = mc*(T[1] - par.T_cold)/3.6e6;

  when sample(t0, step) then
    // the valve mixes to T_mix; below it all hot, delivered cold
    hotFraction = if T[1] - par.T_cold > par.T_mix - par.T_cold then (par.T_mix - par.T_cold)/(T[1] - par.T_cold) else 1.0;
    drawActive = dhw > 0.0;
    newCold = (pre(drawActive) or drawActive) and not pre(drawCold) and T[1] < par.T_mix;
    drawCold = drawActive and (pre(drawCold) or newCold);
    coldDraws = pre(coldDraws) + (if newCold then 1 else 0);
  end when;

annotation (
  defaultComponentName="tank",
  Documentation(info="<html>
<p>
A one-dimensional stratified tank of <code>nLayers</code> equal layers numbered from the top
(<code>tank.c</code> of the C plant, after IDEAS' StorageTank):
</p>
<pre>
  C_l der(T_i) = G_c (T_i-1 - T_i) + G_c (T_i+1 - T_i)        conduction, k A / dz
               + UA/n (T_room - T_i)                          losses, through port_amb
               + m_hot c_p (T_i+1 - T_i)                      draw-off, plug flow upwards, T_n+1 = T_cold
               + Q_mix,i - Q_mix,i-1                          buoyancy
               + Q_hx / n_hx  for the layers hx_first..n      the heat pump's coil
  Q_mix,i = K_mix n^1.5 max(T_i+1 - T_i, 0)
</pre>
<p>
The taps ask <code>dhw</code> l/min at <code>T_mix</code> through a thermostatic mixing valve whose
hot fraction <code>f = (T_mix - T_cold)/(T_top - T_cold)</code> (1 when the top is below
<code>T_mix</code>) is set every <code>step</code> from the top temperature then and held, so
<code>m_hot = rho dhw/60000 f</code>.  <code>E_draw</code> integrates <code>m_hot c_p (T_top -
T_cold)</code> and <code>E_loss</code> the loss, so the tank's balance is exact.
</p>
<p>
<code>coldDraws</code> counts draw events (consecutive steps with the taps open) whose top temperature
is below <code>T_mix</code> at one of their instants, each event once.  The buoyancy terms are written
with <code>noEvent</code>: they are continuous, and the C plant has no events there either.
</p>
</html>"),
  Icon(coordinateSystem(extent={{-100,-100},{100,100}}), graphics={
    Rectangle(extent={{-100,-100},{100,100}}, lineColor={0,0,127}, fillColor={255,255,255}, fillPattern=FillPattern.Solid),
    Rectangle(extent={{-40,80},{40,-80}}, lineColor={0,0,0}, fillColor={255,0,0}, fillPattern=FillPattern.VerticalCylinder, radius=20),
    Rectangle(extent={{-40,0},{40,-80}}, lineColor={0,0,0}, fillColor={0,0,255}, fillPattern=FillPattern.VerticalCylinder, radius=20),
    Line(points={{-30,-20},{30,-30},{-30,-40},{30,-50},{-30,-60}}, color={255,255,255}, thickness=0.5),
    Text(extent={{-150,-110},{150,-150}}, textColor={0,0,255}, textString="%name")}));
end Tank;
