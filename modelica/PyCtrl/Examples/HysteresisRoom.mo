within PyCtrl.Examples;
model HysteresisRoom "Two-state room whose heater is switched by the Python hysteresis controller"
  // SPDX-License-Identifier: BSD-3-Clause
  // The same room as the C model "room" of pyctrl-sim (same equations,
  // parameter names and defaults; tests/test_modelica.py checks they agree),
  // so the two can be compared sample by sample.
  parameter Real C_a(unit="J/K") = 2.0e6 "Heat capacity of the zone air and furniture";
  parameter Real C_w(unit="J/K") = 2.0e7 "Heat capacity of the wall mass";
  parameter Real R_aw(unit="K/W") = 0.002 "Thermal resistance between zone air and wall";
  parameter Real R_ao(unit="K/W") = 0.02 "Thermal resistance between zone air and outdoors (ventilation and windows)";
  parameter Real R_wo(unit="K/W") = 0.01 "Thermal resistance between wall and outdoors";
  parameter Real Q_h(unit="W") = 3000 "Heater power when on";
  parameter Real T_out_mean(unit="degC") = 5 "Daily mean outdoor temperature";
  parameter Real T_out_amp(unit="K") = 5 "Amplitude of the daily outdoor temperature swing";
  parameter Real t_shift(unit="s") = 32400 "Time shift of the outdoor temperature sine (so that it peaks at 15:00)";
  parameter Real T_a_start(unit="degC") = 18 "Zone air temperature at the start";
  parameter Real T_w_start(unit="degC") = 18 "Wall temperature at the start";

  Real T_a(unit="degC", start=T_a_start, fixed=true) "Zone air temperature (the controller's input)";
  Real T_w(unit="degC", start=T_w_start, fixed=true) "Wall temperature";
  Real T_out(unit="degC") "Outdoor temperature";
  Real Q(unit="W") "Heat flow from the heater to the zone air";
  Real y(unit="1") "Heater command from the controller, 0 (off) or 1 (on)";

  replaceable PyCtrl.Blocks.SampledController con(
    target="pyctrl.controllers:Hysteresis",
    settings="{\"low\": 20, \"high\": 21}",
    nu=1,
    ny=1,
    samplePeriod=900,
    startTime=0) constrainedby PyCtrl.Interfaces.PartialSampledController(nu=1, ny=1)
    "Hysteresis in Python: heater on below 20 degC, off above 21 degC"
    annotation (Placement(transformation(extent={{-10,-10},{10,10}})));

protected
  // Own constant: the package uses no Modelica Standard Library.
  constant Real pi = 3.14159265358979323846 "Ratio of a circle's circumference to its diameter";

equation
  con.u[1] = T_a;
  y = con.y[1];
  C_a*der(T_a) = (T_w - T_a)/R_aw + (T_out - T_a)/R_ao + Q_h*y;
  C_w*der(T_w) = (T_a - T_w)/R_aw + (T_out - T_w)/R_wo;
  T_out = T_out_mean + T_out_amp*sin(2*pi*(time - t_shift)/86400);
  Q = Q_h*y;

annotation (
  experiment(StartTime=0, StopTime=604800, Tolerance=1e-6, Interval=900),
  Documentation(info="<html>
<p>
A single-zone room with two thermal states, the zone air (with furniture)
<code>T_a</code> and the wall mass <code>T_w</code>, under a daily sine of
outdoor temperature, heated by a 3 kW heater that a Python hysteresis controller
(<code>pyctrl.controllers:Hysteresis</code>) switches every 900 s: on when the
air is below 20 degC, off when it is above 21 degC, unchanged in between.
</p>
<pre>
  C_a*der(T_a) = (T_w - T_a)/R_aw + (T_out - T_a)/R_ao + Q_h*y
  C_w*der(T_w) = (T_a - T_w)/R_aw + (T_out - T_w)/R_wo
  T_out = T_out_mean + T_out_amp*sin(2*pi*(time - t_shift)/86400)
</pre>
<p>
The room starts at 18 degC, so the heater is switched on at the first
sample (t = 0) and the air then swings between about 20 and 21 degC.
The same model is the C model <code>room</code> of <code>pyctrl-sim</code>.
</p>
<p>
Simulate it with the script
<code>Resources/Scripts/OpenModelica/HysteresisRoom.mos</code>.
</p>
</html>"),
  Diagram(coordinateSystem(extent={{-100,-100},{100,100}})));
end HysteresisRoom;
