within PyCtrl;
class Controller "Handle of one live Python controller (external object)"
  // SPDX-License-Identifier: BSD-3-Clause
  // The constructor runs once, before the simulation is initialised, and the
  // destructor once at its end (also after a failure), so the Python object
  // keeps its state between samples for the whole run.
  extends ExternalObject;

  impure function constructor "Build the Python controller; fails the simulation with the Python error"
    input String target "Python target, \"package.module:Name\" or a registered name such as \"hysteresis\"";
    input String settings "Settings as a JSON object, passed to the controller as keyword arguments";
    input Integer nu "Number of inputs of each exchange";
    input Integer ny "Number of outputs of each exchange";
    output Controller ctrl "Handle of the new controller";
  external "C" ctrl = PyCtrl_new(target, settings, nu, ny)
    annotation (
      Library="pyctrl",
      LibraryDirectory="modelica://PyCtrl/Resources/Library",
      IncludeDirectory="modelica://PyCtrl/Resources/Include",
      Include="#include \"pyctrl_modelica.h\"");
    annotation (Documentation(info="<html>
<p>
Imports the Python target, instantiates it with the settings and keeps it.
If that fails (unknown module, bad settings, wrong number of inputs or outputs)
the simulation stops with the Python error message and its traceback.
</p>
</html>"));
  end constructor;

  impure function destructor "Close the Python controller and free its handle"
    input Controller ctrl "Handle to free";
  external "C" PyCtrl_free(ctrl)
    annotation (
      Library="pyctrl",
      LibraryDirectory="modelica://PyCtrl/Resources/Library",
      IncludeDirectory="modelica://PyCtrl/Resources/Include",
      Include="#include \"pyctrl_modelica.h\"");
    annotation (Documentation(info="<html>
<p>
Calls the controller's <code>close()</code> method, if it has one, and frees the handle.
The embedded interpreter stays alive for the rest of the process.
</p>
</html>"));
  end destructor;

annotation (Documentation(info="<html>
<p>
External object that holds one Python controller for the whole simulation.
Declare it as
</p>
<pre>
  PyCtrl.Controller ctrl = PyCtrl.Controller(target, settings, nu, ny);
</pre>
<p>
and call <a href=\"modelica://PyCtrl.exchange\">PyCtrl.exchange</a> with it.
<a href=\"modelica://PyCtrl.Blocks.SampledController\">PyCtrl.Blocks.SampledController</a>
does both for you.
</p>
</html>"));
end Controller;
