within PyCtrl.Examples.BaseClasses;
record InternalWallLayers "Layers of an internal wall: plaster, brick, plaster (cells 1, 7, 1)"
  // SPDX-License-Identifier: BSD-3-Clause
  extends Modelica.Icons.Record;
  // Defaults and descriptions are those of csrc/models/building/building.h.
  parameter Layer plaster(d=0.015, lambda=0.52, rho=1300, c=1000) "Plaster, each side (1 cell each)";
  parameter Layer brick(d=0.14, lambda=0.6, rho=1500, c=840) "Brick (7 cells)";

annotation (Documentation(info="<html>
<p>Internal wall: 15 mm plaster on each side of 140 mm brick.</p>
</html>"));
end InternalWallLayers;
