within PyCtrl.Examples.Neighbourhood;
function powerFlow "Backward-forward sweep of a radial feeder: node voltages, ohmic losses and head power for given injections"
  // SPDX-License-Identifier: BSD-3-Clause
  // feeder_solve() of csrc/models/neighborhood/feeder.c in real arithmetic
  // (complex numbers as real and imaginary parts): same iteration, same
  // stopping rule, same collapse check, so both plants solve the same
  // operating points to the same tolerance.
  extends Modelica.Icons.Function;
  input Real P[:](each unit="W") "Net active power injected at each node (export positive), node 1 first";
  input Real V_source(unit="V") "Source voltage at node 1";
  input Integer child[:] "Child node of each branch, in topological order";
  input Integer parent[size(child, 1)] "Parent node of each branch";
  input Real R[size(child, 1)](each unit="Ohm") "Loop resistance of each branch";
  input Real X[size(child, 1)](each unit="Ohm") "Loop reactance of each branch";
  input Real tol = 1e-10 "Stop when no voltage moved by more than tol*V_source in one iteration";
  input Integer maxIter = 100 "Iterations at most";
  output Real V[size(P, 1)](each unit="V") "Voltage magnitude at each node";
  output Real P_loss(unit="W") "Sum over branches of |I|^2 R";
  output Real P_head(unit="W") "Active power the source delivers into node 1 (negative: export upstream)";
protected
  Integer n = size(P, 1) "Number of nodes";
  Integer nb = size(child, 1) "Number of branches";
  Real vr[size(P, 1)], vi[size(P, 1)] "Node voltages";
  Real jr[size(P, 1)], ji[size(P, 1)] "Current from the parent into each node";
  Real m2 "Squared voltage magnitude of a node";
  Real ur "Real part of the new voltage of a node";
  Real ui "Imaginary part of the new voltage of a node";
  Real d "Change of one node voltage in this iteration";
  Real change "Largest voltage change in this iteration";
  Integer c "Child node of the current branch";
  Integer it "Iterations so far";
  Boolean converged "No voltage moved by more than tol*V_source in the last iteration";
algorithm
  for k in 1:n loop
    assert(P[k] == P[k] and abs(P[k]) < 1e300, "feeder: injection at node " + String(k) + " is not finite (" + String(P[k]) + " W)");
  end for;
  vr := fill(V_source, n);
  vi := zeros(n);
  converged := false;
  change := 0.0;
  it := 0;
  while not converged loop
    it := it + 1;
    assert(it <= maxIter, "feeder: backward-forward sweep did not converge in " + String(maxIter) + " iterations (last change " + String(change) + " V)");
    // backward: J_n = -conj(P_n / V_n), summed from the leaves to the head
    for k in 1:n loop
      m2 := vr[k]^2 + vi[k]^2;
      jr[k] := -P[k]*vr[k]/m2;
      ji[k] := -P[k]*vi[k]/m2;
    end for;
    for b in nb:-1:1 loop
      jr[parent[b]] := jr[parent[b]] + jr[child[b]];
      ji[parent[b]] := ji[parent[b]] + ji[child[b]];
    end for;
    // forward: V_c = V_parent - Z J_c
    change := 0.0;
    for b in 1:nb loop
      c := child[b];
      ur := vr[parent[b]] - (R[b]*jr[c] - X[b]*ji[c]);
      ui := vi[parent[b]] - (R[b]*ji[c] + X[b]*jr[c]);
      d := sqrt((ur - vr[c])^2 + (ui - vi[c])^2);
      change := if d > change then d else change;
      vr[c] := ur;
      vi[c] := ui;
    end for;
    for k in 1:n loop
      // below half the source voltage the injections exceed what the feeder can carry
      assert(sqrt(vr[k]^2 + vi[k]^2) > 0.5*V_source, "feeder: voltage collapse at node " + String(k) + " (|V| = " + String(sqrt(vr[k]^2 + vi[k]^2)) + " V after " + String(it) + " iterations): the injections are more than the feeder can carry");
    end for;
    converged := change <= tol*V_source;
  end while;
  // currents and losses of the converged voltages
  for k in 1:n loop
    m2 := vr[k]^2 + vi[k]^2;
    jr[k] := -P[k]*vr[k]/m2;
    ji[k] := -P[k]*vi[k]/m2;
  end for;
  for b in nb:-1:1 loop
    jr[parent[b]] := jr[parent[b]] + jr[child[b]];
    ji[parent[b]] := ji[parent[b]] + ji[child[b]];
  end for;
  P_loss := 0.0;
  for b in 1:nb loop
    P_loss := P_loss + (jr[child[b]]^2 + ji[child[b]]^2)*R[b];
  end for;
  for k in 1:n loop
    V[k] := sqrt(vr[k]^2 + vi[k]^2);
  end for;
  P_head := vr[1]*jr[1] + vi[1]*ji[1];
annotation (Documentation(info="<html>
<p>
For a radial feeder whose branches are listed in topological order (every parent is node 1 or the
child of an earlier branch), with loop impedances <code>Z = R + jX</code> and PQ injections at unity
power factor:
</p>
<pre>
  current injected at node n   I_n = conj(P_n / V_n)
  backward: J_c = -I_c + sum of J over the children of c   (J: parent -> child)
  forward:  V_c = V_parent - Z_c J_c,  V_1 = V_source
</pre>
<p>
repeated until no node voltage moves by more than <code>tol V_source</code>.  A node below half the
source voltage (beyond the nose of the PV curve) or no convergence in <code>maxIter</code>
iterations stops the simulation with a message naming the node or the iteration count.
</p>
</html>"));
end powerFlow;
