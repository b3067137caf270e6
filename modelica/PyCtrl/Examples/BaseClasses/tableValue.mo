within PyCtrl.Examples.BaseClasses;
function tableValue "One column of a regular weather table at a time: linear interpolation, periodic wrap"
  // SPDX-License-Identifier: BSD-3-Clause
  extends Modelica.Icons.Function;
  // table_at() of csrc/models/weather.c.  The rows are fetched from the
  // MSL table at their cell centres with constant segments, so the value
  // of row k is exact and the interpolation and the wrap from the last row
  // back to the first one are done here, with the C model's formula.
  input Modelica.Blocks.Types.ExternalCombiTable1D table "Table read from the weather file";
  input Integer icol "Index of the column in the table's columns";
  input Real t0(unit="s") "Time of row 0";
  input Real dt(unit="s") "Row spacing";
  input Integer n "Number of rows";
  input Real t(unit="s") "Time";
  output Real v "Value at t";
protected
  Real period(unit="s") = n*dt "Span after which the table repeats";
  Real s(unit="s") "Time since the start of the current period";
  Real pos "Position in rows";
  Integer k "Row before t";
  Integer k1 "Row after t (row 0 after the last one)";
  Real v_k "Value of row k";
  Real v_k1 "Value of row k1";
algorithm
  s := fmod(t - t0, period);
  if s < 0 then
    s := s + period;
  end if;
  pos := s/dt;
  k := min(integer(floor(pos)), n - 1);
  k1 := if k + 1 < n then k + 1 else 0;
  v_k := Modelica.Blocks.Tables.Internal.getTable1DValueNoDer(table, icol, t0 + (k + 0.5)*dt);
  v_k1 := Modelica.Blocks.Tables.Internal.getTable1DValueNoDer(table, icol, t0 + (k1 + 0.5)*dt);
  v := v_k + (pos - k)*(v_k1 - v_k);
annotation (Documentation(info="<html>
<p>
Row <code>k</code> is at <code>t0 + k dt</code>; after the last row the table wraps to its first, so it
is periodic with period <code>n dt</code> (a full year for TMY3 files), as in the C models.
</p>
</html>"));
end tableValue;
