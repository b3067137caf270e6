within PyCtrl.Examples.BaseClasses;
function analyticWeather "The analytic default weather: sines for temperature, an attenuated clear-sky beam"
  // SPDX-License-Identifier: BSD-3-Clause
  extends Modelica.Icons.Function;
  // Deliberately simple, so that the models run without any file; the same
  // formulas as analytic_at() in csrc/models/weather.c.
  input Real latitude(unit="deg") "Latitude, north positive";
  input Real longitude(unit="deg") "Longitude, east positive";
  input Real time_zone(unit="h") "Hours east of UTC of the local standard time";
  input Real T_mean(unit="degC") "Yearly mean temperature";
  input Real T_year_amp(unit="K") "Seasonal amplitude (coldest on January 15)";
  input Real T_day_amp(unit="K") "Daily amplitude (warmest at 15:00)";
  input Real clearness(unit="1") "Fraction of the clear-sky beam that gets through";
  input Real t(unit="s") "Time from January 1, 00:00 local standard time";
  output Real w[4] "Dry-bulb temperature (degC), global horizontal, direct normal, diffuse horizontal irradiance (W/m2)";
protected
  Real T_dry(unit="degC") "Dry-bulb temperature";
  Real ghi(unit="W/m2") "Global horizontal irradiance";
  Real dni(unit="W/m2") "Direct normal irradiance";
  Real dhi(unit="W/m2") "Diffuse horizontal irradiance";
  constant Real pi = 3.14159265358979323846 "Ratio of a circle's circumference to its diameter";
  Real sun[3] "Unit vector towards the sun";
  Real zenith_deg(unit="deg") "Zenith angle";
  Real air_mass "Relative air mass (Kasten and Young)";
  Real i0(unit="W/m2") "Extraterrestrial normal irradiance";
  Real beam_clear(unit="W/m2") "Clear-sky beam (Meinel)";
  Real k "Clearness clamped to 0..1";
algorithm
  T_dry := T_mean - T_year_amp*cos(2*pi*(t - 14.5*86400)/(365*86400)) + T_day_amp*cos(2*pi*(t - 15*3600)/86400);
  (sun[1], sun[2], sun[3]) := sunPosition(latitude, longitude, time_zone, t);
  if sun[3] <= 0 then
    ghi := 0;
    dni := 0;
    dhi := 0;
  else
    zenith_deg := acos(sun[3])*180/pi;
    air_mass := 1/(sun[3] + 0.50572*(96.07995 - zenith_deg)^(-1.6364));
    i0 := 1367*(1 + 0.033*cos(2*pi*fmod(t/86400, 365)/365));
    beam_clear := i0*0.7^(air_mass^0.678);
    k := min(max(clearness, 0), 1);
    dni := k*beam_clear;
    // Clear-sky diffuse is a tenth of the beam; half of what the clouds
    // remove from the beam arrives as extra diffuse.
    dhi := 0.1*beam_clear + 0.5*(1 - k)*beam_clear*sun[3];
    ghi := dni*sun[3] + dhi;
  end if;
  w := {T_dry, ghi, dni, dhi};
annotation (Documentation(info="<html>
<p>
Temperature: <code>T_mean - T_year_amp cos(2 pi (t - 14.5 d)/365 d) + T_day_amp cos(2 pi (t - 15 h)/1 d)</code>.
Beam: Meinel's clear sky <code>I0 0.7^(AM^0.678)</code> (air mass by Kasten and Young), of which the
fraction <code>clearness</code> passes.
</p>
</html>"));
end analyticWeather;
