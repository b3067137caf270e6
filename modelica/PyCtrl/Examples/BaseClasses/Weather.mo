within PyCtrl.Examples.BaseClasses;
model Weather "Weather from a TMY3 .mos file or the analytic default, sun position and irradiance on planes"
  // SPDX-License-Identifier: BSD-3-Clause
  // The weather of csrc/models/weather.h: the same time base, interpolation,
  // radiation placement and periodic wrap, so that a twin and its C model
  // see the same outdoor conditions at every instant.
  parameter String fileName = "" "TMY3 .mos weather file; empty: the analytic default";
  parameter Real latitude(unit="deg") = 50.8 "Latitude for the default weather (a file gives its own)";
  parameter Real longitude(unit="deg") = 4.36 "Longitude for the default weather (east positive)";
  parameter Real time_zone(unit="h") = 1.0 "Time zone of local standard time for the default weather";
  parameter Real T_mean(unit="degC") = 10.5 "Default weather: yearly mean outdoor temperature";
  parameter Real T_year_amp(unit="K") = 7.0 "Default weather: seasonal amplitude (coldest Jan 15)";
  parameter Real T_day_amp(unit="K") = 3.0 "Default weather: daily amplitude (warmest 15:00)";
  parameter Real clearness(unit="1") = 0.55 "Default weather: fraction of the clear-sky beam that passes";
  parameter Integer nSurf = 0 "Number of planes to compute the irradiance on";
  parameter Real tilt[nSurf](each unit="deg") = fill(0, nSurf) "Tilt of each plane from horizontal (90: vertical)";
  parameter Real azimuth[nSurf](each unit="deg") = fill(0, nSurf)
    "Azimuth of each plane's outward normal: 0 south, 90 west, -90 east, 180 north";
  parameter Real albedo(unit="1") = 0.2 "Ground reflectance for the irradiance on the planes";
  final parameter Boolean useFile = Modelica.Utilities.Strings.length(fileName) > 0 "Read the weather from fileName";

  Real T_dry(unit="degC") "Outdoor dry-bulb temperature";
  Real GHI(unit="W/m2") "Global horizontal irradiance";
  Real DNI(unit="W/m2") "Direct normal irradiance";
  Real DHI(unit="W/m2") "Diffuse horizontal irradiance";
  Real sun[3] "Unit vector towards the sun (east, north, up)";
  Real I[nSurf](each unit="W/m2") "Irradiance on each plane";

protected
  parameter Real header[4] = if useFile then readTMY3Header(fileName) else {2, latitude, longitude, time_zone}
    "Rows, latitude, longitude, time zone";
  parameter Integer nRows = integer(header[1] + 0.5) "Rows of the table";
  parameter Real lat(unit="deg") = header[2] "Latitude of the site";
  parameter Real lon(unit="deg") = header[3] "Longitude of the site";
  parameter Real tz(unit="h") = header[4] "Time zone of the site";
  // Without a file the table is a stub that is never read.
  parameter Modelica.Blocks.Types.ExternalCombiTable1D table = Modelica.Blocks.Types.ExternalCombiTable1D(
    if useFile then "tab1" else "NoName", if useFile then fileName else "NoName",
    [[0; 1], zeros(2, 10)], {2, 9, 10, 11}, Modelica.Blocks.Types.Smoothness.ConstantSegments,
    Modelica.Blocks.Types.Extrapolation.HoldLastPoint, false) "Columns 2 (dry bulb), 9-11 (GHI, DNI, DHI) of the file";
  parameter Real t0(unit="s") = Modelica.Blocks.Tables.Internal.getTable1DAbscissaUmin(table) "Time of the first row";
  parameter Real dt_raw(unit="s") = (Modelica.Blocks.Tables.Internal.getTable1DAbscissaUmax(table) - t0)/max(nRows - 1, 1)
    "Row spacing from the first and last times";
  // Snapped to whole seconds when within 1 ms of one, as the C reader does:
  // hourly data printed as 3.15252E7 must give exactly 3600.
  parameter Real dt(unit="s") = if abs(dt_raw - floor(dt_raw + 0.5)) < 1e-3 then floor(dt_raw + 0.5) else dt_raw
    "Row spacing";

equation
  // Radiation values are totals over the step ending at their row: placed
  // at the step's middle.
  {T_dry, GHI, DNI, DHI} = if useFile then {tableValue(table, 1, t0, dt, nRows, time),
    tableValue(table, 2, t0, dt, nRows, time + 0.5*dt), tableValue(table, 3, t0, dt, nRows, time + 0.5*dt),
    tableValue(table, 4, t0, dt, nRows, time + 0.5*dt)}
    else analyticWeather(lat, lon, tz, T_mean, T_year_amp, T_day_amp, clearness, time);
  (sun[1], sun[2], sun[3]) = sunPosition(lat, lon, tz, time);
  for i in 1:nSurf loop
    I[i] = surfaceIrradiance(sun, DNI, DHI, GHI, tilt[i], azimuth[i], albedo);
  end for;

annotation (
  Documentation(info="<html>
<p>
The weather of the C models <code>building</code> and <code>hydronic</code>
(<code>csrc/models/weather.{h,c}</code>), in seconds from January 1, 00:00 local standard time:
</p>
<ul>
<li><code>fileName</code> a Modelica Buildings / IDEAS TMY3 <code>.mos</code> file
(<code>double tab1(8760,30)</code>: column 1 time in s, 2 dry bulb, 9 GHI, 10 DNI, 11 DHI): rows
<code>t_k = t_0 + k dt</code>, linear interpolation, the dry bulb at <code>t_k</code>, the radiation at the
middle of the step ending at <code>t_k</code>; after the last row the table wraps to its first (period
<code>n dt</code>).  The site comes from the file's <code>#LOCATION</code> line.
The table is read by the MSL's <code>ExternalCombiTable1D</code>.
An EPW file is not read here: convert it with <code>pyctrl.weather.read_epw</code> and
<code>pyctrl.weather.write_mos</code>.</li>
<li><code>fileName = \"\"</code>: the analytic default
(<a href=\"modelica://PyCtrl.Examples.BaseClasses.analyticWeather\">analyticWeather</a>) at
<code>latitude, longitude, time_zone</code>.</li>
</ul>
<p>
The sun position is that of <a href=\"modelica://PyCtrl.Examples.BaseClasses.sunPosition\">sunPosition</a>
and the irradiance on each plane that of
<a href=\"modelica://PyCtrl.Examples.BaseClasses.surfaceIrradiance\">surfaceIrradiance</a>.
Everything is computed in functions, so the kinks of the interpolation trigger no events, as in the
C models.
</p>
</html>"),
  Icon(coordinateSystem(extent={{-100,-100},{100,100}}), graphics={
    Rectangle(extent={{-100,-100},{100,100}}, lineColor={0,0,127}, fillColor={255,255,255},
      fillPattern=FillPattern.Solid),
    Ellipse(extent={{-60,80},{0,20}}, lineColor={255,200,0}, fillColor={255,220,0}, fillPattern=FillPattern.Solid),
    Polygon(points={{-20,-10},{0,10},{40,10},{70,-10},{60,-40},{-20,-40},{-20,-10}}, lineColor={150,150,150},
      fillColor={220,220,220}, fillPattern=FillPattern.Solid),
    Text(extent={{-150,150},{150,110}}, textColor={0,0,255}, textString="%name")}));
end Weather;
