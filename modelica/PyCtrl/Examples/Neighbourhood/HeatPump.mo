within PyCtrl.Examples.Neighbourhood;
model HeatPump "Modulating air-to-water heat pump: its operating point in both modes, fixed each minute, the DHW command picks one"
  // SPDX-License-Identifier: BSD-3-Clause
  // nbh_hp_operating_point() of csrc/models/neighborhood/heatpump.c: the
  // unit's controller sets the compressor speed once per minute, so the
  // operating point is discrete; which mode applies follows the command at
  // once.
  parameter PyCtrl.Examples.Neighbourhood.Parameters par "Parameters of the plant";
  parameter Real t0(unit="s") = 0 "First instant of the operating point";
  parameter Real step(unit="s") = 60.0 "Period of the operating point";
  constant Real cp(unit="J/(kg.K)") = 4180.0 "Specific heat of water";
  final parameter Real mc(unit="W/K") = par.m_hp*cp "Heat capacity flow through the condenser";
  final parameter Real eps_fh(unit="1") = 1.0 - exp(-par.UA_fh/mc) "Effectiveness of the floor-heating pipes";

  Modelica.Blocks.Interfaces.RealInput T_out(unit="degC") "Outdoor air temperature"
    annotation (Placement(transformation(extent={{-140,60},{-100,100}})));
  Modelica.Blocks.Interfaces.RealInput T_hx(unit="degC") "Warmest layer of the tank's coil"
    annotation (Placement(transformation(extent={{-140,20},{-100,60}})));
  Modelica.Blocks.Interfaces.RealInput T_slab(unit="degC") "Slab temperature"
    annotation (Placement(transformation(extent={{-140,-20},{-100,20}})));
  Modelica.Blocks.Interfaces.RealInput fhDemand(unit="1") "Floor-heating demand, fraction of Q_nom"
    annotation (Placement(transformation(extent={{-140,-60},{-100,-20}})));
  Modelica.Blocks.Interfaces.RealInput dhwCmd(unit="1") "DHW command: >= 0.5 charges the tank, else the floor heating"
    annotation (Placement(transformation(extent={{-140,-100},{-100,-60}})));
  Modelica.Blocks.Interfaces.RealInput dhwCmdPre(unit="1") "pre(dhwCmd): the command the heat flows follow (see the equations)"
    annotation (Placement(transformation(extent={{-20,-20},{20,20}}, rotation=90, origin={0,-120})));
  Modelica.Blocks.Interfaces.RealOutput Q_tank(unit="W") "Heat into the tank's coil"
    annotation (Placement(transformation(extent={{100,60},{120,80}})));
  Modelica.Blocks.Interfaces.RealOutput Q_fh(unit="W") "Heat into the floor heating"
    annotation (Placement(transformation(extent={{100,20},{120,40}})));
  Modelica.Blocks.Interfaces.RealOutput P_el(unit="W") "Electric power in the mode in force"
    annotation (Placement(transformation(extent={{100,-20},{120,0}})));
  Modelica.Blocks.Interfaces.RealOutput COP(unit="1") "COP at the operating point (0 while idle)"
    annotation (Placement(transformation(extent={{100,-60},{120,-40}})));
  Modelica.Blocks.Interfaces.RealOutput T_cond(unit="degC") "Water leaving the condenser in the mode in force"
    annotation (Placement(transformation(extent={{100,-100},{120,-80}})));

  // The command changes only at events: no crossing to watch.  A NaN
  // command reads as floor heating.
  Real dhw(unit="1") = if noEvent(dhwCmd >= 0.5) then 1.0 else 0.0 "1 while charging the tank, else 0";
  Real Q(unit="W") = if noEvent(dhwCmd >= 0.5) then q_dhw else q_fh "Heat output in the mode in force";
  discrete Real T_cond_dhw(unit="degC", start=par.T_cond_min, fixed=true) "Condenser water when charging the tank";
  discrete Real cop_dhw(unit="1", start=1, fixed=true) "COP when charging the tank";
  discrete Real q_dhw(unit="W", start=0, fixed=true) "Heat into the tank when charging (0: tank at its limit)";
  discrete Real P_dhw(unit="W", start=0, fixed=true) "Electric power when charging the tank";
  discrete Real T_cond_fh(unit="degC", start=par.T_cond_min, fixed=true) "Condenser water when serving the floor heating";
  discrete Real cop_fh(unit="1", start=1, fixed=true) "COP when serving the floor heating";
  discrete Real q_fh(unit="W", start=0, fixed=true) "Heat into the floor heating (0: no demand)";
  discrete Real P_fh(unit="W", start=0, fixed=true) "Electric power when serving the floor heating";

equation
  when sample(t0, step) then
    // the water leaves the coil warmer than its warmest layer by the film
    // difference, after cooling by Q/(m c_p) along it
    T_cond_dhw = max(T_hx + par.Q_nom/mc + par.Q_nom/par.UA_hx, par.T_cond_min);
    cop_dhw = cop(T_cond_dhw, T_out);
    q_dhw = if T_cond_dhw < par.T_cond_max then par.Q_nom else 0.0;
    P_dhw = q_dhw/cop_dhw;
    q_fh = fhDemand*par.Q_nom;
    T_cond_fh = max(T_slab + q_fh/(eps_fh*mc), par.T_cond_min);
    cop_fh = cop(T_cond_fh, T_out);
    P_fh = q_fh/cop_fh;
  end when;
  // The heat flows follow dhwCmdPre = pre(dhwCmd): the same value once an
  // event is over (omc iterates until they agree), but omc's sparsity
  // analysis does not follow a pre() back through the controller's call
  // to every dwelling's tank, so the Newton matrix stays one block per
  // dwelling (with dhwCmd it is 571 x 571 with 265 colours).
  Q_tank = (if noEvent(dhwCmdPre >= 0.5) then 1.0 else 0.0)*q_dhw;
  Q_fh = (if noEvent(dhwCmdPre >= 0.5) then 0.0 else 1.0)*q_fh;
  P_el = if noEvent(dhwCmd >= 0.5) then P_dhw else P_fh;
  COP = if noEvent(Q > 0.0) then (if noEvent(dhwCmd >= 0.5) then cop_dhw else cop_fh) else 0.0;
  T_cond = if noEvent(dhwCmd >= 0.5) then T_cond_dhw else T_cond_fh;

annotation (
  defaultComponentName="hp",
  Documentation(info="<html>
<p>
The modulating air-to-water heat pump of a dwelling (<code>heatpump.c</code> of the C plant).  Every
<code>step</code> it fixes its operating point in both modes from the temperatures then; the DHW
command selects which applies.  The water circulates at <code>m_hp</code> through the condenser and
either the tank's coil or the floor-heating pipes; <code>T_cond</code> is the water leaving the
condenser, never below <code>T_cond_min</code>:
</p>
<pre>
  DHW mode: Q = Q_nom into the coil,  T_cond = max(T_hx layers) + Q/(m_hp c_p) + Q/UA_hx,
            no charging once T_cond would reach T_cond_max
  FH mode:  Q = demand Q_nom into the slab,  T_cond = T_slab + Q/(eps_fh m_hp c_p),
            eps_fh = 1 - exp(-UA_fh/(m_hp c_p))
  P_el = Q / COP(T_cond, T_out)
</pre>
<p>
with the map <a href=\"modelica://PyCtrl.Examples.Neighbourhood.cop\">cop</a>.
The heat flows follow <code>dhwCmdPre</code>, which a model connects to <code>pre()</code> of
what it connects to <code>dhwCmd</code> (the value is the same once an event is over; it keeps the
dwellings apart in the integrator's Newton matrix).
<code>P_dhw</code> and <code>P_fh</code>, the power in each mode, let a model tell what the unit would
draw under another command (the measurement before a controller's call).
</p>
</html>"),
  Icon(coordinateSystem(extent={{-100,-100},{100,100}}), graphics={
    Rectangle(extent={{-100,-100},{100,100}}, lineColor={0,0,127}, fillColor={255,255,255}, fillPattern=FillPattern.Solid),
    Rectangle(extent={{-70,60},{70,-60}}, lineColor={0,0,0}, fillColor={230,230,230}, fillPattern=FillPattern.Solid),
    Ellipse(extent={{-50,40},{30,-40}}, lineColor={0,0,0}, fillColor={255,255,255}, fillPattern=FillPattern.Solid),
    Line(points={{-10,40},{-10,-40}}, color={0,0,0}),
    Line(points={{-50,0},{30,0}}, color={0,0,0}),
    Line(points={{40,40},{60,40},{60,-40},{40,-40}}, color={255,0,0}, thickness=0.5),
    Text(extent={{-150,-110},{150,-150}}, textColor={0,0,255}, textString="%name")}));
end HeatPump;
