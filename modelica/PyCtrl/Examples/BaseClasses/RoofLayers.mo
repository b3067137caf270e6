within PyCtrl.Examples.BaseClasses;
record RoofLayers "Layers of the flat roof, from inside (cells 1, 3, 4, 1)"
  // SPDX-License-Identifier: BSD-3-Clause
  extends Modelica.Icons.Record;
  // Defaults and descriptions are those of csrc/models/building/building.h.
  parameter Layer plaster(d=0.01, lambda=0.52, rho=1300, c=1000) "Ceiling plaster (1 cell)";
  parameter Layer concrete(d=0.15, lambda=2.3, rho=2400, c=1000) "Concrete deck (3 cells)";
  parameter Layer insulation(d=0.12, lambda=0.025, rho=30, c=1400) "Insulation, PIR (4 cells)";
  parameter Layer membrane(d=0.01, lambda=0.23, rho=1100, c=1000) "Bituminous membrane (1 cell)";

annotation (Documentation(info="<html>
<p>Flat roof: 10 mm plaster, 150 mm concrete, 120 mm PIR, 10 mm bituminous membrane.</p>
</html>"));
end RoofLayers;
