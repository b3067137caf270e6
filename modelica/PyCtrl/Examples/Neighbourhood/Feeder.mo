within PyCtrl.Examples.Neighbourhood;
model Feeder "IEEE 34-node LV feeder (IDEAS Ieee34_AL120, single phase): node voltages and losses for the injections"
  // SPDX-License-Identifier: BSD-3-Clause
  // The branch table of csrc/models/neighborhood/feeder.c.  The feeder is
  // algebraic (no cable dynamics); its injections change only at the
  // plant's instants and the controller's samples, so the sweep runs then.
  parameter Real V_source(unit="V") = 230.0 "Source voltage at node 1";
  constant Integer nNodes = 34 "Nodes; node 1 is the feeder head";
  constant Integer nBranches = 33 "Branches";
  parameter Integer child[nBranches] = {2, 3, 4, 5, 6, 7, 8, 26, 9, 10, 11, 12, 13, 14, 15, 16, 28, 29, 27, 17, 18, 34,
    30, 31, 19, 20, 32, 21, 22, 33, 23, 24, 25} "Child node of each branch (topological order)";
  parameter Integer parent[nBranches] = {1, 2, 3, 4, 4, 6, 7, 8, 26, 26, 9, 11, 10, 10, 14, 15, 16, 16, 29, 27, 27, 18,
    17, 17, 31, 31, 19, 32, 32, 22, 20, 23, 24} "Parent node of each branch";
  parameter Real length[nBranches](each unit="m") = {48, 16, 16, 40, 32, 16, 16, 16, 16, 16, 16, 16, 32, 32, 16, 32, 32,
    32, 16, 32, 32, 16, 16, 32, 48, 48, 16, 32, 32, 16, 16, 16, 16} "Length of each branch";
  parameter Integer cable[nBranches] = {1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 1, 2, 2, 2, 2, 2, 2, 2, 2, 3, 3, 3,
    3, 3, 3, 3, 3, 3} "Cable of each branch: 1 AL120, 2 AL70, 3 AL35";
  parameter Real r_km[3](each unit="Ohm/km") = {0.269, 0.461, 0.923} "Resistance of the cables AL120, AL70, AL35";
  parameter Real x_km[3](each unit="Ohm/km") = {0.071, 0.072, 0.074} "Reactance of the cables AL120, AL70, AL35";
  // phase + neutral: twice (R + jX) L / 3 of the three-phase cable
  final parameter Real R[nBranches](each unit="Ohm") = {2.0*length[b]/3000.0*r_km[cable[b]] for b in 1:nBranches}
    "Loop resistance of each branch";
  final parameter Real X[nBranches](each unit="Ohm") = {2.0*length[b]/3000.0*x_km[cable[b]] for b in 1:nBranches}
    "Loop reactance of each branch";

  Modelica.Blocks.Interfaces.RealInput P[nNodes](each unit="W") "Net active power injected at each node (export positive)"
    annotation (Placement(transformation(extent={{-140,-20},{-100,20}})));
  Modelica.Blocks.Interfaces.RealOutput V[nNodes](each unit="V") "Voltage magnitude at each node"
    annotation (Placement(transformation(extent={{100,30},{120,50}})));
  Modelica.Blocks.Interfaces.RealOutput P_loss(unit="W") "Ohmic losses of the feeder"
    annotation (Placement(transformation(extent={{100,-10},{120,10}})));
  Modelica.Blocks.Interfaces.RealOutput P_head(unit="W") "Power imported at the feeder head (negative: export)"
    annotation (Placement(transformation(extent={{100,-50},{120,-30}})));

equation
  (V, P_loss, P_head) = powerFlow(P, V_source, child, parent, R, X);

annotation (
  defaultComponentName="feeder",
  Documentation(info="<html>
<p>
The IEEE 34-node low-voltage feeder as IDEAS represents it: single phase, loop impedance
<code>2 (R + jX) L / 3</code> per branch (phase and neutral), PQ injections at unity power factor, an
ideal source of <code>V_source</code> at node 1.  Cables AL120 (0.269 + j0.071 Ohm/km), AL70 (0.461 +
j0.072) and AL35 (0.923 + j0.074); the branch list is the reference's, child &lt;- parent in
topological order.  The power flow is solved by
<a href=\"modelica://PyCtrl.Examples.Neighbourhood.powerFlow\">powerFlow</a> (backward-forward sweep,
tolerance <code>1e-10 V_source</code>), as in the C plant.
</p>
<p>
The feeder has no dynamics: give it injections that change only at events (as the neighbourhood's
do) and the sweep runs only then.
</p>
</html>"),
  Icon(coordinateSystem(extent={{-100,-100},{100,100}}), graphics={
    Rectangle(extent={{-100,-100},{100,100}}, lineColor={0,0,127}, fillColor={255,255,255}, fillPattern=FillPattern.Solid),
    Line(points={{-80,0},{-40,0},{-40,40},{0,40},{40,40},{80,40}}, color={0,0,0}, thickness=0.5),
    Line(points={{-40,0},{0,0},{0,-40},{80,-40}}, color={0,0,0}, thickness=0.5),
    Line(points={{0,0},{80,0}}, color={0,0,0}, thickness=0.5),
    Ellipse(extent={{-88,8},{-72,-8}}, lineColor={0,0,0}, fillColor={255,200,0}, fillPattern=FillPattern.Solid),
    Text(extent={{-90,90},{90,60}}, textColor={0,0,127}, textString="34 nodes"),
    Text(extent={{-150,-110},{150,-150}}, textColor={0,0,255}, textString="%name")}));
end Feeder;
