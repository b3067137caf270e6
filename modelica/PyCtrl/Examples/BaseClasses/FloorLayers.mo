within PyCtrl.Examples.BaseClasses;
record FloorLayers "Layers of the floor on ground, from inside (cells 2, 2, 2, 3)"
  // SPDX-License-Identifier: BSD-3-Clause
  extends Modelica.Icons.Record;
  // Defaults and descriptions are those of csrc/models/building/building.h.
  parameter Layer screed(d=0.06, lambda=1.4, rho=2000, c=1000) "Screed (2 cells)";
  parameter Layer concrete(d=0.15, lambda=2.3, rho=2400, c=1000) "Concrete slab (2 cells)";
  parameter Layer insulation(d=0.08, lambda=0.035, rho=35, c=1450) "Insulation, XPS (2 cells)";
  parameter Layer soil(d=1.0, lambda=1.5, rho=1600, c=1000) "Soil layer down to T_ground (3 cells)";

annotation (Documentation(info="<html>
<p>Slab on ground: 60 mm screed, 150 mm concrete, 80 mm XPS, then 1 m of soil whose lower face is at
<code>T_ground</code>.</p>
</html>"));
end FloorLayers;
