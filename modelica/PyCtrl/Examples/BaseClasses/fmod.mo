within PyCtrl.Examples.BaseClasses;
function fmod "Remainder of x/y with the sign of x, like C's fmod (Modelica's mod takes the sign of y)"
  // SPDX-License-Identifier: BSD-3-Clause
  extends Modelica.Icons.Function;
  // The twins must wrap times exactly as csrc/models/weather.c does; in a
  // function the truncation triggers no event.
  input Real x "Dividend";
  input Real y "Divisor, non-zero";
  output Real r "x - n*y with n = x/y truncated towards zero";
algorithm
  r := x - y*(if x/y >= 0 then floor(x/y) else ceil(x/y));
annotation (Documentation(info="<html>
<p><code>fmod(-7, 5) = -2</code>, while <code>mod(-7, 5) = 3</code>.</p>
</html>"));
end fmod;
