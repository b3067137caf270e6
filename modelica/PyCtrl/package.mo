within ;
package PyCtrl "Python controllers for Modelica models, kept alive in memory behind an ExternalObject"
  // SPDX-License-Identifier: BSD-3-Clause
  // The top package of PyCtrl.  Its core (Controller, exchange, Blocks,
  // Interfaces, HysteresisRoom) needs no other Modelica library: units are
  // plain unit="..." strings and the connectors are the blocks' own inputs and
  // outputs, so loadFile() of this file is all a tool needs for them.  Only
  // the building examples (Examples.Building, Examples.Hydronic and their
  // BaseClasses) use the Modelica Standard Library, to read weather tables.

annotation (
  version="0.1.0",
  uses(Modelica(version="4.1.0")),
  preferredView="info",
  Documentation(info="<html>
<p>
PyCtrl lets a Modelica model call a controller written in Python.
The controller is built once when the simulation starts, lives in the
process behind the external object <a href=\"modelica://PyCtrl.Controller\">PyCtrl.Controller</a>,
and is called at every sample instant by
<a href=\"modelica://PyCtrl.Blocks.SampledController\">PyCtrl.Blocks.SampledController</a>.
The C library <code>libpyctrl</code> embeds CPython once per process.
</p>
<p>
Start with the <a href=\"modelica://PyCtrl.UsersGuide\">User's Guide</a> and the example
<a href=\"modelica://PyCtrl.Examples.HysteresisRoom\">PyCtrl.Examples.HysteresisRoom</a>.
</p>
<p>
The core of the package (the controller, the blocks, the interfaces and the example
<code>HysteresisRoom</code>) uses no other Modelica library.  The building examples
<a href=\"modelica://PyCtrl.Examples.Building\">PyCtrl.Examples.Building</a> and
<a href=\"modelica://PyCtrl.Examples.Hydronic\">PyCtrl.Examples.Hydronic</a> read their weather
file with the Modelica Standard Library 4.1.0 (<code>ExternalCombiTable1D</code>, <code>Modelica.Utilities</code>).
</p>
</html>"),
  Icon(coordinateSystem(extent={{-100,-100},{100,100}}), graphics={
    Rectangle(extent={{-100,-100},{100,100}}, lineColor={0,0,127}, fillColor={255,255,255},
      fillPattern=FillPattern.Solid, radius=25),
    Text(extent={{-90,50},{90,-50}}, textColor={0,0,127}, textString="Py")}));
end PyCtrl;
