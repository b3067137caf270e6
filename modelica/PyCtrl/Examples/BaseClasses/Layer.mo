within PyCtrl.Examples.BaseClasses;
record Layer "Homogeneous layer of a construction: thickness and material properties"
  // SPDX-License-Identifier: BSD-3-Clause
  extends Modelica.Icons.Record;
  parameter Real d(unit="m") "Thickness";
  parameter Real lambda(unit="W/(m.K)") "Thermal conductivity";
  parameter Real rho(unit="kg/m3") "Density";
  parameter Real c(unit="J/(kg.K)") "Specific heat capacity";

annotation (Documentation(info="<html>
<p>
One layer of a <a href=\"modelica://PyCtrl.Examples.BaseClasses.Construction\">Construction</a>.
The records of the four constructions of the building
(<code>ext</code>, <code>int</code>, <code>floor</code>, <code>roof</code>) hold one <code>Layer</code> per
material, so that the parameters keep the C model's dotted names, e.g. <code>ext.plaster.d</code>.
</p>
</html>"));
end Layer;
