within PyCtrl.Examples.BaseClasses;
record ExteriorWallLayers "Layers of the exterior wall, from inside (cells 1, 3, 3, 2)"
  // SPDX-License-Identifier: BSD-3-Clause
  extends Modelica.Icons.Record;
  // Defaults and descriptions are those of csrc/models/building/building.h.
  parameter Layer plaster(d=0.015, lambda=0.52, rho=1300, c=1000) "Inner plaster (1 cell)";
  parameter Layer brick_in(d=0.14, lambda=0.6, rho=1500, c=840) "Inner brick leaf (3 cells)";
  parameter Layer insulation(d=0.08, lambda=0.035, rho=30, c=1030) "Mineral wool (3 cells)";
  parameter Layer brick_out(d=0.09, lambda=0.9, rho=1800, c=840) "Facing brick (2 cells)";

annotation (Documentation(info="<html>
<p>Cavity wall: 15 mm plaster, 140 mm brick, 80 mm mineral wool, 90 mm facing brick.</p>
</html>"));
end ExteriorWallLayers;
