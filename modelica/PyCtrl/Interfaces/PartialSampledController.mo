within PyCtrl.Interfaces;
partial block PartialSampledController "Interface of a controller sampled at fixed instants, outputs held between samples"
  // SPDX-License-Identifier: BSD-3-Clause
  // The parameters and connectors that a model relies on when it declares
  // "replaceable PyCtrl.Blocks.SampledController con constrainedby
  // PyCtrl.Interfaces.PartialSampledController".
  parameter Integer nu(min=0) "Number of inputs";
  parameter Integer ny(min=0) "Number of outputs";
  parameter Real samplePeriod(unit="s", min=1e-12) "Time between two calls of the controller";
  parameter Real startTime(unit="s") = 0 "Time of the first call";

  input Real u[nu] "Controller inputs"
    annotation (Placement(transformation(extent={{-140,-20},{-100,20}})));
  discrete output Real y[ny](each start=0, each fixed=true) "Controller outputs, held between samples (0 before the first sample)"
    annotation (Placement(transformation(extent={{100,-10},{120,10}})));

annotation (Documentation(info="<html>
<p>
A controller that reads <code>u</code> and sets <code>y</code> at
<code>t = startTime + k*samplePeriod</code>, <code>k = 0, 1, 2, ...</code>,
and holds <code>y</code> in between (<code>y = 0</code> before the first sample).
<a href=\"modelica://PyCtrl.Blocks.SampledController\">PyCtrl.Blocks.SampledController</a>
extends it with a Python controller.
</p>
</html>"));
end PartialSampledController;
