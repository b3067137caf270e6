within PyCtrl.Examples.BaseClasses;
function cellValues "Repeat each layer's value once per cell of that layer"
  // SPDX-License-Identifier: BSD-3-Clause
  extends Modelica.Icons.Function;
  input Real v[:] "One value per layer";
  input Integer nCells[size(v, 1)] "Cells of each layer";
  output Real y[sum(nCells)] "One value per cell, from inside";
protected
  Integer j = 0 "Cells filled so far";
algorithm
  for i in 1:size(v, 1) loop
    for k in 1:nCells[i] loop
      j := j + 1;
      y[j] := v[i];
    end for;
  end for;
annotation (Documentation(info="<html>
<p><code>cellValues({a, b}, {1, 2}) = {a, b, b}</code>.</p>
</html>"));
end cellValues;
