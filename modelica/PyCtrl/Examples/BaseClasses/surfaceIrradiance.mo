within PyCtrl.Examples.BaseClasses;
function surfaceIrradiance "Irradiance on a tilted plane: beam, isotropic sky diffuse and ground reflection"
  // SPDX-License-Identifier: BSD-3-Clause
  extends Modelica.Icons.Function;
  input Real sun[3] "Unit vector towards the sun (east, north, up)";
  input Real dni(unit="W/m2") "Direct normal irradiance";
  input Real dhi(unit="W/m2") "Diffuse horizontal irradiance";
  input Real ghi(unit="W/m2") "Global horizontal irradiance";
  input Real tilt(unit="deg") "Tilt from horizontal (90: vertical)";
  input Real azimuth(unit="deg") "Azimuth of the outward normal: 0 south, 90 west, -90 east, 180 north";
  input Real albedo(unit="1") "Ground reflectance";
  output Real I(unit="W/m2") "Total irradiance on the plane";
protected
  constant Real pi = 3.14159265358979323846 "Ratio of a circle's circumference to its diameter";
  Real n[3] "Outward normal of the plane (east, north, up)";
  Real cos_inc "Cosine of the angle of incidence";
algorithm
  n := {-sin(tilt*pi/180)*sin(azimuth*pi/180), -sin(tilt*pi/180)*cos(azimuth*pi/180), cos(tilt*pi/180)};
  cos_inc := sun*n;
  I := (if sun[3] > 0 and cos_inc > 0 then dni*cos_inc else 0)
       + dhi*0.5*(1 + cos(tilt*pi/180)) + albedo*ghi*0.5*(1 - cos(tilt*pi/180));
annotation (Documentation(info="<html>
<p>As the C function <code>pyctrl_surface_irradiance</code> (csrc/models/weather.c).</p>
</html>"));
end surfaceIrradiance;
