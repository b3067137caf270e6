within PyCtrl.Examples;
package Neighbourhood "The paper's case study: 33 dwellings with heat pumps, DHW tanks and PV on an LV feeder, controlled in Python"
  // SPDX-License-Identifier: BSD-3-Clause
  // The Modelica twin of the C plant csrc/models/neighborhood, built from
  // components a user can reuse; the example is CaseStudy.

annotation (Documentation(info="<html>
<p>
The neighbourhood of the case study as a Modelica model, controlled by the same Python controllers
(the reference hysteresis, Clock_DHW, VGrid_var, the market-based MPC) as the C plant
<code>neighborhood</code> of <code>pyctrl-sim</code>, with the same measurement and command vectors.
<a href=\"modelica://PyCtrl.Examples.Neighbourhood.CaseStudy\">CaseStudy</a> is the runnable model; its parts are
</p>
<ul>
<li><a href=\"modelica://PyCtrl.Examples.Neighbourhood.Dwelling\">Dwelling</a>: a
<a href=\"modelica://PyCtrl.Examples.Neighbourhood.Zone\">Zone</a> with floor heating and thermostat, a stratified
<a href=\"modelica://PyCtrl.Examples.Neighbourhood.Tank\">Tank</a> with heat exchanger and mixing valve, a
<a href=\"modelica://PyCtrl.Examples.Neighbourhood.HeatPump\">HeatPump</a> with its map
(<a href=\"modelica://PyCtrl.Examples.Neighbourhood.cop\">cop</a>) and a
<a href=\"modelica://PyCtrl.Examples.Neighbourhood.PV\">PV</a> system with the inverter's trip and reconnection;</li>
<li><a href=\"modelica://PyCtrl.Examples.Neighbourhood.Feeder\">Feeder</a>: the algebraic power flow of the IEEE
34-node LV feeder (<a href=\"modelica://PyCtrl.Examples.Neighbourhood.powerFlow\">powerFlow</a>);</li>
<li><a href=\"modelica://PyCtrl.Examples.Neighbourhood.Profiles\">Profiles</a>: the scenario folder's
<code>profiles.csv</code>, read by the MSL's table reader;</li>
<li><a href=\"modelica://PyCtrl.Examples.Neighbourhood.Parameters\">Parameters</a>: the plant's parameters, one
record for all dwellings.</li>
</ul>
<p>
Everything electric is held between the plant's 60 s instants and the controller's samples, so the
feeder is solved only at events.  It needs the Modelica Standard Library 4.1.0.
</p>
</html>"),
  Icon(coordinateSystem(extent={{-100,-100},{100,100}}), graphics={
    Rectangle(extent={{-100,-100},{100,100}}, lineColor={0,0,127}, fillColor={255,255,255},
      fillPattern=FillPattern.Solid, radius=25),
    Polygon(points={{-60,0},{0,60},{60,0},{-60,0}}, lineColor={0,0,0}, fillColor={0,0,160}, fillPattern=FillPattern.Solid),
    Rectangle(extent={{-50,0},{50,-60}}, lineColor={0,0,0}, fillColor={230,230,230}, fillPattern=FillPattern.Solid)}));
end Neighbourhood;
