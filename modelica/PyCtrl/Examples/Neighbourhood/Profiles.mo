within PyCtrl.Examples.Neighbourhood;
model Profiles "Profiles of a scenario folder (profiles.csv of `pyctrl neighborhood scenario`), held over each 60 s step"
  // SPDX-License-Identifier: BSD-3-Clause
  // Read by the MSL's table reader straight from the CSV file the C plant
  // reads (csrc/models/neighborhood/scenario.c), so both see the same
  // doubles.  A row holds over [time, time + step); at each instant the row
  // is picked as the C plant picks it and fetched at the middle of its step,
  // where a table of constant segments returns it exactly.
  parameter String scenario = "" "Scenario folder with profiles.csv, written by `pyctrl neighborhood scenario`";
  parameter Integer n = 33 "Dwellings (columns per per-dwelling quantity)";
  parameter Real step(unit="s") = 60.0 "Profile step";
  final parameter String fileName = profilesFile(scenario) "The profiles file";
  final parameter Real t0(unit="s") = Modelica.Blocks.Tables.Internal.getTable1DAbscissaUmin(table) "Time of the first row";
  final parameter Real t1(unit="s") = Modelica.Blocks.Tables.Internal.getTable1DAbscissaUmax(table) "Time of the last row";
  final parameter Integer nRows = integer((t1 - t0)/step + 0.5) + 1 "Rows of the table";

  discrete Modelica.Blocks.Interfaces.RealOutput T_out(unit="degC", start=0, fixed=true) "Outdoor air temperature"
    annotation (Placement(transformation(extent={{100,70},{120,90}})));
  discrete Modelica.Blocks.Interfaces.RealOutput I_sol(unit="W/m2", start=0, fixed=true) "Irradiance on a south vertical plane (I_sol_s)"
    annotation (Placement(transformation(extent={{100,40},{120,60}})));
  discrete Modelica.Blocks.Interfaces.RealOutput P_pv_avail[n](each unit="W", each start=0, each fixed=true)
    "PV power the inverter would inject if connected"
    annotation (Placement(transformation(extent={{100,10},{120,30}})));
  discrete Modelica.Blocks.Interfaces.RealOutput P_load[n](each unit="W", each start=0, each fixed=true)
    "Household electric power"
    annotation (Placement(transformation(extent={{100,-20},{120,0}})));
  discrete Modelica.Blocks.Interfaces.RealOutput dhw[n](each unit="l/min", each start=0, each fixed=true)
    "Hot water asked at the taps, at T_mix"
    annotation (Placement(transformation(extent={{100,-50},{120,-30}})));
  discrete Modelica.Blocks.Interfaces.RealOutput T_set[n](each unit="degC", each start=0, each fixed=true)
    "Zone set-point"
    annotation (Placement(transformation(extent={{100,-80},{120,-60}})));
  discrete Modelica.Blocks.Interfaces.RealOutput Q_int[n](each unit="W", each start=0, each fixed=true)
    "Internal gains (occupants, appliances)"
    annotation (Placement(transformation(extent={{100,-110},{120,-90}})));
  discrete Integer row(start=0, fixed=true) "Row in force, 0 = first";

protected
  parameter Modelica.Blocks.Types.ExternalCombiTable1D table = Modelica.Blocks.Types.ExternalCombiTable1D(
    "profiles", fileName, [0, 0; 1, 0], 2:(3 + 5*n), Modelica.Blocks.Types.Smoothness.ConstantSegments,
    Modelica.Blocks.Types.Extrapolation.HoldLastPoint, false, ",", 1) "Columns 2.. of profiles.csv (the header line skipped)";

equation
  when sample(t0, step) then
    // the C plant's row: floor((t - start)/step + 1e-9), the last one past the end
    row = min(max(integer(floor((time - t0)/step + 1e-9)), 0), nRows - 1);
    T_out = Modelica.Blocks.Tables.Internal.getTable1DValueNoDer(table, 1, t0 + (row + 0.5)*step);
    I_sol = Modelica.Blocks.Tables.Internal.getTable1DValueNoDer(table, 2, t0 + (row + 0.5)*step);
    P_pv_avail = {Modelica.Blocks.Tables.Internal.getTable1DValueNoDer(table, 2 + k, t0 + (row + 0.5)*step) for k in 1:n};
    P_load = {Modelica.Blocks.Tables.Internal.getTable1DValueNoDer(table, 2 + n + k, t0 + (row + 0.5)*step) for k in 1:n};
    dhw = {Modelica.Blocks.Tables.Internal.getTable1DValueNoDer(table, 2 + 2*n + k, t0 + (row + 0.5)*step) for k in 1:n};
    T_set = {Modelica.Blocks.Tables.Internal.getTable1DValueNoDer(table, 2 + 3*n + k, t0 + (row + 0.5)*step) for k in 1:n};
    Q_int = {Modelica.Blocks.Tables.Internal.getTable1DValueNoDer(table, 2 + 4*n + k, t0 + (row + 0.5)*step) for k in 1:n};
  end when;

annotation (
  defaultComponentName="prof",
  Documentation(info="<html>
<p>
The profiles of a scenario folder as the C plant reads them: <code>profiles.csv</code> with the header
<code>time,T_out,I_sol_s,P_pv_avail[1..n],P_load[1..n],dhw[1..n],T_set[1..n],Q_int[1..n]</code> and one
row per <code>step</code> (60 s), each holding over <code>[time, time + step)</code>.  Make a folder with
</p>
<pre>  pyctrl neighborhood scenario --period winter --seed 0 --output DIR</pre>
<p>
The file is read by the MSL's <code>ExternalCombiTable1D</code> (CSV, one header line).  At each instant
<code>t0 + k step</code> the outputs take row <code>floor((t - t0)/step)</code>, the last row beyond the
end, as in the C plant.  <code>t0</code> and the number of rows come from the file's time column; the
simulation should run from <code>t0</code> to at most <code>t0 + nRows step</code> (the folder's
<code>scenario.json</code> start and stop).
</p>
</html>"),
  Icon(coordinateSystem(extent={{-100,-100},{100,100}}), graphics={
    Rectangle(extent={{-100,-100},{100,100}}, lineColor={0,0,127}, fillColor={255,255,255}, fillPattern=FillPattern.Solid),
    Rectangle(extent={{-70,60},{70,-60}}, lineColor={0,0,0}, fillColor={245,245,245}, fillPattern=FillPattern.Solid),
    Line(points={{-70,30},{70,30}}, color={0,0,0}),
    Line(points={{-70,0},{70,0}}, color={0,0,0}),
    Line(points={{-70,-30},{70,-30}}, color={0,0,0}),
    Line(points={{-20,60},{-20,-60}}, color={0,0,0}),
    Text(extent={{-90,95},{90,65}}, textColor={0,0,127}, textString="csv"),
    Text(extent={{-150,-110},{150,-150}}, textColor={0,0,255}, textString="%name")}));
end Profiles;
