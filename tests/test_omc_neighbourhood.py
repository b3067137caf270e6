# SPDX-License-Identifier: BSD-3-Clause
"""The neighbourhood in OpenModelica (PyCtrl.Examples.Neighbourhood.CaseStudy) agrees with the C plant.

Both plants run the same scenario folder (winter, seed 0, synthetic weather) over the first
``WINDOW_H`` hours of the winter period (``PYCTRL_NBH_OMC_HOURS``, default 24: the first 12 h,
a night, hold two switchings of the reference) at a relative tolerance of 1e-6
(``PYCTRL_NBH_OMC_RTOL``), each with the same Python controller called every 60 s:

- under the reference hysteresis, under MarketMPC (its perfect predictions from the scenario
  folder) and under Clock_DHW; under the reference and VGrid_var with the inverters' trip
  voltage lowered to ``V_TRIP_LOW`` on both sides, so that trips and curtailment happen in
  winter too (the synthetic winter's highest voltage is 250 V);
- the DHW commands are identical at every sample, except where an event that the two
  solvers' tolerance can move by a sample or two (a tank crossing 53 or 55 degC within a few
  millikelvin of a sample) switched earlier or later: such shifts are counted, printed and
  bounded (``MAX_SHIFTED``; each by no more samples than the two plants' tank-top difference
  there takes at the tank's rate, ``explained_shift``), and anything else fails.  MarketMPC's
  closed loops are compared up to the first market clearing that differs (``CLOSED_LOOP_PARTS``),
  and its decisions on the whole window with both plants driven by the C run's commands
  (``test_mpc_decides_alike_on_replayed_commands``);
- the metrics (consumption, curtailment, ohmic losses, trips) agree within 1 %;
- the tank top temperatures agree to ``T_TOL`` K (``T_TOL_SHIFTED`` in a dwelling with a
  shifted switching).

Without simulating again: the measurement vector ``con.u`` is, row by row, the result's
variables named by :func:`pyctrl.neighborhood.interface.measurement_names`, in that order; the
record ``par`` has every C parameter with its default and unit; every per-dwelling C state is a
state of the twin.  A missing scenario folder stops the twin with a line naming it.

One compile is shared by every test (cached by pyctrl.neighborhood.modelica_plant.build, keyed
by the sources); every run reuses the executable with -overrideFile.  Without omc the tests
skip, unless PYCTRL_REQUIRE_OPENMODELICA=1 (CI), then they fail.
"""
import json
import os
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from pyctrl import _omc
from pyctrl.neighborhood import interface

pytestmark = pytest.mark.openmodelica

WINDOW_H = float(os.environ.get("PYCTRL_NBH_OMC_HOURS", "24"))
#: both solvers' relative tolerance (PYCTRL_NBH_OMC_RTOL: 1e-8 shows that the differences at 1e-6
#: are tolerance events)
RTOL = float(os.environ.get("PYCTRL_NBH_OMC_RTOL", "1e-6"))
METRICS = ("consumption_kwh", "pv_curtailed_kwh", "ohmic_loss_kwh", "inverter_trips")
METRIC_REL = 0.01
#: kWh or trips below which a metric counts as zero on both sides
METRIC_FLOOR = 1e-6
#: one-sample shifts of a switching, at most this fraction of the switchings (measured at 1e-6:
#: none in 24 h, 10 of 201 over the 72 h of the winter period under the reference)
MAX_SHIFTED = 0.1
T_TOL = 0.01          # K, tank tops (measured: 2.9e-3 K over 24 h)
#: K, a tank whose switching was shifted: a minute of charging is 2600 W x 60 s / 1.25 MJ/K = 0.125 K, two 0.25 K
T_TOL_SHIFTED = 0.25
V_TRIP_LOW = 246.0    # V: the winter window's highest voltages are 246-250 V
#: Cases whose closed loops part for good at their first market clearing that differs: a
#: one-sample shift of a tank crossing T_min leaves one minute more charging in that tank for
#: the rest of the run (the MPC ends the charging at its next plan, not at a temperature), the
#: mean top temperature theta_0 of every later plan differs by mK, and a clearing whose power
#: lies that near a step of the bid curve runs one heat pump more or less for 15 min.  Their
#: closed loops are compared up to that clearing; test_mpc_decides_alike_on_replayed_commands
#: compares the MPC's decisions on the two plants over the whole window.
CLOSED_LOOP_PARTS = ("market_mpc",)
MPC_PERIOD_S = 900.0
N = interface.N_DWELLINGS

CASES = {
    "reference": ("reference", {}, {}),
    # settings: the scenario folder and the model identified on the C plant (as run and sweep do)
    "market_mpc": ("market_mpc", None, {}),
    "reference_trips": ("reference", {}, {"V_trip": V_TRIP_LOW}),
    "clock_dhw": ("clock_dhw", {"delta_T": 5}, {}),
    "vgrid_var_trips": ("vgrid_var", {"delta_T": 5, "V_lim": V_TRIP_LOW - 2.0}, {"V_trip": V_TRIP_LOW}),
}


@pytest.fixture(scope="module")
def omc(omc_msl):
    # The model reads its tables with the MSL (conftest.omc_msl skips or fails without it).
    return omc_msl


@pytest.fixture(scope="module")
def sim():
    path = os.environ.get("PYCTRL_SIM")
    if not path:
        import pyctrl
        path = os.path.join(os.path.dirname(pyctrl.__file__), "_lib", "pyctrl-sim")
    if not os.access(path, os.X_OK):
        pytest.skip("pyctrl-sim is not built: set PYCTRL_SIM to the binary (source tools/devenv.sh), "
                    "or pip install the package")
    return path


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    from pyctrl.neighborhood.scenario import read_scenario, write_scenario

    try:
        folder = tmp_path_factory.mktemp("scenario") / "winter"
        write_scenario(folder, "winter", 0, None)
    except ImportError as e:
        pytest.skip(f"the scenario writer needs pvlib and pandas: {e}")
    return folder, read_scenario(folder).meta


@pytest.fixture(scope="module")
def mpc_settings(scenario):
    """MarketMPC's settings on both plants: the perfect predictions and the model that
    pyctrl.neighborhood.identification fits on a C plant run before the window, the one fit
    that run_case gives the MPC on either plant (cached in the scenario folder, where the
    sweep test's runs find it)."""
    from pyctrl.neighborhood.identification import identify_plant

    scen, _ = scenario
    fit = identify_plant("winter", 0, None, cache_dir=scen / "identification")
    return {"scenario": str(scen), **fit.settings()}


@pytest.fixture(scope="module")
def exe(omc):
    from pyctrl.neighborhood import modelica_plant

    path, times = modelica_plant.build(omc)
    if times:
        print(f"\nCaseStudy built in {times['build_s']:.0f} s")
    return path


def c_plant(scen, meta, target, settings, stop, params):
    from pyctrl.simulate import simulate

    return simulate("neighborhood", target, settings or None, period=60.0, start_time=meta["start"],
                    stop_time=stop, rtol=RTOL, params={"scenario": str(scen), **params})


@pytest.fixture(scope="module", params=list(CASES))
def case(request, exe, sim, scenario, mpc_settings, tmp_path_factory):
    from pyctrl.neighborhood import modelica_plant

    scen, meta = scenario
    target, settings, params = CASES[request.param]
    if settings is None:
        settings = dict(mpc_settings)
    stop = meta["start"] + WINDOW_H * 3600.0
    work = tmp_path_factory.mktemp(request.param)
    keep = modelica_plant.result_names() + [f"con.u[{i}]" for i in range(1, interface.n_measurements() + 1)]
    m, stats = modelica_plant.simulate(exe, scen, target, settings, meta["start"], stop, work, rtol=RTOL,
                                       keep=keep, params=params)
    c = c_plant(scen, meta, target, settings, stop, params)
    print(f"\n{request.param}: omc {stats['wall_s']:.1f} s wall "
          f"(simulation {stats.get('omc_simulation', float('nan')):.1f} s), {WINDOW_H:g} h")
    return {"name": request.param, "m": m, "c": c, "work": work, "stats": stats}


def block(result, name):
    return np.column_stack([result[f"{name}[{k}]"] for k in range(1, N + 1)])


def switchings(y):
    """(sample index, new value) of every change of a 0/1 series."""
    i = np.flatnonzero(np.diff(y) != 0) + 1
    return list(zip(i.tolist(), y[i].tolist()))


def explained_shift(T_m, T_c, k):
    """Samples a switching at sample k can move because the two plants' tank tops differ there:
    the difference over the rate the tank's top changes at (K per sample), rounded up, and at
    least one.  A tank cools 2.5-3.2 mK per minute near 53 degC, so the few mK the solvers drift
    apart (3.8 mK after 70 h) move a crossing by one sample or two; after a shifted start, a
    charge that ends near 60 degC, where the top heats 0.03 K per minute, ends a few later."""
    rate = abs(T_c[k] - T_c[k - 1]) if k > 0 else 0.0
    gap = abs(T_m[k] - T_c[k])
    return max(1, int(np.ceil(gap / rate - 1e-9))) if rate > 0 else 1


def shifts(y_m, y_c, T_m, T_c):
    """[|i - j|, ...] of every switching of y_m that falls i - j samples off y_c's, each by no
    more than :func:`explained_shift`; None if the two differ otherwise."""
    a, b = switchings(y_m), switchings(y_c)
    if len(a) != len(b):
        return None
    out = []
    for (i, v), (j, w) in zip(a, b):
        if v != w or abs(i - j) > explained_shift(T_m, T_c, min(i, j)):
            return None
        if i != j:
            out.append(abs(i - j))
    return out


def shifted_switchings(y_m, y_c, T_m, T_c):
    """How many switchings of y_m are off y_c's (:func:`shifts`); None if the two differ otherwise."""
    s = shifts(y_m, y_c, T_m, T_c)
    return None if s is None else len(s)


def compared_rows(case):
    """The rows where the two closed loops are compared: all, but for CLOSED_LOOP_PARTS those
    before the first plan (a 900 s boundary) at which the commands differ."""
    t, n = case["c"]["time"], len(case["c"]["time"])
    if case["name"] not in CLOSED_LOOP_PARTS:
        return n
    differ = np.any(block(case["m"], "dhw_cmd") != block(case["c"], "dhw_cmd"), axis=1)
    at_plan = np.isclose((t - t[0]) % MPC_PERIOD_S, 0.0)
    first = np.flatnonzero(differ & at_plan)
    return int(first[0]) if first.size else n


def test_same_samples(case):
    t_m, t_c = case["m"]["time"], case["c"]["time"]
    assert len(t_c) == int(WINDOW_H * 60) + 1
    assert np.array_equal(t_m, t_c)


def test_commands_identical_but_for_counted_one_sample_shifts(case, record_result):
    y_m, y_c = block(case["m"], "dhw_cmd"), block(case["c"], "dhw_cmd")
    rows = compared_rows(case)
    if rows < len(y_c):
        t = case["c"]["time"]
        print(f"{case['name']}: the closed loops part at the clearing at {(t[rows] - t[0]) / 3600:.2f} h; "
              f"{int(np.sum(y_m != y_c))} of {y_c.size} samples differ over the window, "
              f"{int(np.sum(y_m[:rows] != y_c[:rows]))} before it")
        y_m, y_c = y_m[:rows], y_c[:rows]
    total = sum(len(switchings(y_c[:, k])) for k in range(N))
    # A controller that never switches would pass trivially.
    assert total >= N, f"{case['name']}: only {total} switchings in {WINDOW_H:g} h"
    T_m, T_c = block(case["m"], "T_top")[:len(y_c)], block(case["c"], "T_top")[:len(y_c)]
    by, bad = [], []
    for k in range(N):
        s = shifts(y_m[:, k], y_c[:, k], T_m[:, k], T_c[:, k])
        if s is None:
            differ = np.flatnonzero(y_m[:, k] != y_c[:, k])
            bad.append(f"dwelling {k + 1}: {differ.size} samples differ, first at "
                       f"t={case['c']['time'][differ[0]]:.0f} s")
        else:
            by += s
    shifted = len(by)
    same = int(np.sum(y_m == y_c))
    print(f"{case['name']}: {same} of {y_c.size} commands identical, {total} switchings, "
          f"{by.count(1)} shifted by one sample, {len(by) - by.count(1)} by more "
          f"({', '.join(str(x) for x in sorted(x for x in by if x > 1)) or 'none'})")
    record_result("switchings", total)
    record_result("shifted", shifted)
    assert not bad, f"{case['name']}: commands differ beyond shifted switchings: " + "; ".join(bad[:5])
    assert shifted <= MAX_SHIFTED * total, f"{case['name']}: {shifted} of {total} switchings shifted"


def test_metrics_within_one_percent(case):
    from pyctrl.neighborhood import metrics

    mm, mc = metrics.compute(case["m"]), metrics.compute(case["c"])
    lines = []
    for key in METRICS:
        a, b = float(mm[key]), float(mc[key])
        lines.append(f"{key} {a:.6g} (C {b:.6g})")
        assert abs(a - b) <= METRIC_REL * abs(b) + METRIC_FLOOR, f"{case['name']}: {key} {a!r} vs C {b!r}"
    print(f"{case['name']}: " + ", ".join(lines))
    if case["name"].endswith("_trips"):
        # the case exists to exercise the inverters: it must trip
        assert mc["inverter_trips"] > 0 and mc["pv_curtailed_kwh"] > 0


def test_tank_temperatures_close(case):
    """T_top agrees to T_TOL in the dwellings whose switchings all fell on the same samples;
    where one was shifted, to T_TOL_SHIFTED (a minute or two more or less of charging)."""
    rows = compared_rows(case)
    y_m, y_c = block(case["m"], "dhw_cmd")[:rows], block(case["c"], "dhw_cmd")[:rows]
    T_m, T_c = block(case["m"], "T_top")[:rows], block(case["c"], "T_top")[:rows]
    d = np.max(np.abs(T_m - T_c), axis=0)
    shifted = np.array([shifted_switchings(y_m[:, k], y_c[:, k], T_m[:, k], T_c[:, k]) != 0 for k in range(N)])
    same = float(np.max(d[~shifted])) if (~shifted).any() else 0.0
    print(f"{case['name']}: max |dT_top| = {same:.2e} K ({int(shifted.sum())} dwellings with a shifted "
          f"switching: {float(np.max(d, initial=0.0, where=shifted)):.2e} K)")
    assert same <= T_TOL
    assert np.all(d[shifted] <= T_TOL_SHIFTED)


def test_measurements_are_the_interface(case):
    """con.u, row by row, is the result's variables of interface.measurement_names(), in order.

    The rows are after each event, when the commands in force before the call (which the
    controller measured) are the new ones again; a row where a command changed would show
    the measurement of the old command, so only rows without a change are compared.
    """
    m = case["m"]
    names = interface.measurement_names()
    u = np.column_stack([m[f"con.u[{i}]"] for i in range(1, len(names) + 1)])
    y = block(m, "dhw_cmd")
    steady = np.ones(len(u), bool)
    steady[1:] = np.all(y[1:] == y[:-1], axis=1)
    assert steady.sum() > len(u) // 2
    named = np.column_stack([m[n] for n in names])
    # each row: time, T_out, then one block of N per quantity
    assert np.allclose(u[steady], named[steady], rtol=1e-12, atol=1e-9), \
        [names[j] for j in np.flatnonzero(~np.all(np.isclose(u[steady], named[steady]), axis=0))][:8]


#: a marginal clearing, at most this fraction of the plans (none at 1e-8, see the README)
MAX_CLEARINGS = 0.05


@pytest.fixture(scope="module")
def shadow(exe, sim, scenario, mpc_settings, tmp_path_factory):
    """MarketMPC's decisions on both plants under one command history.

    The C plant runs its closed loop; then each plant is driven by those recorded commands
    (tests/fixtures/nbh_shadow.py) while a MarketMPC of the same settings runs in the shadow
    on that plant's measurements.  On the C plant the shadow must decide as the closed loop
    did (the replay is faithful); on the Modelica plant it shows where the plants' mK
    differences change a decision, without the change feeding back into the plant."""
    from pyctrl.neighborhood import modelica_plant

    scen, meta = scenario
    stop = meta["start"] + WINDOW_H * 3600.0
    work = tmp_path_factory.mktemp("shadow")
    closed = c_plant(scen, meta, "market_mpc", mpc_settings, stop, {})
    np.savez(work / "commands.npz", time=closed["time"], dhw_cmd=block(closed, "dhw_cmd"))

    def settings(name):
        return {"commands": str(work / "commands.npz"), "mpc": mpc_settings, "log": str(work / f"{name}.npz")}

    c_replay = c_plant(scen, meta, "nbh_shadow:ShadowMPC", settings("c"), stop, {})
    m_replay, stats = modelica_plant.simulate(exe, scen, "nbh_shadow:ShadowMPC", settings("m"), meta["start"], stop,
                                              work / "omc", rtol=RTOL)
    own = {k: np.load(work / f"{k}.npz")["own"] for k in ("c", "m")}
    return {"closed": closed, "c": c_replay, "m": m_replay, "own": own, "stats": stats}


def test_mpc_decides_alike_on_replayed_commands(shadow):
    """Under the same command history the MPC decides alike on both plants at every sample,
    but for counted one-sample shifts of a tank's crossing and counted marginal clearings (one
    or two heat pumps of one plan, for at most that plan's period), and the plants' tanks agree
    to T_TOL."""
    closed = block(shadow["closed"], "dhw_cmd")
    t = shadow["closed"]["time"]
    assert np.array_equal(shadow["own"]["c"], closed), "the replay on the C plant is not its closed loop"
    assert np.array_equal(block(shadow["m"], "dhw_cmd"), closed)
    own = shadow["own"]["m"]
    at_plan = np.isclose((t - t[0]) % MPC_PERIOD_S, 0.0)
    period = int(round(MPC_PERIOD_S / 60.0))
    shifts, clearings, bad = 0, {}, []
    for k in range(N):
        idx = np.flatnonzero(own[:, k] != closed[:, k])
        for r in np.split(idx, np.flatnonzero(np.diff(idx) > 1) + 1) if idx.size else []:
            if len(r) == 1 and not at_plan[r[0]]:
                shifts += 1
            elif at_plan[r[0]] and len(r) <= period:
                clearings.setdefault(int(r[0]), []).append(k + 1)
            else:
                bad.append(f"dwelling {k + 1}: {len(r)} samples from t={(t[r[0]] - t[0]) / 3600:.2f} h")
    wide = {i: ks for i, ks in clearings.items() if len(ks) > 2}
    switchings_c = sum(len(switchings(closed[:, k])) for k in range(N))
    plans = int(at_plan.sum())
    dT = float(np.max(np.abs(block(shadow["m"], "T_top") - block(shadow["c"], "T_top"))))
    print(f"MPC on replayed commands, {WINDOW_H:g} h: {int(np.sum(own == closed))} of {own.size} decisions alike, "
          f"{shifts} one-sample shifts, {len(clearings)} marginal clearings of {plans} plans "
          f"({sum(map(len, clearings.values()))} heat pumps: "
          + ", ".join(f"{(t[i] - t[0]) / 3600:.2f} h {ks}" for i, ks in sorted(clearings.items())[:8])
          + f"); max |dT_top| {dT:.2e} K; omc {shadow['stats']['wall_s']:.1f} s wall")
    assert not bad, "the MPC decides otherwise beyond a shift or a clearing: " + "; ".join(bad[:5])
    assert not wide, f"clearings that differ by more than two heat pumps: {wide}"
    assert shifts <= MAX_SHIFTED * switchings_c
    assert len(clearings) <= MAX_CLEARINGS * plans
    assert dT <= T_TOL


def describe(sim):
    p = subprocess.run([sim, "neighborhood", "--describe"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)["variables"]


def test_parameters_are_the_c_plants(exe, sim):
    params = {}
    for sv in ET.parse(exe.with_name(exe.name + "_init.xml")).getroot().iter("ScalarVariable"):
        real = sv.find("Real")
        if sv.get("causality") == "parameter" and real is not None:
            params[sv.get("name")] = (float(real.get("start", "nan")), real.get("unit", ""))
    c_params = [v for v in describe(sim) if v["causality"] == "parameter"]
    assert len(c_params) >= 30
    for v in c_params:
        name = f"par.{v['name']}"
        assert name in params, f"the record par lacks the C parameter {v['name']}"
        value, unit = params[name]
        assert value == pytest.approx(float(v["start"]), rel=1e-15), v["name"]
        assert unit == v["unit"], f"{v['name']}: unit {unit!r} in Modelica, {v['unit']!r} in C"


def twin_state_name(c_name):
    """The Modelica state of a per-dwelling C state, e.g. tank[3].T[1] -> dw[3].tank.T[1]."""
    import re

    m = re.fullmatch(r"tank\[(\d+)\]\.T\[(\d+)\]", c_name)
    if m:
        return f"dw[{m.group(1)}].tank.T[{m.group(2)}]"
    m = re.fullmatch(r"(\w+)\[(\d+)\]", c_name)
    if not m:
        return None
    part = {"T_mass": "zone.T_mass", "T_zone": "zone.T_air", "T_slab": "zone.T_slab",
            "zone_deficit": "zone.deficit", "E_zone_loss": "zone.E_loss", "E_tank_loss": "tank.E_loss",
            "E_draw": "tank.E_draw"}[m.group(1)]
    return f"dw[{m.group(2)}].{part}"


def test_states_are_the_c_plants(exe, sim):
    """Every per-dwelling C state is a state of the twin, and the twin has no others.  The C
    plant's six global energy states are sums at the instants here (see CaseStudy)."""
    root = ET.parse(exe.with_name(exe.name + "_init.xml")).getroot()
    states = {sv.get("name") for sv in root.iter("ScalarVariable") if sv.get("classType") == "rSta"}
    c_states = [v["name"] for v in describe(sim) if v["causality"] == "state"]
    dwelling = {twin_state_name(n) for n in c_states if "[" in n}
    assert len(dwelling) == 17 * N
    assert states == dwelling, (f"only in omc: {sorted(states - dwelling)[:8]}, "
                                f"only in C: {sorted(dwelling - states)[:8]}")


def test_missing_scenario_stops_with_a_line_naming_it(exe, tmp_path):
    missing = tmp_path / "no_such_scenario"
    p = _omc.run_executable(exe, [f"-override=scenario={missing}", "-stopTime=6566460", "-s=ida"],
                            cwd=tmp_path, timeout=300)
    assert p.returncode != 0, "the twin ran without a scenario"
    lines = [ln for ln in (p.stdout + p.stderr).splitlines() if str(missing) in ln]
    assert any("has no profiles.csv" in ln and "pyctrl neighborhood scenario" in ln for ln in lines), \
        (p.stdout + p.stderr)[-2000:]


def test_run_case_writes_the_c_plants_files(exe, scenario, tmp_path):
    """modelica_plant.run_case (pyctrl neighborhood run --plant modelica) writes a finished run:
    the files and metric keys of the C plant's, with its own key."""
    from pyctrl.neighborhood import modelica_plant, run

    scen, meta = scenario
    out = tmp_path / "run"
    m = modelica_plant.run_case("reference", None, "winter", out, seed=0, scenario_dir=scen,
                                warmup_days=0, stop_time=meta["start"] + 3600.0)
    why, record, metrics = run.check_run(out)
    assert why == "", why
    assert record["plant"] == "modelica" and record["identity"]["plant"] == "modelica"
    c_key = run.run_key(run.run_identity("reference", None, "winter", 0, None, False, 1e-6, 60.0, 0))
    assert record["key"] != c_key
    assert set(run.NUMERIC_METRICS) <= set(metrics) and metrics == m


#: h of the winter window the sweep test runs (from midnight, tanks at 55 degC: the MPC first charges
#: at 10.5 h, the reference after the morning draws)
SWEEP_HOURS = 12.0
#: metrics that are not a function of the run (its wall time)
NOT_OF_THE_RUN = ("wall_s",)


def _sweep_scenarios(out, scenario):
    """OUT/scenarios/<slug> of the sweep's winter scenario (warm-up 0) as a link to the module's
    scenario folder: the sweep reuses a matching one, and writing it again takes minutes."""
    from pyctrl.neighborhood import run

    scen, _ = scenario
    root = out / "scenarios"
    root.mkdir(parents=True)
    (root / run._slug(run.scenario_period("winter", 0), 0, None)).symlink_to(scen, target_is_directory=True)


def test_sweep_runs_on_the_modelica_plant(exe, scenario, tmp_path):
    """sweep --plant modelica: every run goes through modelica_plant.run_case (run.json and the
    key say plant modelica, never a C plant's key), the summary rows are those runs' metrics and
    equal a direct run of the same case, and a second sweep reuses them."""
    from pyctrl.neighborhood import modelica_plant, run, sweep

    out = tmp_path / "sweep"
    _sweep_scenarios(out, scenario)
    cases = sweep.select_cases("reference,mpc12", ks=[0])
    assert [c.label for c in cases] == ["Reference", "MPC12 k=0"]
    rows = sweep.execute(cases, ["winter"], out, plant="modelica", warmup_days=0, window_hours=SWEEP_HOURS,
                         workers=2, progress=False)
    assert [r["status"] for r in rows] == ["ok", "ok"], [r["status"] for r in rows]
    runs = {}
    for case, r in zip(cases, rows):
        why, record, metrics = run.check_run(r["dir"], r["key"])
        assert why == "", why
        assert r["plant"] == record["plant"] == record["identity"]["plant"] == metrics["plant"] == "modelica"
        assert record["model"] == modelica_plant.MODEL and Path(record["executable"]) == exe
        assert record["stop_time"] == record["window_start_time"] + SWEEP_HOURS * 3600.0
        c_key = run.run_key(sweep.run_identity(case, "winter", 0, None, "c", 0))
        assert r["key"] != c_key
        for k in sweep.METRIC_KEYS:
            assert r[k] == metrics[k], k
        runs[case.label] = (record, metrics)
    # the MPC ran with the C plant's identified model and wrote its diagnostics
    record, metrics = runs["MPC12 k=0"]
    assert record["identification"]["source"] == "identified"
    assert metrics["mpc"]["model"]["source"] == "given" and metrics["mpc"]["plans"] == SWEEP_HOURS * 4 + 1  # the last sample plans too
    # two strategies, two different runs
    y_ref = block(run.load_timeseries(rows[0]["dir"]), "dhw_cmd")
    y_mpc = block(run.load_timeseries(rows[1]["dir"]), "dhw_cmd")
    assert y_ref.any() and y_mpc.any() and not np.array_equal(y_ref, y_mpc)

    sweep.write_summary(rows, out)
    with open(out / "summary.csv", newline="") as f:
        import csv
        summary = list(csv.DictReader(f))
    assert [s["plant"] for s in summary] == ["modelica", "modelica"]
    assert [s["key"] for s in summary] == [r["key"] for r in rows]

    # a direct run of the MPC case (what `pyctrl neighborhood run --plant modelica` calls)
    case = cases[1]
    scen, meta = scenario
    direct = modelica_plant.run_case(case.target, case.settings, "winter", tmp_path / "direct", seed=0,
                                     scenario_dir=scen, warmup_days=0, stop_time=meta["start"] + SWEEP_HOURS * 3600.0)
    d_record = json.loads((tmp_path / "direct" / "run.json").read_text())
    assert d_record["key"] == rows[1]["key"]
    for k in sweep.METRIC_KEYS:
        if k not in NOT_OF_THE_RUN:
            assert direct[k] == metrics[k], (k, direct[k], metrics[k])
    assert direct["mpc"]["commands_sha256"] == metrics["mpc"]["commands_sha256"]

    # resumed: nothing run again
    again = sweep.execute(cases, ["winter"], out, plant="modelica", warmup_days=0, window_hours=SWEEP_HOURS,
                          workers=2, progress=False)
    assert [(r["key"], r["status"], r["note"]) for r in again] == [(r["key"], "ok", "") for r in rows]
    # the C plant's sweep of the same cases in the same folder would not take these runs
    assert sweep.completed_row(cases[0], "winter", out, plant="c", warmup_days=0) is None
