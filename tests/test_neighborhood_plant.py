# SPDX-License-Identifier: BSD-3-Clause
"""The "neighborhood" plant model (csrc/models/neighborhood) run by the
harness: its interface against pyctrl.neighborhood.interface, energy
balances, the feeder and inverter protection, tanks, heat pumps, and
determinism.

Every test writes its own small scenario directory with numpy, following
the contract (scenario.json + profiles.csv, 60 s rows from start to stop),
so nothing here depends on the scenario generator.
"""
import json
import subprocess

import numpy as np
import pytest

import pyctrl
from pyctrl import _paths
from pyctrl.errors import SimulationError
from pyctrl.neighborhood import interface

N = interface.N_DWELLINGS
DAY = 86400.0
START = 76 * DAY            # 2011-03-18 00:00 as seconds since 1 January
GROUPS = ("P_pv_avail", "P_load", "dhw", "T_set", "Q_int")
CP, RHO = 4180.0, 1000.0
NEVER = {"low": -100.0, "high": -99.0}   # the reference hysteresis that never charges


def write_scenario(d, hours, *, start=START, t_out=5.0, i_sol=0.0, pv=0.0, load=300.0, dhw=0.0, t_set=20.0,
                   q_int=200.0):
    """Write a scenario directory; every profile is a scalar, a (rows,) or a (rows, N) array."""
    d.mkdir(parents=True, exist_ok=True)
    rows = int(round(hours * 60))
    t = start + 60.0 * np.arange(rows)

    def col(v):
        return np.broadcast_to(np.asarray(v, dtype=float), (rows,)).copy()

    def block(v):
        v = np.asarray(v, dtype=float)
        if v.ndim == 1 and v.shape[0] == rows:
            v = v[:, None]
        return np.broadcast_to(v, (rows, N)).copy()

    data = np.column_stack([t, col(t_out), col(i_sol)] + [block(v) for v in (pv, load, dhw, t_set, q_int)])
    names = ["time", "T_out", "I_sol_s"] + [f"{g}[{k}]" for g in GROUPS for k in range(1, N + 1)]
    with open(d / "profiles.csv", "w", encoding="utf-8") as f:
        f.write(",".join(names) + "\n")
        for r in data:
            f.write(",".join(repr(float(v)) for v in r) + "\n")
    (d / "scenario.json").write_text(json.dumps({
        "format": 1, "period": "test", "start": start, "stop": start + 60.0 * rows, "step": 60,
        "n_dwellings": N, "seed": 0, "weather": "synthetic", "latitude": 50.8, "longitude": 4.36}))
    return d, start, start + 60.0 * rows, data


def run(d, start, stop, controller="native:dhw_reference", settings=None, **params):
    # pyctrl.simulate, not an import from the submodule: that would rebind the
    # package attribute to the module (see pyctrl/__init__.py).
    return pyctrl.simulate("neighborhood", controller, settings, period=60, start_time=start, stop_time=stop,
                    params={"scenario": str(d), **params})


def hour_of_day(hours):
    return (np.arange(int(round(hours * 60))) / 60.0) % 24


def showers(hours, rng, flow=8.0, minutes=5):
    """A shower per dwelling at 07:xx and 19:xx each day, flow l/min."""
    rows = int(round(hours * 60))
    dhw = np.zeros((rows, N))
    for k in range(N):
        for day in range(int(np.ceil(hours / 24))):
            for h in (7, 19):
                i = int(day * 1440 + h * 60 + rng.integers(0, 50))
                dhw[i:i + minutes, k] = flow
    return dhw[:rows]


@pytest.fixture(scope="module")
def winter_day(tmp_path_factory):
    """One March day: cold night, sun at noon, showers, occupancy set-points, reference control."""
    rng = np.random.default_rng(11)
    hours = 24
    hod = hour_of_day(hours)
    sun = np.clip(np.sin(np.pi * (hod - 7) / 12), 0, None)
    d, start, stop, data = write_scenario(
        tmp_path_factory.mktemp("winter") / "scenario", hours,
        t_out=4 + 4 * np.sin(2 * np.pi * (hod - 9) / 24), i_sol=600 * sun,
        pv=np.outer(sun, rng.uniform(2500, 4200, N)), load=rng.uniform(150, 900, (len(hod), N)),
        dhw=showers(hours, rng), t_set=np.where((hod >= 7) & (hod < 22), 20.0, 16.0), q_int=250.0)
    # Tanks start low enough that the reference control must charge them.
    return d, data, run(d, start, stop, T_tank_start=52.0)


# ---------------------------------------------------------------- interface

def test_names_match_the_python_interface():
    exe = _paths.sim_executable()
    out = subprocess.run([str(exe), "neighborhood", "--describe"], capture_output=True, text=True, check=True)
    desc = json.loads(out.stdout)
    assert desc["measurements"] == interface.measurement_names()
    assert desc["commands"] == interface.command_names()
    assert [p["name"] for p in desc["string_parameters"]] == ["scenario"]
    names = {v["name"] for v in desc["variables"] if v["causality"] == "output"}
    assert {"hp_kwh", "pv_curtailed_kwh", "max_voltage_v", "inverter_trips", "zone_deficit_kh"} <= names


def test_measurements_unpack_with_the_interface(winter_day):
    _, _, r = winter_day
    u = np.array([r[name][10] for name in interface.measurement_names()])
    m = interface.Measurements(u)
    assert m.time == r.time[10]
    assert np.array_equal(m.T_top, [r[f"tank[{k}].T[1]"][10] for k in range(1, N + 1)])
    assert np.array_equal(m.T_bottom, [r[f"tank[{k}].T[8]"][10] for k in range(1, N + 1)])


def test_without_a_scenario_setup_says_how_to_make_one(tmp_path):
    exe = _paths.sim_executable()
    out = subprocess.run([str(exe), "neighborhood", "--controller", "native:dhw_reference", "--period", "60",
                          "--start-time", str(START), "--stop-time", str(START + 3600),
                          "--output", str(tmp_path / "r.csv")], capture_output=True, text=True)
    assert out.returncode != 0
    assert "scenario" in out.stderr and "pyctrl neighborhood scenario" in out.stderr
    with pytest.raises(SimulationError, match="cannot open .*scenario.json"):
        run(tmp_path / "missing", START, START + 3600)


def test_a_profile_column_off_contract_is_named(tmp_path):
    d, start, stop, _ = write_scenario(tmp_path / "s", 1)
    text = (d / "profiles.csv").read_text()
    (d / "profiles.csv").write_text(text.replace("dhw[7]", "dhw7", 1))
    with pytest.raises(SimulationError, match=r'"dhw7", the contract says "dhw\[7\]"'):
        run(d, start, stop)


def test_times_outside_the_scenario_are_refused(tmp_path, capfd):
    d, start, stop, _ = write_scenario(tmp_path / "s", 1)
    with pytest.raises(SimulationError, match="discrete update failed"):
        run(d, start - 3600, stop)
    assert "outside the scenario" in capfd.readouterr().err


# ---------------------------------------------------------------- balances

def test_energy_balance_of_the_tanks_closes(winter_day):
    _, _, r = winter_day
    stored = r["tank_energy_kwh"][-1] - r["tank_energy_kwh"][0]
    heat_in, drawn, lost = r["tank_heat_kwh"][-1], r["draw_kwh"][-1], r["tank_loss_kwh"][-1]
    assert heat_in > 10 and drawn > 10 and lost > 1          # every flow is really there
    assert abs(stored - (heat_in - drawn - lost)) <= 0.01 * (heat_in + drawn + lost)


def test_energy_balance_of_the_zones_closes(winter_day):
    _, _, r = winter_day
    stored = r["zone_energy_kwh"][-1] - r["zone_energy_kwh"][0]
    fh, gain, tank, loss = (r[n][-1] for n in ("fh_heat_kwh", "zone_gain_kwh", "tank_loss_kwh", "zone_loss_kwh"))
    assert fh > 10 and gain > 10 and loss > 10
    assert abs(stored - (fh + gain + tank - loss)) <= 0.01 * (fh + gain + tank + loss)


def test_heat_pump_electricity_is_its_heat_over_its_cop(winter_day):
    _, _, r = winter_day
    heat = r["tank_heat_kwh"][-1] + r["fh_heat_kwh"][-1]
    # rows hold for 60 s: integrate Q/COP over the rows and compare with the plant's integral
    q = np.array([r[f"Q_hp[{k}]"][:-1] for k in range(1, N + 1)])
    p = np.array([r[f"P_hp[{k}]"][:-1] for k in range(1, N + 1)])
    assert q.sum() * 60 / 3.6e6 == pytest.approx(heat, rel=1e-6)
    assert p.sum() * 60 / 3.6e6 == pytest.approx(r["hp_kwh"][-1], rel=1e-6)
    assert 2.0 < heat / r["hp_kwh"][-1] < 5.0                 # a seasonal COP an air-to-water unit reaches


# ---------------------------------------------------------------- heat pump

def map_cop(t_cond, t_out):
    """The C map (heatpump.c) at these points, through tests/c/nbh_hp_probe; its own checks
    against the reference's figures are in tests/test_heatpump_map.py."""
    from test_heatpump_map import probe_path  # the one place that finds the probe
    exe = probe_path()
    lines = "".join(f"cop {float(a)!r} {float(b)!r}\n" for a, b in zip(t_cond, t_out))
    out = subprocess.run([str(exe)], input=lines, capture_output=True, text=True, check=True)
    return np.array([float(x) for x in out.stdout.split()])


def describe_parameters():
    out = subprocess.run([str(_paths.sim_executable()), "neighborhood", "--describe"], capture_output=True,
                         text=True, check=True)
    return {v["name"]: v["start"] for v in json.loads(out.stdout)["variables"] if v["causality"] == "parameter"}


def test_heat_pump_power_and_cop_stay_on_the_map(winter_day):
    _, _, r = winter_day
    t_out = r["T_out"]
    charging = []
    for k in range(1, N + 1):
        q, cop, p, tc, cmd = (r[f"{n}[{k}]"] for n in ("Q_hp", "COP", "P_hp", "T_cond", "dhw_cmd"))
        on = q > 0
        np.testing.assert_allclose(cop[on], map_cop(tc[on], t_out[on]), rtol=1e-12)
        np.testing.assert_allclose(p[on], q[on] / cop[on], rtol=1e-12)
        assert np.all(p[~on] == 0) and np.all(q <= 2600.0)
        assert np.all((cop[on] >= 1.0) & (cop[on] <= 5.0))
        tank = on & (cmd == 1)
        charging += list(p[tank])
        assert np.all((p[tank] > 500.0) & (p[tank] < 2000.0))   # 2.6 kW of heat at COP 1.3-5
    # 1.2 kW electric at 50 degC water (the reference's P_nom); the coil needs the
    # condenser 6 K above its warmest layer, i.e. 55-65 degC while the top is held at
    # 53-55 degC, so on a 0-8 degC day the mean is higher: 1.4-1.7 kW.
    assert len(charging) > 100 and 1200.0 < np.mean(charging) < 1800.0


def test_condenser_water_is_warmer_than_the_layers_it_heats(winter_day):
    """T_cond (fixed at each 60 s instant from the state then) against the tank the plant
    reports at that instant: the warmest coil layer plus the coil's approach, at least T_cond_min."""
    _, _, r = winter_day
    par = describe_parameters()
    first = int(par["hx_first"])
    approach = par["Q_nom"] / (par["m_hp"] * CP) + par["Q_nom"] / par["UA_hx"]
    seen = 0
    for k in range(1, N + 1):
        tc, cmd, q = r[f"T_cond[{k}]"], r[f"dhw_cmd[{k}]"], r[f"Q_hp[{k}]"]
        coil = np.max([r[f"tank[{k}].T[{i}]"] for i in range(first, 11)], axis=0)
        rows = np.flatnonzero((cmd == 1) & (q > 0))
        np.testing.assert_allclose(tc[rows], np.maximum(coil[rows] + approach, par["T_cond_min"]), atol=1e-9)
        seen += len(rows)
        assert np.all(tc[rows] >= 35.0) and np.all(tc[rows] > coil[rows])
    assert seen > 100


def test_reference_control_is_a_hysteresis_on_the_top_sensor(winter_day):
    _, _, r = winter_day
    for k in range(1, N + 1):
        top, cmd = r[f"T_top[{k}]"], r[f"dhw_cmd[{k}]"]
        assert np.all(cmd[top < 53.0] == 1) and np.all(cmd[top > 55.0] == 0)
        assert set(np.unique(cmd)) <= {0.0, 1.0}
    assert r["dhw_cmd[1]"].max() == 1.0


# ---------------------------------------------------------------- tanks

def test_tanks_cool_under_draws_and_cold_draws_are_counted(tmp_path):
    hours = 12
    dhw = np.zeros((hours * 60, N))
    dhw[60::120, :] = 10.0                            # a 10 l/min minute every 2 h ...
    dhw[300:345, :] = 8.0                             # ... and a 45 min shower that empties the tank
    d, start, stop, data = write_scenario(tmp_path / "s", hours, dhw=dhw)
    r = run(d, start, stop, settings=NEVER)          # the heat pump never charges
    energy = r["tank_energy_kwh"]
    top = r["T_top[1]"]
    hot = np.flatnonzero(top < 45.0)[0]               # the row the top fell below 45 degC
    assert r["tank_heat_kwh"][-1] == 0.0
    assert top[-1] < 45.0 < 55.0 == top[0]
    # losses and draws only, until the emptied tank is colder than the zone around it
    assert np.all(np.diff(energy[:hot + 1]) < 0) and np.all(np.diff(top[:hot + 1]) <= 1e-9)
    assert energy[-1] < 0.2 * energy[0]
    # Above 45 degC the valve delivers exactly 45 degC: heat = flow * c_p * (45 - 10).
    expected = (data[:hot, 3 + 2 * N:3 + 3 * N].sum() / 60 * RHO / 1000) * 60 * CP * 35 / 3.6e6
    assert r["draw_kwh"][hot] == pytest.approx(expected, rel=0.01)
    # every dwelling's draws after the shower are cold; each event counts once
    assert N <= r["dhw_cold_draws"][-1] <= N * (1 + 4)
    assert r["dhw_cold_draws"][hot - 1] == 0


# ---------------------------------------------------------------- PV and feeder

def sunny_noon(tmp_path, scale):
    """Clear sky 09:00-15:00, the PV of every dwelling at scale x 4 kW peak, low load, no heat pump."""
    hours = 6
    hod = 9 + np.arange(hours * 60) / 60.0
    sun = np.clip(np.sin(np.pi * (hod - 7) / 12), 0, None)
    return write_scenario(tmp_path, hours, start=START + 9 * 3600, pv=np.outer(sun, np.full(N, 4000.0 * scale)),
                          load=200.0, t_out=15.0, t_set=16.0, i_sol=0.0)


def test_pv_export_lifts_the_far_end_and_inverters_trip_above_253_v(tmp_path):
    d, start, stop, data = sunny_noon(tmp_path / "s", 1.0)
    r = run(d, start, stop, settings=NEVER)
    assert r["inverter_trips"][-1] > 0 and r["max_voltage_v"][-1] > 253.0
    v_far = r["V[32]"]                                  # dwelling 32 sits at node 33, 480 m out
    trips = r["inverter_trips"]
    first = np.flatnonzero(trips > 0)[0]
    # the morning: more sun, more export, higher voltage at the far end, up to the first trip
    assert first > 30 and np.all(np.diff(v_far[:first]) > 0) and v_far[0] > 230.0
    assert v_far[first - 1] > 250.0
    for k in range(1, N + 1):
        on, v, p = r[f"pv_on[{k}]"], r[f"V[{k}]"], r[f"P_pv[{k}]"]
        # a connected inverter that produces never sees more than 253 V after the check
        assert np.all(v[(on == 1) & (p > 0)] <= 253.0)
        for i in np.flatnonzero((on[:-1] == 1) & (on[1:] == 0)) + 1:
            # off for 300 s: the rows at +0..+240 s, then it reconnects or trips again at once
            assert np.all(on[i:i + 5] == 0)
            if i + 5 < len(on):
                assert on[i + 5] == 1 or trips[i + 5] > trips[i + 4]
    # curtailment is exactly the available PV while tripped (rows hold for 60 s)
    avail = data[:, 3:3 + N]
    produced = np.array([r[f"P_pv[{k}]"][:-1] for k in range(1, N + 1)]).T
    assert produced.sum() * 60 / 3.6e6 == pytest.approx(r["pv_produced_kwh"][-1], rel=1e-12)
    curtailed = (avail - produced).sum() * 60 / 3.6e6
    assert curtailed > 0
    assert curtailed == pytest.approx(r["pv_curtailed_kwh"][-1], rel=1e-12)
    assert r["ohmic_loss_kwh"][-1] > 0


def test_less_pv_means_no_trip(tmp_path):
    d, start, stop, _ = sunny_noon(tmp_path / "s", 0.5)
    r = run(d, start, stop, settings=NEVER)
    assert r["inverter_trips"][-1] == 0 and r["pv_curtailed_kwh"][-1] == 0.0
    assert 235.0 < r["max_voltage_v"][-1] <= 253.0


def test_without_pv_nothing_is_curtailed(tmp_path):
    d, start, stop, _ = write_scenario(tmp_path / "s", 6, pv=0.0, load=800.0, dhw=0.0)
    r = run(d, start, stop, settings={"low": 56.0, "high": 57.0})   # heat pumps charging: more load
    assert r["pv_curtailed_kwh"][-1] == 0.0 and r["pv_produced_kwh"][-1] == 0.0
    assert r["inverter_trips"][-1] == 0
    assert r["max_voltage_v"][-1] == 230.0                # only consumption: every node sags
    assert r["V[32]"].max() < 230.0 and r["export_kwh"][-1] == 0.0
    assert r["import_kwh"][-1] == pytest.approx(
        r["consumption_kwh"][-1] + r["ohmic_loss_kwh"][-1], rel=1e-6)


# ---------------------------------------------------------------- determinism

def test_same_inputs_give_the_same_result(tmp_path):
    d, start, stop, _ = sunny_noon(tmp_path / "s", 1.0)
    a = run(d, start, stop, T_tank_start=53.5)
    b = run(d, start, stop, T_tank_start=53.5)
    assert a.names == b.names and np.array_equal(a.data, b.data)
    assert a["inverter_trips"][-1] > 0 and a["hp_kwh"][-1] > 0     # a run with events in it


def test_parameters_are_checked_once_at_setup(tmp_path):
    d, start, stop, _ = write_scenario(tmp_path / "s", 1)
    with pytest.raises(SimulationError, match="hx_first=0 is outside its range"):
        run(d, start, stop, hx_first=0)
    with pytest.raises(SimulationError, match="hx_first must be a layer number 1..10, got 2.5"):
        run(d, start, stop, hx_first=2.5)
    with pytest.raises(SimulationError, match=r"T_cond_max \(40\) must be above T_cond_min \(45\)"):
        run(d, start, stop, T_cond_min=45, T_cond_max=40)
    with pytest.raises(SimulationError, match=r"C_slab=0 is outside its range \(0, inf\) J/K"):
        run(d, start, stop, C_slab=0)
