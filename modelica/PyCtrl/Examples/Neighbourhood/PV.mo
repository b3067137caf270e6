within PyCtrl.Examples.Neighbourhood;
model PV "PV system with its inverter's overvoltage protection: trip above V_trip, off t_off, reconnect and check again"
  // SPDX-License-Identifier: BSD-3-Clause
  // csrc/models/neighborhood/inverter.c (EN 50438 as in the reference).
  // The check needs the feeder solved with every connected inverter
  // producing (pvOnCheck), then the trip decides what the step runs at
  // (pv_on): two outputs, so that a model can solve the feeder in between.
  parameter PyCtrl.Examples.Neighbourhood.Parameters par "Parameters of the plant";
  parameter Real t0(unit="s") = 0 "First instant of the protection";
  parameter Real step(unit="s") = 60.0 "Period of the protection";

  Modelica.Blocks.Interfaces.RealInput P_avail(unit="W") "PV power available (what the inverter injects when connected)"
    annotation (Placement(transformation(extent={{-140,20},{-100,60}})));
  Modelica.Blocks.Interfaces.RealInput V_check(unit="V") "Voltage at the connection with every connected inverter producing"
    annotation (Placement(transformation(extent={{-140,-60},{-100,-20}})));
  Modelica.Blocks.Interfaces.RealOutput P_check(unit="W") = (if onCheck then 1.0 else 0.0)*P_avail
    "Injection before the trip check (after reconnection)"
    annotation (Placement(transformation(extent={{100,50},{120,70}})));
  Modelica.Blocks.Interfaces.RealOutput P_pv(unit="W") = pv_on*P_avail "Power injected (0 while tripped)"
    annotation (Placement(transformation(extent={{100,10},{120,30}})));
  Modelica.Blocks.Interfaces.RealOutput P_curtailed(unit="W") = (1.0 - pv_on)*P_avail "Power lost while tripped"
    annotation (Placement(transformation(extent={{100,-30},{120,-10}})));
  Modelica.Blocks.Interfaces.RealOutput pv_on(unit="1") = if on then 1.0 else 0.0 "1 while connected, 0 while tripped"
    annotation (Placement(transformation(extent={{100,-70},{120,-50}})));

  discrete Boolean onCheck(start=true, fixed=true) "Connected before the check: on, or its off time is over";
  discrete Boolean trip(start=false, fixed=true) "Disconnects at this instant";
  discrete Boolean on(start=true, fixed=true) "Connected for the step";
  discrete Real offUntil(unit="s", start=0, fixed=true) "End of the off time of the last trip";
  discrete Integer trips(start=0, fixed=true) "Disconnections so far, a re-trip at reconnection included";

equation
  // 1. an inverter whose off time is over reconnects (the slack only
  //    absorbs a t_off that is no whole number of steps)
  when sample(t0, step) then
    onCheck = pre(on) or noEvent(time >= pre(offUntil) - 1e-6);
  end when;
  // 2. with the feeder solved for every connected inverter producing, each
  //    one that produces and sees more than V_trip disconnects, all at once
  when sample(t0, step) then
    trip = onCheck and P_avail > 0.0 and V_check > par.V_trip;
    on = onCheck and not trip;
    offUntil = if trip then time + par.t_off else pre(offUntil);
    trips = pre(trips) + (if trip then 1 else 0);
  end when;

annotation (
  defaultComponentName="pv",
  Documentation(info="<html>
<p>
A PV system whose inverter disconnects when the voltage at its connection exceeds
<code>V_trip</code> (253 V), stays off <code>t_off</code> (300 s), then reconnects and checks again
(<code>inverter.c</code> of the C plant).  Every <code>step</code>:
</p>
<ol>
<li>an inverter whose off time is over reconnects (<code>onCheck</code>, injection <code>P_check</code>);</li>
<li>the feeder is solved with those injections and gives <code>V_check</code>;</li>
<li>a connected inverter with PV power available that sees more than <code>V_trip</code> disconnects
(<code>trip</code>); all inverters measure and trip at the same instant.  A reconnecting inverter that
still sees an overvoltage trips again at once, which counts as a new trip.</li>
</ol>
<p>
<code>P_pv</code> is what the step runs at.  At night (no PV power) an inverter has nothing to trip.
</p>
</html>"),
  Icon(coordinateSystem(extent={{-100,-100},{100,100}}), graphics={
    Rectangle(extent={{-100,-100},{100,100}}, lineColor={0,0,127}, fillColor={255,255,255}, fillPattern=FillPattern.Solid),
    Polygon(points={{-80,-40},{-40,60},{60,60},{20,-40},{-80,-40}}, lineColor={0,0,0}, fillColor={0,0,160}, fillPattern=FillPattern.Solid),
    Line(points={{-60,10},{40,10}}, color={255,255,255}),
    Line(points={{-13,60},{-53,-40}}, color={255,255,255}),
    Line(points={{13,60},{-27,-40}}, color={255,255,255}),
    Ellipse(extent={{50,-40},{90,-80}}, lineColor={0,0,0}, fillColor={255,220,0}, fillPattern=FillPattern.Solid),
    Text(extent={{-150,-110},{150,-150}}, textColor={0,0,255}, textString="%name")}));
end PV;
