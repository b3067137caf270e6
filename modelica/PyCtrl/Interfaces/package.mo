within PyCtrl;
package Interfaces "Partial blocks that fix the interface of a sampled controller"
  // SPDX-License-Identifier: BSD-3-Clause
  // One interface for every sampled controller, so that a model can declare
  // its controller as replaceable and swap the Python one for another one
  // (a Modelica law, another coupling) without touching its equations.

annotation (Documentation(info="<html>
<p>
Partial classes shared by the blocks of <a href=\"modelica://PyCtrl.Blocks\">PyCtrl.Blocks</a>
and by any other sampled controller a user wants to put in their place.
</p>
</html>"),
  Icon(coordinateSystem(extent={{-100,-100},{100,100}}), graphics={
    Rectangle(extent={{-100,-100},{100,100}}, lineColor={0,0,127}, fillColor={255,255,255},
      fillPattern=FillPattern.Solid, radius=25),
    Polygon(points={{-60,40},{0,40},{0,-40},{-60,-40},{-60,40}}, lineColor={0,0,127})}));
end Interfaces;
