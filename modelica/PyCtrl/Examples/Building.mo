within PyCtrl.Examples;
model Building "Three-zone building with 150 thermal states and an ideal heater per zone, switched by the Python hysteresis"
  // SPDX-License-Identifier: BSD-3-Clause
  // The Modelica twin of the C model "building" of pyctrl-sim
  // (csrc/models/building/model.c): same parameters, equations and weather,
  // so the two can be compared sample by sample (tests/test_omc_twins.py).
  extends PyCtrl.Examples.BaseClasses.PartialThreeZoneBuilding;
  parameter Real samplePeriod(unit="s") = 900 "Time between two calls of the controller";

  replaceable PyCtrl.Blocks.SampledController con(
    target="pyctrl.controllers:Hysteresis",
    settings="{\"low\": 20, \"high\": 21}",
    nu=3,
    ny=3,
    samplePeriod=samplePeriod) constrainedby PyCtrl.Interfaces.PartialSampledController(
    nu=3, ny=3, samplePeriod=samplePeriod)
    "Hysteresis in Python per zone: heater on below 20 degC, off above 21 degC"
    annotation (Placement(transformation(extent={{-10,50},{10,70}})));

  Real y1(unit="1") = con.y[1] "Heater command zone 1 (0..1, held between samples)";
  Real y2(unit="1") = con.y[2] "Heater command zone 2 (0..1, held between samples)";
  Real y3(unit="1") = con.y[3] "Heater command zone 3 (0..1, held between samples)";
  Real Q1(unit="W") = Q_zone[1] "Heat delivered to zone 1";
  Real Q2(unit="W") = Q_zone[2] "Heat delivered to zone 2";
  Real Q3(unit="W") = Q_zone[3] "Heat delivered to zone 3";
  Real E_heat(unit="kWh", start=0, fixed=true) "Heat delivered by the three heaters since the start";
  Real U(unit="kWh") = U_building "Heat stored in the model, sum of C*T (relative to 0 degC)";

equation
  con.u = {T1, T2, T3};
  // A heater cannot give more than its rating, nor cool.
  Q_zone = {min(max(con.y[z], 0), 1)*Q_nom for z in 1:3};
  Q_plant_loss = 0;
  der(E_heat) = (Q_zone[1] + Q_zone[2] + Q_zone[3])/3.6e6;

annotation (
  experiment(StartTime=0, StopTime=604800, Tolerance=1e-6, Interval=900),
  Documentation(info="<html>
<p>
The three-zone building of
<a href=\"modelica://PyCtrl.Examples.BaseClasses.PartialThreeZoneBuilding\">PartialThreeZoneBuilding</a>
(150 thermal states) with an ideal heater in each zone,
</p>
<pre>
  Q_z = clamp(y_z, 0, 1) * Q_nom             heat into zone z's air, W
  der(E_heat) = (Q_1 + Q_2 + Q_3) / 3.6e6     kWh
</pre>
<p>
switched every <code>samplePeriod</code> by the Python hysteresis <code>pyctrl.controllers:Hysteresis</code>
(on below 20 degC, off above 21 degC) on the three zone air temperatures <code>T1, T2, T3</code>; the commands
are <code>y1, y2, y3</code>.  153 states in all, as the C model <code>building</code> of <code>pyctrl-sim</code>,
of which this is the twin: same parameter names and defaults, equations and weather (see
<code>tests/test_omc_twins.py</code> for the sample-by-sample comparison).
</p>
<p>
<code>weatherFile</code> is a TMY3 <code>.mos</code> file (e.g. from <code>pyctrl.weather.write_mos</code>);
the default <code>\"\"</code> is the analytic weather of the C model.  To run the same model with the hysteresis
written in Modelica:
</p>
<pre>
  model B
    extends PyCtrl.Examples.Building(redeclare PyCtrl.Blocks.SampledHysteresis con(
      nu=3, ny=3, samplePeriod=samplePeriod, low=20, high=21));
  end B;
</pre>
<p>
Simulate it with <code>Resources/Scripts/OpenModelica/Building.mos</code>.  It needs the Modelica Standard
Library 4.1.0 (for the weather table).
</p>
</html>"),
  Icon(coordinateSystem(extent={{-100,-100},{100,100}}), graphics={
    Rectangle(extent={{-100,-100},{100,100}}, lineColor={0,0,127}, fillColor={255,255,255},
      fillPattern=FillPattern.Solid, radius=25),
    Rectangle(extent={{-80,30},{-30,-60}}, lineColor={0,0,0}, fillColor={230,230,230}, fillPattern=FillPattern.Solid),
    Rectangle(extent={{-30,30},{20,-60}}, lineColor={0,0,0}, fillColor={230,230,230}, fillPattern=FillPattern.Solid),
    Rectangle(extent={{20,30},{70,-60}}, lineColor={0,0,0}, fillColor={230,230,230}, fillPattern=FillPattern.Solid),
    Rectangle(extent={{-85,40},{75,30}}, lineColor={0,0,0}, fillColor={200,120,90}, fillPattern=FillPattern.Solid),
    Text(extent={{-60,90},{60,55}}, textColor={0,0,127}, textString="Py")}),
  Diagram(coordinateSystem(extent={{-100,-100},{100,100}})));
end Building;
