within PyCtrl.Examples.BaseClasses;
model WestEndZone "Zone at the west end of the row: adds the west wall"
  // SPDX-License-Identifier: BSD-3-Clause
  extends PartialZone;
  PyCtrl.Examples.BaseClasses.Construction wall_w(
    A=depth*height, d=wall_s.d, lambda=wall_s.lambda, rho=wall_s.rho, c=wall_s.c,
    nCells={1, 3, 3, 2}, h_a=h_in, R_b=1/h_out, alpha_b=alpha_wall,
    T_a=T_air, T_b=T_out, I_b=I[3]) "West wall"
    annotation (Placement(transformation(extent={{-80,-10},{-60,10}})));
equation
  Q_end = wall_w.Q_a;
  Q_sun_end = wall_w.Q_sun;
  Q_out_end = wall_w.Q_sun - wall_w.Q_b;
  U_end = wall_w.U;
annotation (Documentation(info="<html>
<p>Zone 1 of the building: exterior walls south, north and west.</p>
</html>"));
end WestEndZone;
