within PyCtrl;
package Examples "Models that show how to use PyCtrl"
  // SPDX-License-Identifier: BSD-3-Clause
  // Runnable examples; each has an experiment annotation and an OpenModelica
  // script in Resources/Scripts/OpenModelica.

annotation (Documentation(info="<html>
<p>
Example models, each with a ready experiment setup.
</p>
</html>"),
  Icon(coordinateSystem(extent={{-100,-100},{100,100}}), graphics={
    Rectangle(extent={{-100,-100},{100,100}}, lineColor={0,0,127}, fillColor={255,255,255},
      fillPattern=FillPattern.Solid, radius=25),
    Polygon(points={{-30,60},{60,0},{-30,-60},{-30,60}}, lineColor={0,0,127},
      fillColor={0,0,127}, fillPattern=FillPattern.Solid)}));
end Examples;
