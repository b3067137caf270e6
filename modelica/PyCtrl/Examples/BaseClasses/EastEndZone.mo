within PyCtrl.Examples.BaseClasses;
model EastEndZone "Zone at the east end of the row: adds the east wall"
  // SPDX-License-Identifier: BSD-3-Clause
  extends PartialZone;
  PyCtrl.Examples.BaseClasses.Construction wall_e(
    A=depth*height, d=wall_s.d, lambda=wall_s.lambda, rho=wall_s.rho, c=wall_s.c,
    nCells={1, 3, 3, 2}, h_a=h_in, R_b=1/h_out, alpha_b=alpha_wall,
    T_a=T_air, T_b=T_out, I_b=I[4]) "East wall"
    annotation (Placement(transformation(extent={{60,-10},{80,10}})));
equation
  Q_end = wall_e.Q_a;
  Q_sun_end = wall_e.Q_sun;
  Q_out_end = wall_e.Q_sun - wall_e.Q_b;
  U_end = wall_e.U;
annotation (Documentation(info="<html>
<p>Zone 3 of the building: exterior walls south, north and east.</p>
</html>"));
end EastEndZone;
