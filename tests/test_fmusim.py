# SPDX-License-Identifier: BSD-3-Clause
"""Every FMU pyctrl exports, run by fmusim, the FMI standard's reference importer (issue 24).

fmpy was the only importer the FMUs were tested with. fmusim (Reference-FMUs 0.0.39, a C host
with no Python in it) runs here:

- the plant FMU of every registered model, with its defaults and with inputs and start values,
  compared with fmpy's run of the same FMU (bit for bit, up to fmusim's 16 printed digits) and
  with pyctrl-sim's run of the model (to CVODE's tolerance, as tests/test_fmu.py does);
- the controller FMUs in FMI 2 and 3, fed the room temperature of a pyctrl-sim run: the same
  decisions as pyctrl-sim's, the same rows as fmpy's; a controller that samples inside a step;
- state save and restore (--final-fmu-state-file, then --initial-fmu-state-file): a run cut in
  two equals the run in one piece; FMUs that cannot save a state, and a state of another FMU,
  are refused with a message;
- a controller that raises: fmusim stops with the Python traceback in its log.

fmusim comes from the ``fmusim`` fixture (tests/conftest.py): $PYCTRL_FMUSIM, PATH, or
../shared/tools/fmusim/install.sh. The state files need the patched 0.0.39 build that the
installer unpacks (the release frees a state through the wrong pointer; see its README).
"""
import csv
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy", reason="fmpy is needed to compare with (pip install fmpy)")

import pyctrl  # noqa: E402
from pyctrl import _paths  # noqa: E402
from pyctrl.errors import SimulationError  # noqa: E402
from pyctrl.fmu import export_controller, export_fmu  # noqa: E402

PERIOD = 900.0
DAY = 86400.0
HYST = '{"low": 20.0, "high": 21.0}'
TIGHT_ATOL = 1e-8


def _have_sim():
    try:
        _paths.libpyctrl_sim_path()
        return True
    except FileNotFoundError:
        return False


pytestmark = pytest.mark.skipif(not _have_sim(), reason="libpyctrl_sim not found (pyctrl-sim is compared "
                                                        "with): set PYCTRL_LIB_DIR to a build tree or pip install .")


def _registered_models():
    try:
        exe = _paths.sim_executable()
    except FileNotFoundError:
        return ["room"]
    out = subprocess.run([str(exe), "--list-models"], capture_output=True, text=True, timeout=60, check=True)
    return out.stdout.split()


def read_csv(path):
    """fmusim's output: a header of quoted names, one row per output point; {name: array}."""
    with open(path, newline="") as f:
        rows = list(csv.reader(f))
    names, body = rows[0], rows[1:]
    return {name: np.array([float(r[i]) for r in body]) for i, name in enumerate(names)}


def write_input(path, time, **columns):
    """An fmusim input file: time, then one column per input, every value at full precision."""
    names = ["time"] + list(columns)
    with open(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(names)
        for k, t in enumerate(time):
            w.writerow([repr(float(t))] + [repr(float(columns[n][k])) for n in columns])
    return path


def structured(time, **columns):
    """The same signals as fmpy's input array."""
    dtype = [("time", float)] + [(n, float) for n in columns]
    return np.array(list(zip(time, *columns.values())), dtype=dtype)


class Run:
    def __init__(self, proc, result):
        self.proc, self.result = proc, result
        self.returncode = proc.returncode
        self.log = proc.stdout + proc.stderr


def run(fmusim, fmu, tmp_path, *options, name="out", ok=True):
    """fmusim OPTIONS --output-file NAME.csv FMU, in tmp_path; Run with the result (None without a file)."""
    out = tmp_path / f"{name}.csv"
    proc = subprocess.run([fmusim, *map(str, options), "--output-file", str(out), str(fmu)],
                          capture_output=True, text=True, timeout=600, cwd=tmp_path, env=dict(os.environ))
    r = Run(proc, read_csv(out) if out.is_file() and out.stat().st_size else None)
    if ok:
        assert r.returncode == 0, (options, r.log[-4000:])
    assert r.returncode >= 0, f"fmusim died of signal {-r.returncode}: {r.log[-4000:]}"
    return r


def assert_printed_equal(got, want, what):
    """fmusim prints %.16g: one decimal digit short of a double's 17, so equal means within that."""
    np.testing.assert_allclose(got, want, rtol=1e-15, atol=0, err_msg=what)


@pytest.fixture(scope="module")
def room_fmu(tmp_path_factory):
    return export_fmu("room", tmp_path_factory.mktemp("fmusim_room") / "room.fmu", stop_time=2 * DAY)


@pytest.fixture(scope="module")
def controllers(tmp_path_factory):
    d = tmp_path_factory.mktemp("fmusim_ctrl")
    made = {}
    for v in (2, 3):
        made[f"hyst{v}"] = export_controller("hysteresis", d / f"hyst{v}.fmu", nu=1, ny=1, settings=HYST,
                                             inputs="T_a", outputs="y", fmi_version=v)
        made[f"counter{v}"] = export_controller("pyctrl_fixtures.core:Counter", d / f"counter{v}.fmu", nu=1,
                                                ny=3, outputs="n,t,sum", sample_period=10.0, fmi_version=v)
        made[f"raises{v}"] = export_controller("pyctrl_fixtures.core:RaisesInExchange", d / f"raises{v}.fmu",
                                               nu=1, ny=1, settings='{"fail_at": 20.0}', fmi_version=v)
    made["echo"] = export_controller("pyctrl_fixtures.core:echo", d / "echo.fmu", nu=1, ny=1)
    return made


# ------------------------------------------------------------------ plant FMUs

@pytest.mark.parametrize("model", _registered_models())
def test_plant_fmu_on_its_defaults_equals_fmpy_and_pyctrl_sim(fmusim, model, tmp_path):
    stop = 6 * 3600.0
    fmu = export_fmu(model, tmp_path / f"{model}.fmu", stop_time=stop, step_size=PERIOD)
    try:
        ref = pyctrl.simulate(model, "none", period=PERIOD, stop_time=stop)
    except SimulationError as e:
        # A model that cannot run on its defaults (the neighbourhood needs its scenario folder):
        # the FMU refuses in fmusim as pyctrl-sim does, with pyctrl-sim's message.
        said = str(e).splitlines()[0].split(": ", 1)[-1]
        r = run(fmusim, fmu, tmp_path, ok=False)
        assert r.returncode == 3, r.log  # fmi2Error
        assert said.split(": ", 1)[-1] in r.log, (said, r.log)
        return
    r = run(fmusim, fmu, tmp_path)  # the DefaultExperiment: 0 to 6 h, one row per 900 s
    got = r.result
    assert np.array_equal(got["time"], PERIOD * np.arange(25))
    outputs = [n for n in got if n != "time"]
    assert outputs and all(np.all(np.isfinite(got[n])) for n in outputs)
    theirs = fmpy.simulate_fmu(str(fmu))
    assert sorted(outputs) == sorted(n for n in theirs.dtype.names if n != "time")
    for n in outputs:
        assert_printed_equal(got[n], theirs[n], f"{model}.{n}: fmusim vs fmpy")
        np.testing.assert_allclose(got[n], ref[n], rtol=1e-6, atol=1e-6, err_msg=f"{model}.{n}: fmusim vs pyctrl-sim")


def test_room_fmu_with_the_inputs_of_a_closed_loop_run(fmusim, room_fmu, tmp_path):
    """y of a pyctrl-sim run with the C hysteresis, as fmusim's input: the same room temperatures."""
    stop = 2 * DAY
    ref = pyctrl.simulate("room", "native:hysteresis", period=PERIOD, stop_time=stop)
    assert len(np.flatnonzero(np.diff(ref["y"]))) > 5  # the heater really switches
    inputs = write_input(tmp_path / "y.csv", ref.time, y=ref["y"])
    r = run(fmusim, room_fmu, tmp_path, "--input-file", inputs, "--output-interval", PERIOD)
    got = r.result
    assert np.array_equal(got["time"], ref.time)
    for n in ("T_a", "T_w", "T_out"):
        np.testing.assert_allclose(got[n], ref[n], rtol=0, atol=1e-6, err_msg=n)
    # Q = Q_h y follows the input at once. fmusim records the row of t_k after fmi2DoStep(t_k-1, h)
    # and before it sets the inputs of t_k, so its Q is that of y(t_k-1); pyctrl-sim's row holds
    # Q after the exchange at t_k. The same heat, one row later.
    assert got["Q"][0] == ref["Q"][0] and np.array_equal(got["Q"][1:], ref["Q"][:-1])
    theirs = fmpy.simulate_fmu(str(room_fmu), output_interval=PERIOD, input=structured(ref.time, y=ref["y"]))
    for n in ("T_a", "T_w", "T_out", "Q"):
        assert_printed_equal(got[n], theirs[n], f"{n}: fmusim vs fmpy")


def test_room_fmu_start_values_and_tolerance_reach_the_fmu(fmusim, room_fmu, tmp_path):
    """--start-value sets parameters before initialisation, --tolerance goes to fmi2SetupExperiment.

    The heater on all day (y = 1; in pyctrl-sim a hysteresis whose band is out of reach), a lighter
    room, another start temperature and heater power, rtol 1e-9: pyctrl-sim with the same."""
    params = {"T_a_start": 15.0, "C_a": 1.0e6, "Q_h": 3000.0}
    always_on = '{"low": 99.0, "high": 100.0}'
    inputs = write_input(tmp_path / "on.csv", [0.0, DAY], y=[1.0, 1.0])
    options = ["--input-file", inputs, "--stop-time", DAY, "--output-interval", PERIOD, "--tolerance", 1e-9]
    for name, value in params.items():
        options += ["--start-value", name, value]
    got = run(fmusim, room_fmu, tmp_path, *options).result
    tight = pyctrl.simulate("room", "hysteresis", always_on, period=PERIOD, stop_time=DAY, rtol=1e-9, params=params)
    loose = pyctrl.simulate("room", "hysteresis", always_on, period=PERIOD, stop_time=DAY, params=params)
    assert np.all(tight["y"] == 1.0) and got["T_a"][0] == 15.0
    assert got["T_a"][-1] > 22.0  # from 15 degC, heated all day: the start values are in
    for n in ("T_a", "T_w", "Q"):
        np.testing.assert_allclose(got[n], tight[n], rtol=0, atol=TIGHT_ATOL, err_msg=n)
    # The tolerance is what made them this close: pyctrl-sim at its default rtol is further away.
    assert np.max(np.abs(got["T_a"] - loose["T_a"])) > 10 * np.max(np.abs(got["T_a"] - tight["T_a"]))


# ------------------------------------------------------------------ controller FMUs

@pytest.mark.parametrize("version", [2, 3])
def test_hysteresis_fmu_makes_pyctrl_sims_decisions(fmusim, controllers, version, tmp_path):
    """T_a of a pyctrl-sim run with the Python hysteresis in; out come the same y, one step later.

    fmusim records the outputs after each fmiDoStep(t, h), whose exchange happened at t: the row at
    t + h holds the decision of t, and the first row the FMU's initial y = 0."""
    stop = 2 * DAY
    ref = pyctrl.simulate("room", "hysteresis", HYST, period=PERIOD, stop_time=stop)
    assert len(np.flatnonzero(np.diff(ref["y"]))) > 5
    fmu = controllers[f"hyst{version}"].path
    inputs = write_input(tmp_path / "t_a.csv", ref.time, T_a=ref["T_a"])
    got = run(fmusim, fmu, tmp_path, "--input-file", inputs, "--stop-time", stop, "--output-interval",
              PERIOD).result
    assert np.array_equal(got["time"], ref.time)
    assert got["y"][0] == 0.0 and np.array_equal(got["y"][1:], ref["y"][:-1])
    theirs = fmpy.simulate_fmu(str(fmu), stop_time=stop, output_interval=PERIOD,
                               input=structured(ref.time, T_a=ref["T_a"]))
    assert np.array_equal(got["y"], theirs["y"])

    # Cut in two at one day, the hysteresis band's memory carried in the state file: the same rows.
    state = tmp_path / "day1.state"
    first = run(fmusim, fmu, tmp_path, "--input-file", inputs, "--stop-time", DAY, "--output-interval", PERIOD,
                "--final-fmu-state-file", state, name="first").result
    assert state.is_file() and state.stat().st_size > 0
    second = run(fmusim, fmu, tmp_path, "--input-file", inputs, "--start-time", DAY, "--stop-time", stop,
                 "--output-interval", PERIOD, "--initial-fmu-state-file", state, name="second").result
    k = int(DAY / PERIOD)
    assert np.array_equal(first["y"], got["y"][:k + 1])
    assert np.array_equal(second["time"], got["time"][k:]) and np.array_equal(second["y"], got["y"][k:])


@pytest.mark.parametrize("version", [2, 3])
def test_counter_fmu_samples_inside_each_step(fmusim, controllers, version, tmp_path):
    """Period 10 s inside 30 s steps: exchanges at 0, 10, 20 | 30, 40, 50 | ...; the known answer, and fmpy's."""
    fmu = controllers[f"counter{version}"].path
    inputs = write_input(tmp_path / "u.csv", [0.0, 90.0], u1=[2.5, 2.5])
    got = run(fmusim, fmu, tmp_path, "--input-file", inputs, "--stop-time", 90, "--output-interval", 30).result
    assert list(got["time"]) == [0.0, 30.0, 60.0, 90.0]
    assert list(got["n"]) == [0.0, 3.0, 6.0, 9.0]
    assert list(got["t"]) == [0.0, 20.0, 50.0, 80.0]
    assert list(got["sum"]) == [0.0, 2.5, 2.5, 2.5]
    theirs = fmpy.simulate_fmu(str(fmu), stop_time=90.0, output_interval=30.0,
                               input=structured([0.0, 90.0], u1=[2.5, 2.5]))
    for n in ("n", "t", "sum"):
        assert np.array_equal(got[n], theirs[n]), n


@pytest.mark.parametrize("version", [2, 3])
def test_counter_fmu_state_file_continues_the_run(fmusim, controllers, version, tmp_path):
    """Saved at 45 s, restored into a new fmusim process: the calls go on counting where they were."""
    fmu = controllers[f"counter{version}"].path
    inputs = write_input(tmp_path / "ramp.csv", [0.0, 100.0], u1=[0.0, 10.0])
    common = ["--input-file", inputs, "--output-interval", 15]
    whole = run(fmusim, fmu, tmp_path, *common, "--stop-time", 100, name="whole").result
    assert list(whole["n"]) == [0.0, 2.0, 3.0, 5.0, 6.0, 8.0, 9.0, 10.0]  # samples 0, 10, ..., 90
    state = tmp_path / "at45.state"
    first = run(fmusim, fmu, tmp_path, *common, "--stop-time", 45, "--final-fmu-state-file", state,
                name="first").result
    second = run(fmusim, fmu, tmp_path, *common, "--start-time", 45, "--stop-time", 100,
                 "--initial-fmu-state-file", state, name="second").result
    for n in ("time", "n", "t", "sum"):
        assert np.array_equal(first[n], whole[n][:4]), n
        assert np.array_equal(second[n], whole[n][3:]), n
    # Without the state, the counter would start again from 0: the test can tell the difference.
    fresh = run(fmusim, fmu, tmp_path, *common, "--start-time", 45, "--stop-time", 100, name="fresh").result
    assert fresh["n"][-1] != whole["n"][-1]


# ------------------------------------------------------------------ refusals and errors

def test_fmus_without_state_refuse_a_state_file_with_a_message(fmusim, room_fmu, controllers, tmp_path):
    for fmu, says in ((room_fmu, "fmi2GetFMUstate is not supported"),
                      (controllers["echo"].path, "cannot save its state")):
        state = tmp_path / f"{fmu.stem}.state"
        r = run(fmusim, fmu, tmp_path, "--stop-time", 1800, "--output-interval", PERIOD,
                "--final-fmu-state-file", state, name=fmu.stem, ok=False)
        assert r.returncode == 3 and says in r.log, r.log  # fmi2Error, said; not a crash
        assert not state.exists() or state.stat().st_size == 0


@pytest.mark.parametrize("version", [2, 3])
def test_a_state_of_another_controller_is_refused(fmusim, controllers, version, tmp_path):
    state = tmp_path / "hyst.state"
    inputs = write_input(tmp_path / "u.csv", [0.0, 100.0], T_a=[19.0, 19.0])
    run(fmusim, controllers[f"hyst{version}"].path, tmp_path, "--input-file", inputs, "--stop-time", 30,
        "--output-interval", 10, "--final-fmu-state-file", state, name="hyst")
    r = run(fmusim, controllers[f"counter{version}"].path, tmp_path, "--start-time", 30, "--stop-time", 60,
            "--initial-fmu-state-file", state, name="counter", ok=False)
    assert r.returncode == 3, r.log
    assert "the serialised state is not one this FMU wrote" in r.log, r.log


@pytest.mark.parametrize("version", [2, 3])
def test_a_raising_controller_stops_fmusim_with_its_traceback(fmusim, controllers, version, tmp_path):
    r = run(fmusim, controllers[f"raises{version}"].path, tmp_path, "--stop-time", 60, "--output-interval", 10,
            ok=False)
    assert r.returncode == 3, r.log
    assert "Traceback" in r.log and "ValueError: controller failed on purpose at 20.0" in r.log, r.log
    assert "controller 'pyctrl_fixtures.core:RaisesInExchange' at t=20 s" in r.log, r.log


def test_neighbourhood_fmu_with_its_scenario_string_parameter(fmusim, tmp_path):
    """The string parameter scenario, given by --start-value, and a start time other than 0."""
    from test_neighborhood_plant import write_scenario

    d, start, stop, _ = write_scenario(tmp_path / "scenario", 3, t_out=2.0, load=500.0)
    stop = start + 2 * 3600.0
    fmu = export_fmu("neighborhood", tmp_path / "neighborhood.fmu", start_time=start, stop_time=stop,
                     step_size=PERIOD)
    got = run(fmusim, fmu, tmp_path, "--start-value", "scenario", d).result
    assert np.array_equal(got["time"], start + PERIOD * np.arange(9))
    theirs = fmpy.simulate_fmu(str(fmu), start_values={"scenario": str(d)})
    ref = pyctrl.simulate("neighborhood", "none", period=PERIOD, start_time=start, stop_time=stop,
                          params={"scenario": str(d)})
    outputs = [n for n in got if n != "time"]
    assert len(outputs) > 33
    for n in outputs:
        assert_printed_equal(got[n], theirs[n], f"{n}: fmusim vs fmpy")
        np.testing.assert_allclose(got[n], ref[n], rtol=1e-6, atol=1e-6, err_msg=f"{n}: fmusim vs pyctrl-sim")


@pytest.mark.parametrize("option,says", [
    ("--event-mode-used", "this FMU has no event mode (hasEventMode is false)"),
    ("--record-intermediate-values", "this FMU provides no intermediate update"),
])
def test_fmi3_modes_the_controller_does_not_offer_are_refused_at_instantiation(fmusim, controllers, tmp_path,
                                                                                option, says):
    inputs = write_input(tmp_path / "u.csv", [0.0, 100.0], T_a=[19.0, 19.0])
    r = run(fmusim, controllers["hyst3"].path, tmp_path, option, "--input-file", inputs, "--stop-time", 30,
            "--output-interval", 10, ok=False)
    assert r.returncode == 3 and f"fmi3InstantiateCoSimulation: {says}" in r.log, r.log
    # --early-return-allowed only permits what the FMU may do; it never returns early: a plain run.
    plain = run(fmusim, controllers["hyst3"].path, tmp_path, "--early-return-allowed", "--input-file", inputs,
                "--stop-time", 30, "--output-interval", 10, name="early").result
    assert list(plain["y"]) == [0.0, 1.0, 1.0, 1.0]
