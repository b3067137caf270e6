within PyCtrl;
impure function exchange "Call the Python controller once and return its outputs"
  // SPDX-License-Identifier: BSD-3-Clause
  // impure: each call changes the controller's state (and may have any other
  // side effect the Python code has), so a tool must neither drop, reorder
  // nor repeat calls, nor evaluate this outside the when-clause it is in.
  input PyCtrl.Controller ctrl "Handle of the controller";
  input Real t(unit="s") "Simulation time of this call";
  input Real u[:] "Controller inputs";
  input Integer ny "Number of outputs";
  output Real y[ny] "Controller outputs";
external "C" PyCtrl_exchange(ctrl, t, u, size(u, 1), y, ny)
  annotation (
    Library="pyctrl",
    LibraryDirectory="modelica://PyCtrl/Resources/Library",
    IncludeDirectory="modelica://PyCtrl/Resources/Include",
    Include="#include \"pyctrl_modelica.h\"");
annotation (Documentation(info="<html>
<p>
Passes the time and the inputs <code>u</code> to the controller's
<code>exchange(t, u)</code> method (or to the function <code>f(t, u)</code>)
and returns its <code>ny</code> outputs.
If the Python code raises, or returns something that is not <code>ny</code> finite
numbers, the simulation stops with the error message, which names the target,
the simulation time and the Python traceback.
</p>
<p>
Call it only inside a <code>when</code> clause, as
<a href=\"modelica://PyCtrl.Blocks.SampledController\">PyCtrl.Blocks.SampledController</a> does,
so that it runs exactly once at each sample instant.
</p>
</html>"));
end exchange;
