within PyCtrl.Blocks;
block SampledHysteresis "Hysteresis written in Modelica, sampled like SampledController (the twin of pyctrl.controllers.Hysteresis)"
  // SPDX-License-Identifier: BSD-3-Clause
  // The same law as the Python Hysteresis and pyctrl-sim's native:hysteresis,
  // element for element, so that a model can swap the Python controller for
  // it and measure what the coupling costs (pyctrl bench coupling, omc_native).
  extends PyCtrl.Interfaces.PartialSampledController(ny=nu);
  parameter Real low = 20 "Output i switches on when u[i] < low";
  parameter Real high = 21 "Output i switches off when u[i] > high";
  parameter Boolean initial_on = false "State before the first sample";

protected
  discrete Boolean on[nu](each start=initial_on, each fixed=true) "Current on/off states";

equation
  assert(ny == nu, "SampledHysteresis: ny must equal nu (one output per input)");
  when sample(startTime, samplePeriod) then
    for i in 1:nu loop
      // Between low and high (and for NaN) the state is kept.
      on[i] = if u[i] < low then true elseif u[i] > high then false else pre(on[i]);
      y[i] = if on[i] then 1.0 else 0.0;
    end for;
  end when;

annotation (
  defaultComponentName="con",
  Documentation(info="<html>
<p>
At each sample instant, for each input <code>i</code>: output <code>y[i] = 1</code> once
<code>u[i] &lt; low</code>, <code>y[i] = 0</code> once <code>u[i] &gt; high</code>, and unchanged in between.
It is the Modelica form of the Python controller
<code>pyctrl.controllers:Hysteresis</code>, with the same sampling as
<a href=\"modelica://PyCtrl.Blocks.SampledController\">SampledController</a>, so that a model can
replace one by the other.
</p>
</html>"),
  Icon(coordinateSystem(extent={{-100,-100},{100,100}}), graphics={
    Rectangle(extent={{-100,-100},{100,100}}, lineColor={0,0,127}, fillColor={255,255,255},
      fillPattern=FillPattern.Solid),
    Line(points={{-70,-50},{30,-50},{30,50},{70,50}}, color={0,0,127}),
    Line(points={{70,50},{-30,50},{-30,-50}}, color={0,0,127}),
    Text(extent={{-150,150},{150,110}}, textColor={0,0,255}, textString="%name")}));
end SampledHysteresis;
