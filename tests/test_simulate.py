# SPDX-License-Identifier: BSD-3-Clause
"""pyctrl.simulate: the C harness run in this process, with C and Python controllers."""
import concurrent.futures
import os
import subprocess
import sys

import numpy as np
import pytest

import pyctrl
from pyctrl import _paths
from pyctrl.errors import SimulationError

try:
    _paths.libpyctrl_sim_path()
    _paths.libpyctrl_path()
    _MISSING = None
except FileNotFoundError as e:
    _MISSING = str(e)

needs_sim = pytest.mark.skipif(
    _MISSING is not None,
    reason="libpyctrl/libpyctrl_sim not built/installed (pip install . or set PYCTRL_LIB_DIR; see pyctrl info)")

WEEK = 604800.0
PERIOD = 900.0


def week(controller, settings=None, **kw):
    return pyctrl.simulate("room", controller, settings, period=PERIOD, stop_time=WEEK, **kw)


def switch_times(result):
    y = result["y"]
    return result.time[1:][np.diff(y) != 0]


# ------------------------------------------------- pure Python (no C needed)

def test_import_pyctrl_stays_cheap():
    code = ("import sys, pyctrl; "
            "print(sorted(m for m in ('numpy', 'cffi', 'pyctrl.simulate') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


def test_simulate_is_the_function_however_it_was_imported():
    code = ("import pyctrl.simulate, pyctrl, inspect; "
            "print(callable(pyctrl.simulate), pyctrl.Result.__name__, "
            "inspect.signature(pyctrl.simulate.simulate).parameters['period'].kind.name)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["True", "Result", "KEYWORD_ONLY"]
    # In this process pyctrl.simulate may be the function or, if some test
    # imported the submodule first, the callable module: both must work.
    assert callable(pyctrl.simulate) and callable(pyctrl.describe)


def test_result_columns_and_csv(tmp_path):
    r = pyctrl.Result(["time", "T_a", "y"], [[0.0, 18.0, 1.0], [900.0, 18.5, 0.0]])
    assert r.data.shape == (2, 3) and len(r) == 2
    assert list(r.time) == [0.0, 900.0] and list(r["T_a"]) == [18.0, 18.5]
    assert "y" in r and "Q" not in r
    with pytest.raises(KeyError, match="no column 'Q'.*time, T_a, y"):
        r["Q"]
    r.to_csv(tmp_path / "r.csv")
    assert (tmp_path / "r.csv").read_text() == "time,T_a,y\n0.0,18.0,1.0\n900.0,18.5,0.0\n"
    with pytest.raises(ValueError, match="shape"):
        pyctrl.Result(["time"], [[0.0, 1.0]])


def test_params_and_settings_are_checked_before_the_run():
    from pyctrl.simulate import _params_text, _settings_text

    assert _params_text({"Q_h": 4000, "C_a": 1.5e6}) == "Q_h=4000.0,C_a=1500000.0"
    assert _params_text({"R_aw": 0.1 + 0.2}) == "R_aw=0.30000000000000004"  # every digit kept
    assert _settings_text({"low": 19.5}) == '{"low": 19.5}'
    assert _settings_text('{"low": 19.5}') == '{"low": 19.5}' and _settings_text(None) is None
    with pytest.raises(ValueError, match="'a,b'"):
        _params_text({"a,b": 1.0})
    with pytest.raises(TypeError, match="'Q_h' must be a number or a string"):
        _params_text({"Q_h": [1.0]})
    # Strings go through as string parameters (files a model reads); the C
    # side refuses them for numeric parameters (test_string_for_numeric_parameter).
    assert _params_text({"weather": "/data/uccle.mos"}) == "weather=/data/uccle.mos"
    with pytest.raises(ValueError, match="must not contain ','"):
        _params_text({"weather": "/data/a,b.mos"})
    with pytest.raises(ValueError, match="finite"):
        _params_text({"Q_h": float("nan")})
    with pytest.raises(TypeError, match="settings must be a dict"):
        _settings_text([1, 2])


# --------------------------------------------------------- with the harness

@needs_sim
def test_describe_room():
    d = pyctrl.describe("room")
    assert d["name"] == "room"
    assert d["measurements"] == ["T_a"] and d["commands"] == ["y"]
    names = {v["name"] for v in d["variables"]}
    assert {"C_a", "C_w", "R_aw", "R_ao", "R_wo", "Q_h", "T_out", "Q"} <= names
    with pytest.raises(SimulationError, match="no_such_model"):
        pyctrl.describe("no_such_model")


@needs_sim
def test_week_python_hysteresis_equals_native():
    native = week("native:hysteresis")
    python = week("pyctrl.controllers:Hysteresis")
    registered = week("hysteresis", {"low": 20.0, "high": 21.0, "initial": False})
    assert native.names == python.names == registered.names
    assert native.names[0] == "time" and {"T_a", "T_w", "T_out", "Q", "y"} <= set(native.names)
    # Rows at every sample instant 0, 900, ..., 604800 (the stop time is one).
    assert np.array_equal(native.time, PERIOD * np.arange(673))
    ts = switch_times(native)
    assert len(ts) > 20  # it does switch, many times, over a week
    for other in (python, registered):
        assert np.array_equal(switch_times(other), ts)
        assert np.array_equal(other["y"], native["y"])
        np.testing.assert_allclose(other["T_a"], native["T_a"], rtol=0, atol=1e-6)
        np.testing.assert_allclose(other.data, native.data, rtol=0, atol=1e-6)
    # The physics the rule implies: the heater is on after a sample below 20 degC,
    # off after one above 21 degC.
    t_a, y = native["T_a"], native["y"]
    assert np.all(y[t_a < 20.0] == 1.0) and np.all(y[t_a > 21.0] == 0.0)
    assert set(np.unique(native["Q"])) == {0.0, 3000.0}


@needs_sim
def test_counter_sees_each_sample_in_this_interpreter():
    from pyctrl_fixtures.basic import Counter

    Counter.CALLS.clear()
    Counter.INSTANCES.clear()
    r = pyctrl.simulate("room", "pyctrl_fixtures.basic:Counter", {"scale": 0.5},
                        period=600.0, stop_time=6000.0, start_time=1200.0)
    # The Python objects it created are ours: the controller ran in-process.
    (counter,) = Counter.INSTANCES
    # Samples at 1200, 1800, ..., 6000 (the stop time included): 9 of them.
    assert counter.count == 9 and counter.closed
    times = [t for t, _ in Counter.CALLS]
    assert times == [1200.0 + 600.0 * k for k in range(9)]
    assert np.array_equal(r.time, np.array(times))
    assert list(r["y"]) == [0.5 * k for k in range(1, 10)]
    # It saw T_a at each instant: the result rows hold the same values.
    seen = np.array([u[0] for _, u in Counter.CALLS])
    assert all(len(u) == 1 for _, u in Counter.CALLS)
    np.testing.assert_array_equal(seen, r["T_a"])
    assert r.stats is None or r.stats["exchanges"] == 9


@needs_sim
def test_raising_controller_gives_traceback_and_partial_rows():
    with pytest.raises(SimulationError) as info:
        pyctrl.simulate("room", "pyctrl_fixtures.basic:Raising", {"at": 3600.0}, period=900.0, stop_time=86400.0)
    e = info.value
    text = str(e)
    assert "RaisingError" in text and "failed on purpose at t=3600" in text
    assert "basic.py" in text and "_fail" in text  # the traceback, with file and function
    assert isinstance(e, RuntimeError)
    assert e.partial is not None
    assert list(e.partial.time) == [0.0, 900.0, 1800.0, 2700.0]
    assert e.partial.names[0] == "time" and "T_a" in e.partial.names


@needs_sim
def test_bad_arguments_fail_before_the_run_without_rows():
    with pytest.raises(SimulationError) as info:
        pyctrl.simulate("room", "native:hysteresis", period=-1.0, stop_time=3600.0)
    assert "period" in str(info.value) and info.value.partial is None
    with pytest.raises(SimulationError, match="nonexistent_model"):
        pyctrl.simulate("nonexistent_model", "native:hysteresis", period=900.0, stop_time=3600.0)
    with pytest.raises(SimulationError, match="No_such_param"):
        pyctrl.simulate("room", "native:hysteresis", period=900.0, stop_time=3600.0, params={"No_such_param": 1})
    with pytest.raises(SimulationError, match="no_such_module_xyz"):
        pyctrl.simulate("room", "no_such_module_xyz:C", period=900.0, stop_time=3600.0)
    with pytest.raises(SimulationError, match="low=22.0 and high=20.0"):
        pyctrl.simulate("room", "hysteresis", {"low": 22.0, "high": 20.0}, period=900.0, stop_time=3600.0)


@needs_sim
def test_no_file_is_written_unless_asked(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    pyctrl.simulate("room", "pyctrl.controllers:Hysteresis", period=900.0, stop_time=86400.0)
    pyctrl.simulate("room", "native:hysteresis", period=900.0, stop_time=86400.0)
    assert os.listdir(tmp_path) == []


@needs_sim
def test_output_file_holds_the_same_table(tmp_path):
    out = tmp_path / "day.csv"
    r = pyctrl.simulate("room", "hysteresis", period=900.0, stop_time=86400.0, output=out)
    lines = out.read_text().splitlines()
    assert lines[0].split(",") == r.names
    table = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    np.testing.assert_allclose(table, r.data, rtol=1e-12, atol=1e-9)


@needs_sim
def test_params_change_the_plant():
    r = pyctrl.simulate("room", "native:hysteresis", period=900.0, stop_time=86400.0, params={"Q_h": 0.0})
    assert np.all(r["Q"] == 0.0)
    # Nothing heats the room: it cools towards the outdoor air and the heater stays commanded on.
    assert r["T_a"][-1] < 18.0 and np.all(r["y"][1:] == 1.0)
    warm = pyctrl.simulate("room", "native:hysteresis", period=900.0, stop_time=86400.0,
                           params={"T_a_start": 25.0, "T_w_start": 25.0})
    assert warm["T_a"][0] == pytest.approx(25.0) and warm["y"][0] == 0.0


@needs_sim
def test_settings_as_text_or_dict_agree():
    a = pyctrl.simulate("room", "hysteresis", {"low": 19.0, "high": 22.0}, period=900.0, stop_time=172800.0)
    b = pyctrl.simulate("room", "hysteresis", '{"low": 19.0, "high": 22.0}', period=900.0, stop_time=172800.0)
    c = pyctrl.simulate("room", "hysteresis", period=900.0, stop_time=172800.0)
    assert np.array_equal(a.data, b.data)
    assert not np.array_equal(a["y"], c["y"])


@needs_sim
def test_simulations_in_parallel_threads_match_serial():
    # cffi releases the GIL during the C call and libpyctrl takes it per
    # exchange, so Python controllers in several threads must not deadlock.
    serial = week("pyctrl.controllers:Hysteresis")
    with concurrent.futures.ThreadPoolExecutor(4) as pool:
        runs = list(pool.map(lambda ctl: week(ctl), ["pyctrl.controllers:Hysteresis", "native:hysteresis"] * 2))
    for r in runs:
        assert np.array_equal(r["y"], serial["y"])
        np.testing.assert_allclose(r.data, serial.data, rtol=0, atol=1e-6)


EXAMPLES = os.path.join(os.path.dirname(os.path.dirname(os.path.abspath(__file__))), "examples")


@needs_sim
@pytest.mark.skipif(not os.path.isdir(EXAMPLES), reason="examples/ is not next to tests/")
def test_examples_run(tmp_path):
    plot = tmp_path / "week.png"
    r = subprocess.run([sys.executable, os.path.join(EXAMPLES, "hysteresis_room.py"), "--plot", str(plot)],
                       capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert "switchings in one week" in r.stdout and "heater on" in r.stdout
    assert plot.stat().st_size > 1000
    r = subprocess.run([sys.executable, os.path.join(EXAMPLES, "my_controller.py")],
                       capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    # Lines like "night setback    310.5 kWh, T_a 15.71 .. 21.20 degC".
    kwh = {}
    for line in r.stdout.splitlines():
        name, value = line.split(" kWh")[0].rsplit(None, 1)
        kwh[name.strip()] = float(value)
    assert kwh["night setback"] < kwh["hysteresis"]  # the setback saves energy
    assert sorted(os.listdir(tmp_path)) == ["week.png"]


def test_string_for_numeric_parameter_is_refused_by_the_harness():
    with pytest.raises(pyctrl.errors.SimulationError, match="Q_h"):
        pyctrl.simulate("room", "native:hysteresis", period=900, stop_time=900, params={"Q_h": "hot"})
