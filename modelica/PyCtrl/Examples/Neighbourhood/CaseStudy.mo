within PyCtrl.Examples.Neighbourhood;
model CaseStudy "The paper's neighbourhood: 33 dwellings on the IEEE 34-node LV feeder, the DHW commands from a Python controller"
  // SPDX-License-Identifier: BSD-3-Clause
  // The Modelica twin of the C plant "neighborhood" of pyctrl-sim
  // (csrc/models/neighborhood/model.c): same parts, parameters, instants
  // and interface (python/pyctrl/neighborhood/interface.py);
  // tests/test_omc_neighbourhood.py compares the two sample by sample.
  //
  // At each instant t0 + k step, as the C plant and its harness do:
  //   1. the profile row advances, the heat pumps fix their operating
  //      points, the thermostats their demand, the valves their mix;
  //   2. inverters reconnect, the feeder is solved (check), inverters trip;
  //   3. the controller is called with the measurements of the commands in
  //      force before the call (the feeder "meas");
  //   4. its commands select each heat pump's mode; the feeder "grid" is the
  //      operating point until the next instant.
  parameter String scenario = "" "Scenario folder written by `pyctrl neighborhood scenario` (profiles.csv)";
  parameter PyCtrl.Examples.Neighbourhood.Parameters par "Parameters of the plant, the same for all dwellings";
  constant Integer N = 33 "Dwellings, at feeder nodes 2..34";
  parameter Real step(unit="s") = 60.0 "Profile step = period of the plant's instants";
  parameter Real samplePeriod(unit="s") = 60.0 "Time between two calls of the controller";
  final parameter Real t0(unit="s") = prof.t0 "Start of the scenario (its first row)";

  replaceable PyCtrl.Blocks.SampledController con(
    target="reference",
    settings="{}",
    nu=2 + 8*N,
    ny=N,
    samplePeriod=samplePeriod,
    startTime=t0) constrainedby PyCtrl.Interfaces.PartialSampledController(
    nu=2 + 8*N, ny=N, samplePeriod=samplePeriod, startTime=t0)
    "DHW controller in Python: the reference 53-55 degC hysteresis unless replaced or overridden"
    annotation (Placement(transformation(extent={{-10,60},{10,80}})));
  PyCtrl.Examples.Neighbourhood.Profiles prof(scenario=scenario, n=N, step=step) "The scenario's profiles"
    annotation (Placement(transformation(extent={{-90,-10},{-70,10}})));
  PyCtrl.Examples.Neighbourhood.Dwelling dw[N](each par=par, each t0=t0, each step=step) "The dwellings"
    annotation (Placement(transformation(extent={{-40,-10},{-20,10}})));
  PyCtrl.Examples.Neighbourhood.Feeder check(V_source=par.V_source)
    "Feeder for the inverters' check: reconnected inverters producing, commands in force before the call"
    annotation (Placement(transformation(extent={{20,-50},{40,-30}})));
  PyCtrl.Examples.Neighbourhood.Feeder meas(V_source=par.V_source)
    "Feeder after the trips, commands in force before the call: what the controller measures"
    annotation (Placement(transformation(extent={{20,-80},{40,-60}})));
  PyCtrl.Examples.Neighbourhood.Feeder grid(V_source=par.V_source)
    "Feeder at the operating point: after the trips and the controller's call"
    annotation (Placement(transformation(extent={{20,-20},{40,0}})));

  // the C plant's outputs, by their names
  Real T_out(unit="degC") = prof.T_out "Outdoor air temperature";
  Real T_top[N](each unit="degC") = dw.tank.T_top "DHW tank temperature at the top sensor (layer 1 of 10)";
  Real T_bottom[N](each unit="degC") = dw.tank.T_bottom "DHW tank temperature at the bottom sensor (layer 8 of 10)";
  Real V[N](each unit="V") = grid.V[2:N + 1] "Voltage magnitude at the dwelling's feeder connection";
  Real P_pv[N](each unit="W") = dw.pv.P_pv "PV power injected by the inverter (0 while it is tripped)";
  Real pv_on[N](each unit="1") = dw.pv.pv_on "1 while the PV inverter is connected, 0 while tripped";
  Real P_load[N](each unit="W") = prof.P_load "Household (appliance and lighting) electric power";
  Real P_hp[N](each unit="W") = dw.hp.P_el "Heat pump electric power";
  Real dhw_cmd[N](each unit="1") = dw.hp.dhw "DHW command in force (1: heat pump charges the tank)";
  Real COP[N](each unit="1") = dw.hp.COP "Heat pump COP at its operating point (0 while idle)";
  Real Q_hp[N](each unit="W") = dw.hp.Q "Heat pump heat output (to the tank or the floor heating)";
  Real T_cond[N](each unit="degC") = dw.hp.T_cond "Water leaving the heat pump's condenser in the mode in force";
  Real T_zone[N](each unit="degC") = dw.zone.T_air "Zone air temperature";
  // the measurements before the call: the commands in force until it returns
  Real cmdBefore[N](each unit="1") = pre(con.y) "Commands in force before the controller's call at a sample";
  Real P_hp_before[N](each unit="W") = {if noEvent(cmdBefore[k] >= 0.5) then dw[k].hp.P_dhw else dw[k].hp.P_fh for k in 1:N}
    "Heat pump electric power under the commands before the call";

  // Energies whose rates change only at events are summed there, as the C
  // plant sums them, exactly (rate x interval): as states they would make
  // omc's Newton matrix dense (its sparsity analysis follows the events'
  // equations back to every state).  J since the start at the last instant.
  discrete Real tLast(unit="s", start=0, fixed=true) "Last instant";
  discrete Real e[10](each unit="J", each start=0, each fixed=true)
    "At the last instant: heat pumps, tank heat, floor-heating heat, ohmic loss, import, export, household, PV, curtailed PV, zone gains";
  discrete Real r[10](each unit="W", each start=0, each fixed=true) "Their rates since the last instant (in the order of e)";
  Real E[10](each unit="kWh") = (e + r*(time - tLast))/3.6e6 "The same energies now, kWh since the start";
  Real E_hp_el(unit="kWh") = E[1] "Heat pump electricity of all dwellings since the start";
  Real E_tank_heat(unit="kWh") = E[2] "Heat the heat pumps put into the tanks since the start";
  Real E_fh_heat(unit="kWh") = E[3] "Heat the heat pumps put into the floor heating since the start";
  Real E_ohmic_loss(unit="kWh") = E[4] "Ohmic losses of the feeder since the start";
  Real E_import(unit="kWh") = E[5] "Energy imported at the feeder head since the start";
  Real E_export(unit="kWh") = E[6] "Energy exported at the feeder head since the start";
  Real E_household(unit="kWh") = E[7] "Household electricity since the start";
  Real E_pv(unit="kWh") = E[8] "PV energy injected since the start";
  Real E_curtailed(unit="kWh") = E[9] "PV energy lost while inverters were tripped";
  Real E_gain(unit="kWh") = E[10] "Solar and internal gains of all zones since the start";

  // the neighbourhood's metrics, as the C plant names them
  Real hp_kwh(unit="kWh") = E_hp_el "Heat pump electricity since the start";
  Real household_kwh(unit="kWh") = E_household "Household electricity since the start";
  Real consumption_kwh(unit="kWh") = E_hp_el + E_household "Heat pumps plus households since the start";
  Real pv_produced_kwh(unit="kWh") = E_pv "PV energy injected since the start";
  Real pv_curtailed_kwh(unit="kWh") = E_curtailed "PV energy lost while inverters were tripped";
  Real ohmic_loss_kwh(unit="kWh") = E_ohmic_loss "Feeder ohmic losses since the start";
  Real import_kwh(unit="kWh") = E_import "Energy imported at the feeder head since the start";
  Real export_kwh(unit="kWh") = E_export "Energy exported at the feeder head since the start";
  Real self_consumption_head(unit="1") = if noEvent(E_pv > 0.0) then 1.0 - E_export/E_pv else 0.0
    "1 - export at the feeder head / PV produced (0 without PV)";
  Real dhw_cold_draws(unit="1") = sum(dw.tank.coldDraws) "Draw events delivered below T_mix at some instant";
  Real zone_deficit_kh(unit="K.h") = sum({max(dw[k].zone.deficit, 0.0) for k in 1:N})
    "Zone temperature deficit below T_set, all dwellings";
  discrete Real max_voltage_v(unit="V", start=0, fixed=true) "Highest node voltage of any operating point so far";
  Real inverter_trips(unit="1") = sum(dw.pv.trips) "Inverter disconnections so far";
  Real tank_heat_kwh(unit="kWh") = E_tank_heat "Heat put into the tanks since the start";
  Real draw_kwh(unit="kWh") = sum(dw.tank.E_draw) "Heat drawn at the taps since the start";
  Real tank_loss_kwh(unit="kWh") = sum(dw.tank.E_loss) "Tank heat losses since the start";
  Real tank_energy_kwh(unit="kWh") = sum(dw.tank.E) "Heat stored in all tanks above cold water";
  Real fh_heat_kwh(unit="kWh") = E_fh_heat "Heat put into the floor heating since the start";
  Real zone_gain_kwh(unit="kWh") = E_gain "Solar and internal gains of all zones since the start";
  Real zone_loss_kwh(unit="kWh") = sum(dw.zone.E_loss) "Heat loss of all zones to outdoors since the start";
  Real zone_energy_kwh(unit="kWh") = sum({par.C_air*dw[k].zone.T_air + par.C_mass*dw[k].zone.T_mass
    + par.C_slab*dw[k].zone.T_slab for k in 1:N})/3.6e6 "Heat in all zones (air, mass, slab) above 0 degC";
  Real P_loss(unit="W") = grid.P_loss "Feeder ohmic losses now";
  Real P_head(unit="W") = grid.P_head "Power imported at the feeder head now (negative: export)";
  Real V_max(unit="V") = max(grid.V) "Highest node voltage now";

equation
  for k in 1:N loop
    connect(prof.T_out, dw[k].T_out);
    connect(prof.I_sol, dw[k].I_sol);
    connect(prof.P_pv_avail[k], dw[k].P_pv_avail);
    connect(prof.P_load[k], dw[k].P_load);
    connect(prof.dhw[k], dw[k].dhw);
    connect(prof.T_set[k], dw[k].T_set);
    connect(prof.Q_int[k], dw[k].Q_int);
    dw[k].dhwCmd = con.y[k];
    dw[k].dhwCmdPre = cmdBefore[k];
    connect(check.V[k + 1], dw[k].V_check);
    connect(dw[k].P_net, grid.P[k + 1]);
    check.P[k + 1] = dw[k].pv.P_check - prof.P_load[k] - P_hp_before[k];
    meas.P[k + 1] = dw[k].pv.P_pv - prof.P_load[k] - P_hp_before[k];
  end for;
  check.P[1] = 0.0;
  meas.P[1] = 0.0;
  grid.P[1] = 0.0;

  // the interface's order: time, T_out, then each quantity for dwellings 1..N
  con.u = cat(1, {time, prof.T_out}, T_top, T_bottom, meas.V[2:N + 1], P_pv, pv_on, P_load, P_hp_before,
    {if noEvent(cmdBefore[k] >= 0.5) then 1.0 else 0.0 for k in 1:N});

  when sample(t0, step) then
    // the rates in force since the last instant, then those from now on
    // (after the controller's call: con.y directly, not pre)
    tLast = time;
    e = pre(e) + pre(r)*(time - pre(tLast));
    r = {sum(P_hp), sum({dw[k].hp.dhw*dw[k].hp.q_dhw for k in 1:N}), sum({(1.0 - dw[k].hp.dhw)*dw[k].hp.q_fh for k in 1:N}),
      grid.P_loss, max(grid.P_head, 0.0), max(-grid.P_head, 0.0), sum(prof.P_load), sum(P_pv),
      sum(dw.pv.P_curtailed), N*par.A_sol*prof.I_sol + sum(prof.Q_int)};
  end when;

  // every operating point the C plant solves at an instant: before the
  // trips, after them, after the controller's call
  when sample(t0, step) then
    max_voltage_v = max({pre(max_voltage_v), max(check.V), max(meas.V), max(grid.V)});
  end when;

annotation (
  experiment(StartTime=6566400, StopTime=6825600, Tolerance=1e-6, Interval=60),
  Documentation(info="<html>
<p>
The neighbourhood of the case study in Modelica: 33 <a href=\"modelica://PyCtrl.Examples.Neighbourhood.Dwelling\">Dwelling</a>s
at nodes 2..34 of the IEEE 34-node LV <a href=\"modelica://PyCtrl.Examples.Neighbourhood.Feeder\">Feeder</a>, driven by
the <a href=\"modelica://PyCtrl.Examples.Neighbourhood.Profiles\">Profiles</a> of a scenario folder, the DHW command of
every heat pump set each <code>samplePeriod</code> (60 s) by a Python controller through
<a href=\"modelica://PyCtrl.Blocks.SampledController\">SampledController</a>.  It is the twin of the C plant
<code>neighborhood</code> of <code>pyctrl-sim</code>: same equations, parameters, instants and interface.
</p>
<p>
<b>Interface</b> (<code>python/pyctrl/neighborhood/interface.py</code>, the one definition):
<code>con.u</code> = time, T_out, then T_top, T_bottom, V, P_pv, pv_on, P_load, P_hp, dhw_cmd for dwellings 1..33
(266 values); <code>con.y</code> = dhw_cmd for dwellings 1..33.  The measurements at a sample are those of the
commands in force before the call (as the C harness measures before it exchanges); the variables
<code>V</code>, <code>P_hp</code>, <code>dhw_cmd</code> of the result are those after it.
</p>
<p>
<b>Controllers</b>: <code>con.target</code> and <code>con.settings</code> are string parameters:
<code>reference</code>, <code>clock_dhw</code> (<code>{\"delta_T\": 5}</code>), <code>vgrid_var</code>
(<code>{\"delta_T\": 5}</code>), <code>market_mpc</code> (<code>{\"scenario\": \"DIR\"}</code>), or any pyctrl
target.  The compiled model takes new ones without compiling again (<code>-overrideFile</code>).
</p>
<p>
<b>Running it</b>: write a scenario with <code>pyctrl neighborhood scenario --period winter --seed 0 --output DIR</code>
and simulate from its start to its stop (the <code>experiment</code> annotation is the winter period) with
<code>-override=scenario=DIR</code>; <code>Resources/Scripts/OpenModelica/Neighbourhood.mos</code> does it, and
<code>pyctrl neighborhood run --plant modelica</code> runs one case and writes the C plant's
<code>metrics.json</code>.  Integrate with IDA (<code>method=\"ida\"</code>): its sparse solver suits the 600
states, most of which couple only inside their dwelling.
</p>
<p>
The metrics (<code>hp_kwh</code>, <code>consumption_kwh</code>, <code>pv_curtailed_kwh</code>,
<code>ohmic_loss_kwh</code>, <code>inverter_trips</code>, ...) are running totals from the start, as in the C
plant.  Every energy whose rate changes only at events (all electric ones and the heat pumps' heat,
<code>E</code>) is summed at the instants, rate times interval, which is exact; integrated as states
they would couple every dwelling in the integrator's Newton matrix, because omc's sparsity analysis
follows the equations of the events back to the states.  For the same reason the heat pumps' heat
flows follow <code>pre(con.y)</code> (the same value once an event is over).
</p>
</html>"),
  Icon(coordinateSystem(extent={{-100,-100},{100,100}}), graphics={
    Rectangle(extent={{-100,-100},{100,100}}, lineColor={0,0,127}, fillColor={255,255,255},
      fillPattern=FillPattern.Solid, radius=25),
    Line(points={{-80,-60},{80,-60}}, color={0,0,0}, thickness=0.5),
    Polygon(points={{-75,-20},{-55,0},{-35,-20},{-75,-20}}, lineColor={0,0,0}, fillColor={0,0,160}, fillPattern=FillPattern.Solid),
    Rectangle(extent={{-70,-20},{-40,-50}}, lineColor={0,0,0}, fillColor={230,230,230}, fillPattern=FillPattern.Solid),
    Polygon(points={{-20,-20},{0,0},{20,-20},{-20,-20}}, lineColor={0,0,0}, fillColor={0,0,160}, fillPattern=FillPattern.Solid),
    Rectangle(extent={{-15,-20},{15,-50}}, lineColor={0,0,0}, fillColor={230,230,230}, fillPattern=FillPattern.Solid),
    Polygon(points={{35,-20},{55,0},{75,-20},{35,-20}}, lineColor={0,0,0}, fillColor={0,0,160}, fillPattern=FillPattern.Solid),
    Rectangle(extent={{40,-20},{70,-50}}, lineColor={0,0,0}, fillColor={230,230,230}, fillPattern=FillPattern.Solid),
    Line(points={{-55,-50},{-55,-60}}, color={0,0,0}),
    Line(points={{0,-50},{0,-60}}, color={0,0,0}),
    Line(points={{55,-50},{55,-60}}, color={0,0,0}),
    Text(extent={{-60,90},{60,30}}, textColor={0,0,127}, textString="Py")}),
  Diagram(coordinateSystem(extent={{-100,-100},{100,100}})));
end CaseStudy;
