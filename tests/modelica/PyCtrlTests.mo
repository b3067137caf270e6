within ;
package PyCtrlTests "Models that only the tests use: PyCtrl in OpenModelica beyond the examples"
  // SPDX-License-Identifier: BSD-3-Clause
  // Not part of the PyCtrl package.  tests/test_omc.py compiles each model
  // once and reruns its executable with -overrideFile, which changes the
  // string parameters (targets, settings) without compiling again.  An
  // override value cannot hold a comma, so the settings given that way have
  // one member at most; the defaults here may have several.

  model TwoControllers "Two Python controllers in one model, each with its own handle, period and settings"
    parameter String targetA = "pyctrl_fixtures.omc:Lifecycle" "Target of controller a";
    parameter String settingsA = "{\"log\": \"lifecycle.log\", \"tag\": \"a\"}" "Settings of controller a";
    parameter String targetB = "pyctrl_fixtures.omc:Lifecycle" "Target of controller b";
    parameter String settingsB = "{\"log\": \"lifecycle.log\", \"tag\": \"b\", \"start\": 1000}"
      "Settings of controller b";

    Real x(start=19, fixed=true) "A plant state for the controllers to read: rises by 1 K per 10 s";
    PyCtrl.Blocks.SampledController a(target=targetA, settings=settingsA, nu=1, ny=1, samplePeriod=10)
      "Called every 10 s from t = 0";
    PyCtrl.Blocks.SampledController b(target=targetB, settings=settingsB, nu=1, ny=1, samplePeriod=25, startTime=5)
      "Called every 25 s from t = 5 s";
  equation
    der(x) = 0.1;
    a.u[1] = x;
    b.u[1] = x;
  annotation (experiment(StartTime=0, StopTime=100, Tolerance=1e-8, Interval=5));
  end TwoControllers;

  impure function buildCallFree "Build a controller, call it once and free it: an external object local to a function"
    input String target "Python target";
    input String settings "Settings as a JSON object";
    input Real t "Time of the call";
    input Real u "The one input";
    output Real y "The one output";
  protected
    PyCtrl.Controller ctrl = PyCtrl.Controller(target, settings, 1, 1)
      "Constructed when the function is entered, destructed when it returns";
    Real ys[1] "The controller's outputs";
  algorithm
    ys := PyCtrl.exchange(ctrl, t, {u}, 1);
    y := ys[1];
  end buildCallFree;

  model Rebuilt "A controller constructed, called and destroyed at every sample, beside one that lives the whole run"
    // A simulation executable of omc 1.26.9 constructs the external objects
    // of a model once per process, whatever the initialisation flags; an
    // external object that is a protected component of a function is
    // constructed at each call of the function and destructed when it
    // returns (Modelica Language Specification, section 12.9).  So this is
    // how one process constructs, destroys and constructs again.
    parameter String settings = "{\"log\": \"rebuilt.log\", \"tag\": \"local\"}" "Settings of the controller built at every sample";
    discrete Real y(start=0, fixed=true) "Output of the last call of the rebuilt controller";
    discrete Real n(start=0, fixed=true) "Number of rebuilt controllers so far";
    PyCtrl.Blocks.SampledController kept(target="pyctrl_fixtures.omc:Lifecycle",
      settings="{\"log\": \"rebuilt.log\", \"tag\": \"kept\"}", nu=1, ny=1, samplePeriod=10)
      "Lives for the whole run, across the others' construction and destruction";
  equation
    kept.u[1] = n;
    when sample(0, 10) then
      y = buildCallFree("pyctrl_fixtures.omc:Lifecycle", settings, time, pre(n));
      n = pre(n) + 1;
    end when;
  annotation (experiment(StartTime=0, StopTime=30, Interval=10));
  end Rebuilt;

annotation (uses(PyCtrl(version="0.1.0")));
end PyCtrlTests;
