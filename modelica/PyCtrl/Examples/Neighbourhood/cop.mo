within PyCtrl.Examples.Neighbourhood;
function cop "COP at full load of the air-to-water heat pump for a condenser leaving-water and an outdoor temperature"
  // SPDX-License-Identifier: BSD-3-Clause
  // nbh_cop() of csrc/models/neighborhood/heatpump.c, line by line: its
  // header states the map and why it extrapolates as it does.
  extends Modelica.Icons.Function;
  input Real T_cond(unit="degC") "Water leaving the condenser";
  input Real T_out(unit="degC") "Outdoor air";
  output Real COP(unit="1") "Coefficient of performance, >= 1";
protected
  constant Real K = 273.15 "degC to K";
  constant Real T_low(unit="degC") = 35.0 "The map's lower water line";
  constant Real T_high(unit="degC") = 50.0 "The map's upper water line";
  constant Real T_out_max(unit="degC") = 18.0 "Warmest outdoor figure";
  constant Real t50[4](each unit="degC") = {-10.0, 2.0, 7.0, 18.0} "Outdoor temperatures of the 50 degC line";
  constant Real c50[4] = {1.77, 2.18, 2.59, 3.28} "COPs of the 50 degC line";
  constant Real t35[2](each unit="degC") = {2.0, 7.0} "Outdoor temperatures of the 35 degC line";
  constant Real c35[2] = {3.17, 3.82} "COPs of the 35 degC line";
  Real to(unit="degC") "Outdoor temperature, held above 18 degC";
  Integer i "Segment of the 50 degC line";
  Real cop50 "COP on the 50 degC line";
  Real r0, r1 "COP35/COP50 at the two common outdoor temperatures";
  Real e0, e1 "Carnot fractions of the 35 degC figures";
  Real w "Weight";
  Real byRatio, byCarnot, cop35 "The 35 degC line";
  Real etaFall "Fall of the Carnot fraction per K of water above 50 degC";
  Real carnot "Carnot COP at the actual lift over the Carnot COP on the 50 degC line";
  Real fraction "Carnot fraction left after its fall above 50 degC, relative to the 50 degC line";
algorithm
  to := if T_out < T_out_max then T_out else T_out_max;
  i := 2;
  while i < 4 and to > t50[i] loop
    i := i + 1;
  end while;
  cop50 := c50[i - 1] + (to - t50[i - 1])*(c50[i] - c50[i - 1])/(t50[i] - t50[i - 1]);
  if T_cond <= T_high then
    r0 := c35[1]/c50[2];
    r1 := c35[2]/c50[3];
    e0 := c35[1]*(T_low - t35[1])/(T_low + K);
    e1 := c35[2]*(T_low - t35[2])/(T_low + K);
    w := (to - t35[1])/(t35[2] - t35[1]);
    w := if w < 0.0 then 0.0 else (if w > 1.0 then 1.0 else w);
    byRatio := (r0 + w*(r1 - r0))*cop50;
    byCarnot := (e0 + w*(e1 - e0))*(T_low + K)/(T_low - to);
    cop35 := if byRatio < byCarnot then byRatio else byCarnot;
    w := if T_cond <= T_low then 0.0 else (T_cond - T_low)/(T_high - T_low);
    COP := 1.0/(1.0/cop35 + w*(1.0/cop50 - 1.0/cop35));
  else
    etaFall := (1.0 - (c50[2]*(T_high - t50[2])/(T_high + K))/(c35[1]*(T_low - t35[1])/(T_low + K)))/(T_high - T_low);
    carnot := ((T_cond + K)/(T_cond - to))/((T_high + K)/(T_high - to));
    fraction := 1.0 - etaFall*(T_cond - T_high);
    COP := cop50*carnot*(if fraction > 0.0 then fraction else 0.0);
  end if;
  COP := if COP > 1.0 then COP else 1.0;
annotation (Documentation(info="<html>
<p>
The performance map of the C plant (<code>heatpump.c</code>): the reference's six full-load figures
(water 35 degC: 3.17 at 2, 3.82 at 7 degC outdoor; water 50 degC: 1.77 at -10, 2.18 at 2, 2.59 at 7,
3.28 at 18 degC), interpolated with 1/COP linear in the water temperature between the two lines, the
35 degC line elsewhere the lower of the 50 degC line times the figures' ratio and the Carnot COP times
the nearer figure's Carnot fraction, above 50 degC the Carnot COP of the lift with a falling Carnot
fraction, held beyond the figures' outdoor range and at 35 degC below, never below 1.
</p>
</html>"));
end cop;
