within PyCtrl.Examples;
package BaseClasses "Components of the building examples: finite-volume constructions, zones, weather"
  // SPDX-License-Identifier: BSD-3-Clause
  // The parts of the C models building and hydronic of pyctrl-sim, one
  // class per file, so that the examples on top read like the C models'
  // header comments.  Unlike the core of PyCtrl these use the Modelica
  // Standard Library (its table reader and string utilities).

annotation (Documentation(info="<html>
<p>
Components of <a href=\"modelica://PyCtrl.Examples.Building\">Building</a> and
<a href=\"modelica://PyCtrl.Examples.Hydronic\">Hydronic</a>, the Modelica twins of the C models
<code>building</code> and <code>hydronic</code> of <code>pyctrl-sim</code>:
the building (<a href=\"modelica://PyCtrl.Examples.BaseClasses.PartialThreeZoneBuilding\">PartialThreeZoneBuilding</a>),
its zones, its finite-volume <a href=\"modelica://PyCtrl.Examples.BaseClasses.Construction\">Construction</a>s and its
<a href=\"modelica://PyCtrl.Examples.BaseClasses.Weather\">Weather</a> with the sun-position and irradiance functions.
</p>
<p>
The weather file is read with <code>Modelica.Blocks.Types.ExternalCombiTable1D</code> and
<code>Modelica.Utilities</code> of the Modelica Standard Library 4.1.0.
</p>
</html>"),
  Icon(coordinateSystem(extent={{-100,-100},{100,100}}), graphics={
    Rectangle(extent={{-100,-100},{100,100}}, lineColor={0,0,127}, fillColor={255,255,255},
      fillPattern=FillPattern.Solid, radius=25),
    Ellipse(extent={{-30,30},{30,-30}}, lineColor={0,0,127}, fillColor={0,0,127}, fillPattern=FillPattern.Solid)}));
end BaseClasses;
