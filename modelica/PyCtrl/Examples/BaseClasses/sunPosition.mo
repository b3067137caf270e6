within PyCtrl.Examples.BaseClasses;
function sunPosition "Unit vector towards the sun (east, north, up) at a site and time"
  // SPDX-License-Identifier: BSD-3-Clause
  extends Modelica.Icons.Function;
  // Declination and equation of time by Spencer's Fourier series (J.W.
  // Spencer 1971, as given in Duffie & Beckman), hour angle from local
  // standard time, longitude and time zone: csrc/models/weather.c.
  input Real latitude(unit="deg") "Latitude, north positive";
  input Real longitude(unit="deg") "Longitude, east positive";
  input Real time_zone(unit="h") "Hours east of UTC of the local standard time";
  input Real t(unit="s") "Time from January 1, 00:00 local standard time";
  output Real east "East component";
  output Real north "North component";
  output Real up "Up component, cos(zenith angle); <= 0 at night";
protected
  constant Real pi = 3.14159265358979323846 "Ratio of a circle's circumference to its diameter";
  Real b "Day angle, rad";
  Real decl "Declination, rad";
  Real eot_min "Equation of time, min";
  Real solar(unit="s") "Solar time";
  Real hour_angle "Hour angle, rad (0 at solar noon)";
  Real phi "Latitude, rad";
algorithm
  b := 2*pi*fmod(t/86400, 365)/365;
  decl := 0.006918 - 0.399912*cos(b) + 0.070257*sin(b) - 0.006758*cos(2*b)
          + 0.000907*sin(2*b) - 0.002697*cos(3*b) + 0.00148*sin(3*b);
  eot_min := 229.18*(0.000075 + 0.001868*cos(b) - 0.032077*sin(b) - 0.014615*cos(2*b) - 0.040849*sin(2*b));
  // Solar time: 4 minutes per degree east of the zone's meridian.
  solar := t + 240*(longitude - 15*time_zone) + 60*eot_min;
  hour_angle := 2*pi*(fmod(solar, 86400)/86400 - 0.5);
  phi := latitude*pi/180;
  up := sin(phi)*sin(decl) + cos(phi)*cos(decl)*cos(hour_angle);
  east := -cos(decl)*sin(hour_angle);
  north := cos(phi)*sin(decl) - sin(phi)*cos(decl)*cos(hour_angle);
annotation (Documentation(info="<html>
<p>
The sun's direction at time <code>t</code> (s from January 1, 00:00 local standard time), as the C
function <code>pyctrl_sun_position</code>.  Accurate to a few tenths of a degree, ample for building loads.
</p>
</html>"));
end sunPosition;
