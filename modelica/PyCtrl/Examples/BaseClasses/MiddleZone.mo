within PyCtrl.Examples.BaseClasses;
model MiddleZone "Zone between two others: no end wall"
  // SPDX-License-Identifier: BSD-3-Clause
  extends PartialZone;
equation
  Q_end = 0;
  Q_sun_end = 0;
  Q_out_end = 0;
  U_end = 0;
annotation (Documentation(info="<html>
<p>Zone 2 of the building: exterior walls south and north only; the internal walls to zones 1 and 3
are outside it and enter through <code>Q_flow</code>.</p>
</html>"));
end MiddleZone;
