within PyCtrl;
package Blocks "Blocks that call Python controllers"
  // SPDX-License-Identifier: BSD-3-Clause
  // Blocks to drop into a model; they hide the external object and the
  // sampling.

annotation (Documentation(info="<html>
<p>
Blocks that call a Python controller from a model.
</p>
</html>"),
  Icon(coordinateSystem(extent={{-100,-100},{100,100}}), graphics={
    Rectangle(extent={{-100,-100},{100,100}}, lineColor={0,0,127}, fillColor={255,255,255},
      fillPattern=FillPattern.Solid, radius=25),
    Rectangle(extent={{-50,30},{50,-30}}, lineColor={0,0,127})}));
end Blocks;
