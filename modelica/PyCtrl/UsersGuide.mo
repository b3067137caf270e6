within PyCtrl;
package UsersGuide "User's Guide"
  // SPDX-License-Identifier: BSD-3-Clause
  // Documentation only: how to install PyCtrl, load it in OpenModelica and
  // write the targets and settings that SampledController takes.

annotation (preferredView="info",
  Icon(coordinateSystem(extent={{-100,-100},{100,100}}), graphics={
    Ellipse(extent={{-100,-100},{100,100}}, lineColor={0,0,127}, fillColor={255,255,255},
      fillPattern=FillPattern.Solid),
    Text(extent={{-40,80},{40,-80}}, textColor={0,0,127}, textString="i")}),
Documentation(info="<html>
<h4>What PyCtrl does</h4>
<p>
PyCtrl calls a controller written in Python from a Modelica simulation.
The C library <code>libpyctrl</code> starts one embedded CPython interpreter per
simulation process, builds the controller once when the simulation starts and keeps
it in memory behind the external object
<a href=\"modelica://PyCtrl.Controller\">PyCtrl.Controller</a>.
At each sample instant
<a href=\"modelica://PyCtrl.Blocks.SampledController\">PyCtrl.Blocks.SampledController</a>
passes the time and its inputs to the controller and holds what it returns.
No process is started and no file or socket is used per sample.
</p>

<h4>Installation</h4>
<p>
Install the Python package, with its compiled library and this Modelica package,
into the Python environment (a venv, say) whose packages the controllers need:
</p>
<pre>
  python -m venv ~/venvs/ctrl
  ~/venvs/ctrl/bin/pip install pyctrl        (or: pip install . in a source checkout)
</pre>
<p>
Then ask it where everything is:
</p>
<pre>
  ~/venvs/ctrl/bin/pyctrl info
</pre>
<p>
prints JSON with the version, the path of <code>libpyctrl.so</code>, the include
directory, the path of this package's <code>package.mo</code>, and the Python
executable and prefix that the embedded interpreter uses.
The installed package is
<code>&lt;site-packages&gt;/pyctrl/modelica/PyCtrl</code>, with
<code>libpyctrl.so</code> in <code>Resources/Library/linux64</code> and the headers
<code>pyctrl.h</code> and <code>pyctrl_modelica.h</code> in
<code>Resources/Include</code>, where the external functions' annotations look for them.
</p>

<h4>Use from OpenModelica</h4>
<p>
Load the package by its path, as printed by <code>pyctrl info</code>:
</p>
<pre>
  loadFile(\"/home/me/venvs/ctrl/lib/python3.11/site-packages/pyctrl/modelica/PyCtrl/package.mo\");
  simulate(PyCtrl.Examples.HysteresisRoom);
</pre>
<p>
or, in OMEdit, <em>File &gt; Open Model/Library File(s)</em> and pick that
<code>package.mo</code>.
Each example has a script in <code>PyCtrl/Resources/Scripts/OpenModelica</code>
that does this; run it from that folder, for example
<code>omc HysteresisRoom.mos</code>.
The core of PyCtrl (<code>Controller</code>, <code>exchange</code>, <code>Blocks</code>)
and <code>Examples.HysteresisRoom</code> need no other Modelica library; the building
examples use the Modelica Standard Library 4.1.0 to read their weather files, and
OpenModelica loads it by itself through the package's <code>uses</code> annotation
(omc finds it through the environment variable <code>OPENMODELICALIBRARY</code>).
</p>
<p>
<code>libpyctrl.so</code> is linked against the <code>libpython</code> of the
environment it was built in and records that library's directory in its run path,
so the simulation executable that OpenModelica builds finds the interpreter by
itself: no <code>LD_PRELOAD</code> and no <code>LD_LIBRARY_PATH</code> are needed.
The embedded interpreter uses that environment's packages (the one
<code>pyctrl info</code> reports); to use another environment of the same Python version, set the environment variable
<code>PYCTRL_PYTHON</code> to its Python executable before simulating.
Your own controller modules must be importable there: install them into that
environment, or put their folder on <code>PYTHONPATH</code>.
</p>

<h4>Targets</h4>
<p>
The parameter <code>target</code> names the controller:
</p>
<ul>
<li><code>\"package.module:Name\"</code> with <code>Name</code> a class: it is
instantiated once with the settings as keyword arguments, and its method
<code>exchange(t, u)</code> is called at each sample. Deriving it from
<code>pyctrl.Controller</code> is recommended; an optional <code>close()</code>
method is called when the simulation ends.</li>
<li><code>\"package.module:f\"</code> with <code>f</code> a plain function: it is
called as <code>f(t, u)</code> at each sample.</li>
<li>a registered name, such as <code>\"hysteresis\"</code>: a controller that a
Python package registers under the entry-point group
<code>pyctrl.controllers</code>.</li>
</ul>
<p>
<code>u</code> is a read-only NumPy array of the <code>nu</code> inputs and
<code>t</code> the simulation time in seconds. The call must return <code>ny</code>
finite numbers (a NumPy array, list or tuple).
</p>

<h4>Settings</h4>
<p>
The parameter <code>settings</code> is a JSON object as text, for example
<code>\"{\\\"low\\\": 20, \\\"high\\\": 21}\"</code> (in Modelica source the quotes
inside the string are written <code>\\\"</code>). Its members become the keyword
arguments of the controller's class; <code>\"{}\"</code> (the default) passes none.
Text that is not a JSON object stops the simulation with an error naming the position
of the mistake.
</p>
<p>
<code>target</code> and <code>settings</code> are ordinary string parameters, so the
simulation executable that OpenModelica built can be run again with other values
without compiling, for example with a file of <code>name=value</code> lines:
<code>./HysteresisRoom -overrideFile=new.txt</code>, where <code>new.txt</code> holds
<code>con.settings={\"low\": 19}</code>.
OpenModelica 1.26.9 splits <code>-override</code> and <code>-overrideFile</code> values at
commas, so settings given this way can have one member only; for more, change the
model's parameter and simulate again.
</p>

<h4>When the controller is called</h4>
<p>
As for any <code>when sample(startTime, samplePeriod)</code>: at
<code>t = startTime + k*samplePeriod</code>, <code>k = 0, 1, 2, ...</code>, up to and
including the stop time, so the first call is at <code>startTime</code>. Each call sees
the model's inputs at that instant. The outputs are held constant until the next call;
before the first call they are 0. The sample instants are time events, so the solver
stops exactly there and restarts after the outputs jump.
The controller is called exactly once per instant
(<a href=\"modelica://PyCtrl.exchange\">PyCtrl.exchange</a> is an impure function).
</p>

<h4>Errors</h4>
<p>
If the controller cannot be built (module not found, no such class, bad settings,
wrong numbers of inputs or outputs) or one of its calls raises or returns something
unusable, the simulation stops with an error that names the target, the simulation
time and carries the Python exception with its traceback, prefixed with
<code>PyCtrl.Controller:</code> for a construction failure or
<code>PyCtrl.exchange:</code> for a failed call.
The simulation executable prints it on its standard output, so in OpenModelica it is in
the <code>messages</code> field of the record that <code>simulate()</code> returns, not in
<code>getErrorString()</code> (which holds only the compiler's messages). In a script:
</p>
<pre>
  r := simulate(PyCtrl.Examples.HysteresisRoom);
  r.messages;
</pre>
<p>
(<code>r.resultFile</code> is then the empty string). In OMEdit, look in the simulation
output window. What the controller prints to standard output appears there too.
</p>
<p>
If the environment variable <code>PYCTRL_PYTHON</code> is set to a path that does not
exist or is not an executable, the simulation stops at the construction of the first
controller with an error that names the variable and its value.
</p>

<h4>Lifetime, freeing and reconstruction</h4>
<p>
Each instance of <code>SampledController</code> owns one controller. It is built once,
when the simulation starts (before initialisation), and freed once when the simulation
ends, normally or after an error: its <code>close()</code> method is called then.
So its state (integrators, counters, open files) lasts exactly one simulation run.
A new simulation, also a re-simulation in OMEdit, runs a new process and builds a new
controller from the current parameter values; nothing is carried over between runs.
A <code>PyCtrl.Controller</code> that is a protected component of a function is built
each time the function is called and freed when it returns, so one process may build,
free and build controllers again; they all share the process's one interpreter.
The interpreter itself is started once per process and never shut down, so a
controller must not rely on interpreter shutdown for cleanup: use <code>close()</code>.
</p>
</html>"));
end UsersGuide;
