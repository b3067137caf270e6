within PyCtrl.Examples.BaseClasses;
model Construction "Multi-layer wall, floor or roof in finite volumes, between zone air (side a) and a boundary (side b)"
  // SPDX-License-Identifier: BSD-3-Clause
  // The construction of csrc/models/building/building.h: a chain of cells
  // counted from the inside, each a lumped capacity, joined by the
  // conductances of their half thicknesses.
  parameter Real A(unit="m2", min=0) "Area";
  parameter Real d[:](each unit="m") "Thickness of each layer, from inside";
  parameter Real lambda[size(d, 1)](each unit="W/(m.K)") "Conductivity of each layer";
  parameter Real rho[size(d, 1)](each unit="kg/m3") "Density of each layer";
  parameter Real c[size(d, 1)](each unit="J/(kg.K)") "Specific heat of each layer";
  parameter Integer nCells[size(d, 1)] "Cells of each layer";
  parameter Real h_a(unit="W/(m2.K)") "Surface coefficient on side a (zone air)";
  parameter Real R_b(unit="m2.K/W") "Surface resistance on side b: 1/h_out (outdoor air), 0 (soil), 1/h_in (next zone)";
  parameter Real alpha_b(unit="1") = 0 "Solar absorptance of the side b surface (0: no sun)";
  final parameter Integer n = sum(nCells) "Number of cells";
  final parameter Real dx[n](each unit="m") = cellValues(d ./ nCells, nCells) "Cell thicknesses";
  final parameter Real lambda_cell[n](each unit="W/(m.K)") = cellValues(lambda, nCells) "Cell conductivities";
  final parameter Real C[n](each unit="J/K") = cellValues(rho .* c, nCells) .* dx * A "Cell heat capacities";
  final parameter Real G[n - 1](each unit="W/K") = {A/(0.5*dx[j]/lambda_cell[j] + 0.5*dx[j + 1]/lambda_cell[j + 1]) for j in 1:n - 1}
    "Conductance between cells j and j+1";
  final parameter Real G_a(unit="W/K") = A/(1/h_a + 0.5*dx[1]/lambda_cell[1]) "Conductance from the side a air to cell 1";
  final parameter Real G_b(unit="W/K") = A/(R_b + 0.5*dx[n]/lambda_cell[n]) "Conductance from the side b boundary to cell n";

  input Real T_a(unit="degC") "Air temperature on side a (the zone)";
  input Real T_b(unit="degC") "Boundary temperature on side b (outdoor air, ground or the next zone's air)";
  input Real I_b(unit="W/m2") = 0 "Irradiance on the side b surface";

  Real T[n](each unit="degC") "Cell temperatures, from inside";
  Real Q_a(unit="W") "Heat flow from side a into cell 1";
  Real Q_b(unit="W") "Heat flow from side b into cell n (sol-air when alpha_b > 0)";
  Real Q_sun(unit="W") "Solar heat absorbed by the side b surface";
  Real U(unit="J") "Heat stored, sum of C*T (relative to 0 degC)";

protected
  final parameter Real r[n](each unit="K/W") = {1/G_a + sum(1/G[i] for i in 1:j - 1) for j in 1:n}
    "Resistance from the side a air to the centre of each cell";

initial equation
  // On the steady conduction profile between T_a and T_b (see building.c):
  // a uniform start would spend days cooling the soil and the facade.
  T = {T_a + (T_b - T_a)*r[j]/(r[n] + 1/G_b) for j in 1:n};

equation
  Q_a = G_a*(T_a - T[1]);
  // Sol-air: the absorbed sun raises the boundary temperature by alpha I/h_out.
  Q_b = G_b*(T_b + alpha_b*R_b*I_b - T[n]);
  Q_sun = alpha_b*A*I_b;
  C[1]*der(T[1]) = Q_a - G[1]*(T[1] - T[2]);
  for j in 2:n - 1 loop
    C[j]*der(T[j]) = G[j - 1]*(T[j - 1] - T[j]) - G[j]*(T[j] - T[j + 1]);
  end for;
  C[n]*der(T[n]) = G[n - 1]*(T[n - 1] - T[n]) + Q_b;
  U = C*T;

annotation (
  Documentation(info="<html>
<p>
A construction of the C model's building (<code>csrc/models/building/building.h</code>): layers
<code>d, lambda, rho, c</code> split into <code>nCells</code> equal cells each, counted from the inside.
Cell <code>j</code> has the capacity <code>C_j = rho c dx A</code>; neighbours are joined by
<code>G = A / (dx_j/(2 lambda_j) + dx_j+1/(2 lambda_j+1))</code>:
</p>
<pre>
  C_j der(T_j) = G_j-1,j (T_j-1 - T_j) + G_j,j+1 (T_j+1 - T_j)
  Q_a = A / (1/h_a + dx_1/(2 lambda_1)) (T_a - T_1)
  Q_b = A / (R_b + dx_n/(2 lambda_n)) (T_b + alpha_b I_b R_b - T_n)
</pre>
<p>
Side b is outdoor air with sol-air (<code>R_b = 1/h_out</code>), the soil (<code>R_b = 0</code>, the last
cell sees <code>T_ground</code> through half a cell) or the next zone (<code>R_b = 1/h_in</code>).
It starts on the steady profile between <code>T_a</code> and <code>T_b</code> (without sun).
</p>
</html>"),
  Icon(coordinateSystem(extent={{-100,-100},{100,100}}), graphics={
    Rectangle(extent={{-60,100},{-20,-100}}, lineColor={0,0,0}, fillColor={230,200,170}, fillPattern=FillPattern.Solid),
    Rectangle(extent={{-20,100},{20,-100}}, lineColor={0,0,0}, fillColor={255,255,160}, fillPattern=FillPattern.Solid),
    Rectangle(extent={{20,100},{60,-100}}, lineColor={0,0,0}, fillColor={200,120,90}, fillPattern=FillPattern.Solid),
    Text(extent={{-150,150},{150,110}}, textColor={0,0,255}, textString="%name")}));
end Construction;
