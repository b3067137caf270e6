within PyCtrl.Blocks;
block SampledController "Python controller called at fixed sample instants, outputs held between samples"
  // SPDX-License-Identifier: BSD-3-Clause
  // Sampled like a digital controller: the when-clause makes the call an
  // event at each sample, so the solver stops there, the controller sees the
  // plant at that instant, and its outputs stay constant until the next one.
  parameter String target "Python target, \"package.module:Name\" or a registered name such as \"hysteresis\"";
  parameter String settings = "{}" "Settings as a JSON object, passed to the controller as keyword arguments";
  extends PyCtrl.Interfaces.PartialSampledController;

protected
  PyCtrl.Controller ctrl = PyCtrl.Controller(target, settings, nu, ny) "Handle of the live Python controller";

equation
  when sample(startTime, samplePeriod) then
    y = PyCtrl.exchange(ctrl, time, u, ny);
  end when;

annotation (
  defaultComponentName="con",
  Documentation(info="<html>
<p>
Calls the Python controller <code>target</code> at
<code>t = startTime + k*samplePeriod</code>, <code>k = 0, 1, 2, ...</code>
(the first call is at <code>startTime</code>), with the time and the inputs <code>u</code> at
that instant, and holds the outputs <code>y</code> constant until the next call.
Before the first call <code>y = 0</code>.
</p>
<p>
The controller is built once, when the simulation starts, with
<code>settings</code> (a JSON object) as keyword arguments, and kept alive until
the simulation ends, so it may keep state between calls.
Each instance of this block has its own controller.
</p>
<p>
See the <a href=\"modelica://PyCtrl.UsersGuide\">User's Guide</a> for the targets,
the settings and how errors appear.
</p>
</html>"),
  Icon(coordinateSystem(extent={{-100,-100},{100,100}}), graphics={
    Rectangle(extent={{-100,-100},{100,100}}, lineColor={0,0,127}, fillColor={255,255,255},
      fillPattern=FillPattern.Solid),
    Line(points={{-80,-60},{-40,-60},{-40,-10},{0,-10},{0,30},{40,30},{40,0},{80,0}}, color={0,0,127}),
    Text(extent={{-90,90},{90,50}}, textColor={0,0,127}, textString="Python"),
    Text(extent={{-150,150},{150,110}}, textColor={0,0,255}, textString="%name"),
    Text(extent={{-90,-70},{90,-95}}, textColor={0,0,0}, textString="%samplePeriod s")}));
end SampledController;
