within PyCtrl.Examples;
model Hydronic "Three-zone building heated by a boiler, mains and a radiator per zone, valves switched by the Python hysteresis"
  // SPDX-License-Identifier: BSD-3-Clause
  // The Modelica twin of the C model "hydronic" of pyctrl-sim
  // (csrc/models/hydronic/model.c): the building of Building with a
  // hydronic system instead of ideal heaters; same parameters, equations
  // and weather (tests/test_omc_twins.py compares them sample by sample).
  extends PyCtrl.Examples.BaseClasses.PartialThreeZoneBuilding;
  parameter Real T_sup_set(unit="degC") = 65.0 "Supply temperature set-point of the generator";
  parameter Real Q_gen_max(unit="W") = 9000.0 "Maximum heat output of the generator";
  parameter Real dT_gen(unit="K") = 2.0 "Proportional band of the generator's modulation";
  parameter Real C_gen(unit="J/K") = 2.1e5 "Heat capacity of the generator (water volume and metal)";
  parameter Real UA_gen(unit="W/K") = 3.0 "Jacket loss coefficient of the generator to the plant room";
  parameter Real T_plant(unit="degC") = 15.0 "Plant room temperature (around generator and mains)";
  parameter Real C_pipe(unit="J/K") = 3.0e4 "Heat capacity of each main (supply, return; water and steel)";
  parameter Real UA_pipe(unit="W/K") = 4.0 "Heat loss coefficient of each main to the plant room";
  parameter Real cp_w(unit="J/(kg.K)") = 4184.0 "Specific heat of water";
  parameter Real m_nom(unit="kg/s") = 0.06 "Water flow through a radiator with its valve fully open";
  parameter Real Q_rad_nom(unit="W") = 2500.0 "Radiator nominal output at dT_nom (EN 442)";
  parameter Real dT_nom(unit="K") = 50.0 "Radiator nominal excess temperature (75/65/20 degC)";
  parameter Real n_rad(unit="1") = 1.3 "Radiator exponent (EN 442)";
  parameter Real C_rad(unit="J/K") = 6.0e4 "Heat capacity of each radiator (water and metal)";
  parameter Real T_water_start(unit="degC") = 40.0 "Initial temperature of all water volumes";
  parameter Real samplePeriod(unit="s") = 900 "Time between two calls of the controller";
  constant Integer NP = 2 "Volumes per main";
  constant Integer NR = 3 "Segments per radiator";

  replaceable PyCtrl.Blocks.SampledController con(
    target="pyctrl.controllers:Hysteresis",
    settings="{\"low\": 20, \"high\": 21}",
    nu=3,
    ny=3,
    samplePeriod=samplePeriod) constrainedby PyCtrl.Interfaces.PartialSampledController(
    nu=3, ny=3, samplePeriod=samplePeriod)
    "Hysteresis in Python per zone: valve open below 20 degC, closed above 21 degC"
    annotation (Placement(transformation(extent={{-10,50},{10,70}})));

  Real T_gen(unit="degC", start=T_water_start, fixed=true) "Generator water temperature (leaves to the supply main)";
  Real T_sup[NP](each unit="degC", each start=T_water_start, each fixed=true)
    "Supply main volumes (C: supply.T[i]), the last one feeds the radiators";
  Real T_ret[NP](each unit="degC", each start=T_water_start, each fixed=true)
    "Return main volumes (C: return.T[i]), the last one feeds the generator";
  Real T_rad[3, NR](each unit="degC", each start=T_water_start, each fixed=true)
    "Radiator segments (C: radZ.T[j]), from inlet to outlet";
  Real E_heat(unit="kWh", start=0, fixed=true) "Heat produced by the generator since the start";

  Real y1(unit="1") = con.y[1] "Radiator valve zone 1 (0 closed .. 1 open, held between samples)";
  Real y2(unit="1") = con.y[2] "Radiator valve zone 2 (0 closed .. 1 open, held between samples)";
  Real y3(unit="1") = con.y[3] "Radiator valve zone 3 (0 closed .. 1 open, held between samples)";
  Real m_z[3](each unit="kg/s") "Water flow through each radiator";
  Real m_flow(unit="kg/s") "Water flow through the generator";
  Real q_seg[3, NR](each unit="W") "Heat from each radiator segment to the zone air";
  Real Q1(unit="W") = Q_zone[1] "Heat from radiator 1 to zone 1";
  Real Q2(unit="W") = Q_zone[2] "Heat from radiator 2 to zone 2";
  Real Q3(unit="W") = Q_zone[3] "Heat from radiator 3 to zone 3";
  Real Q_gen(unit="W") "Heat output of the generator";
  Real T_mix(unit="degC") "Return manifold temperature, mixed from the radiator outlets";
  Real T_supply(unit="degC") = T_sup[NP] "Supply temperature at the radiators";
  Real T_return(unit="degC") = T_ret[NP] "Return temperature at the generator";
  Real U(unit="kWh") = U_building + (C_gen*T_gen + C_pipe/NP*(sum(T_sup) + sum(T_ret)) + C_rad/NR*sum(T_rad))/3.6e6
    "Heat stored in the model, sum of C*T (relative to 0 degC)";

protected
  Real T_air[3](each unit="degC") = {T1, T2, T3} "Zone air temperatures";

equation
  con.u = {T1, T2, T3};
  for z in 1:3 loop
    // A valve cannot open more than fully, nor reverse the flow.
    m_z[z] = min(max(con.y[z], 0), 1)*m_nom;
    for j in 1:NR loop
      // EN 442: Q = Q_rad_nom/NR * sign(dT) abs(dT/dT_nom)^n_rad, dT = T_rad - T_air.
      q_seg[z, j] = noEvent(if T_rad[z, j] - T_air[z] >= 0 then 1 else -1)
                    *Q_rad_nom/NR*noEvent(abs(T_rad[z, j] - T_air[z])/dT_nom)^n_rad;
    end for;
    Q_zone[z] = sum(q_seg[z, :]);
  end for;
  m_flow = sum(m_z);
  // Mixing at the return manifold; without flow the value does not matter,
  // it is kept finite.
  T_mix = noEvent(if m_flow > 0 then m_z*T_rad[:, NR]/m_flow else T_ret[1]);
  Q_gen = Q_gen_max*noEvent(min(max((T_sup_set - T_gen)/dT_gen, 0), 1));

  // Upwind finite volumes: generator -> supply main -> radiators -> return main.
  C_gen*der(T_gen) = Q_gen + m_flow*cp_w*(T_ret[NP] - T_gen) - UA_gen*(T_gen - T_plant);
  for i in 1:NP loop
    C_pipe/NP*der(T_sup[i]) = m_flow*cp_w*((if i == 1 then T_gen else T_sup[i - 1]) - T_sup[i])
                              - UA_pipe/NP*(T_sup[i] - T_plant);
    C_pipe/NP*der(T_ret[i]) = m_flow*cp_w*((if i == 1 then T_mix else T_ret[i - 1]) - T_ret[i])
                              - UA_pipe/NP*(T_ret[i] - T_plant);
  end for;
  for z in 1:3 loop
    for j in 1:NR loop
      C_rad/NR*der(T_rad[z, j]) = m_z[z]*cp_w*((if j == 1 then T_sup[NP] else T_rad[z, j - 1]) - T_rad[z, j])
                                  - q_seg[z, j];
    end for;
  end for;
  Q_plant_loss = UA_gen*(T_gen - T_plant) + UA_pipe/NP*(sum(T_sup) + sum(T_ret) - 2*NP*T_plant);
  der(E_heat) = Q_gen/3.6e6;

annotation (
  experiment(StartTime=0, StopTime=604800, Tolerance=1e-6, Interval=900),
  Documentation(info="<html>
<p>
The three-zone building of
<a href=\"modelica://PyCtrl.Examples.BaseClasses.PartialThreeZoneBuilding\">PartialThreeZoneBuilding</a>
heated by a hydronic system: a modulating generator (boiler) with a water volume feeds a supply main
(<code>NP = 2</code> volumes), three radiators in parallel (<code>NR = 3</code> segments each, one valve per
zone) and a return main back to it.  Upwind finite volumes:
</p>
<pre>
  m_z   = clamp(y_z, 0, 1) * m_nom                  valve of zone z, kg/s
  m     = m_1 + m_2 + m_3                           through generator and mains
  Q_gen = Q_gen_max * clamp((T_sup_set - T_gen) / dT_gen, 0, 1)
  C_gen der(T_gen) = Q_gen + m cp_w (T_ret,NP - T_gen) - UA_gen (T_gen - T_plant)
  C_p/NP der(T_sup,i) = m cp_w (T_sup,i-1 - T_sup,i) - UA_p/NP (T_sup,i - T_plant), T_sup,0 = T_gen
  C_r/NR der(T_rz,j)  = m_z cp_w (T_rz,j-1 - T_rz,j) - Q_rz,j,  T_rz,0 = T_sup,NP
  Q_rz,j = Q_rad_nom/NR * sign(dT) |dT / dT_nom|^n_rad, dT = T_rz,j - T_air,z   (EN 442)
  C_p/NP der(T_ret,i) = m cp_w (T_ret,i-1 - T_ret,i) - UA_p/NP (T_ret,i - T_plant),
          T_ret,0 = sum_z m_z T_rz,NR / m   (mixing at the return manifold)
</pre>
<p>
The radiator heat goes to the zone air.  The valves <code>y1, y2, y3</code> are switched every
<code>samplePeriod</code> by the Python hysteresis <code>pyctrl.controllers:Hysteresis</code> (open below
20 degC, closed above 21 degC) on <code>T1, T2, T3</code>.  167 states, as the C model <code>hydronic</code>
of <code>pyctrl-sim</code>, of which this is the twin.  The C states <code>supply.T[i]</code>,
<code>return.T[i]</code>, <code>radZ.T[j]</code> are <code>T_sup[i]</code>, <code>T_ret[i]</code>,
<code>T_rad[Z, j]</code> here (<code>return</code> is a Modelica keyword).  The generator and main losses
count in <code>E_out</code>, so that <code>E_heat + E_sun - E_out = U(t) - U(0)</code>.
</p>
<p>
The clamps and the radiator law are written with <code>noEvent</code>, as the C model has no events
either.  Simulate it with <code>Resources/Scripts/OpenModelica/Hydronic.mos</code>; it needs the Modelica
Standard Library 4.1.0.  The controller can be replaced as in
<a href=\"modelica://PyCtrl.Examples.Building\">Building</a>.
</p>
</html>"),
  Icon(coordinateSystem(extent={{-100,-100},{100,100}}), graphics={
    Rectangle(extent={{-100,-100},{100,100}}, lineColor={0,0,127}, fillColor={255,255,255},
      fillPattern=FillPattern.Solid, radius=25),
    Rectangle(extent={{-80,30},{-30,-60}}, lineColor={0,0,0}, fillColor={230,230,230}, fillPattern=FillPattern.Solid),
    Rectangle(extent={{-30,30},{20,-60}}, lineColor={0,0,0}, fillColor={230,230,230}, fillPattern=FillPattern.Solid),
    Rectangle(extent={{20,30},{70,-60}}, lineColor={0,0,0}, fillColor={230,230,230}, fillPattern=FillPattern.Solid),
    Rectangle(extent={{-85,40},{75,30}}, lineColor={0,0,0}, fillColor={200,120,90}, fillPattern=FillPattern.Solid),
    Line(points={{-75,-50},{65,-50}}, color={255,0,0}, thickness=1),
    Line(points={{-75,-40},{65,-40}}, color={0,0,255}, thickness=1),
    Text(extent={{-60,90},{60,55}}, textColor={0,0,127}, textString="Py")}),
  Diagram(coordinateSystem(extent={{-100,-100},{100,100}})));
end Hydronic;
