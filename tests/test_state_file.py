# SPDX-License-Identifier: BSD-3-Clause
"""pyctrl-sim --initial-state / --final-state: the full model state in a text file,
so that a chain of one-step processes continues one trajectory (the paper's
dymosim coupling, benchmark method 5).

The binary is $PYCTRL_SIM if set (a build tree), else the one installed in
the pyctrl package, as in test_sim_cli.py.
"""
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

from pyctrl.controllers.hysteresis import Hysteresis

PERIOD = 900.0


def _find_binary():
    env = os.environ.get("PYCTRL_SIM")
    if env:
        return Path(env).resolve()
    try:
        import pyctrl
    except ImportError:
        return None
    return Path(os.path.dirname(pyctrl.__file__)) / "_lib" / "pyctrl-sim"


SIM = _find_binary()
pytestmark = pytest.mark.skipif(SIM is None or not SIM.is_file(),
                                reason=f"pyctrl-sim not found ({SIM}); set PYCTRL_SIM=<build>/csrc/sim/pyctrl-sim "
                                       "or pip install .")


def sim(cwd, *args):
    return subprocess.run([str(SIM), *map(str, args)], cwd=cwd, capture_output=True, text=True, timeout=120)


def read_state(path):
    values = {}
    for line in Path(path).read_text().splitlines():
        if line.strip() and not line.startswith("#"):
            name, _, value = line.partition(" = ")
            values[name] = value
    return values


def set_line(path, name, value):
    lines = Path(path).read_text().splitlines()
    assert any(line.startswith(name + " = ") for line in lines), f"{name} not in {path}"
    out = [f"{name} = {value!r}" if line.startswith(name + " = ") else line for line in lines]
    Path(path).write_text("\n".join(out) + "\n")


def read_csv(path):
    lines = Path(path).read_text().splitlines()
    names = lines[0].split(",")
    data = np.array([[float(v) for v in line.split(",")] for line in lines[1:]])
    return {n: data[:, i] for i, n in enumerate(names)}


# CVODE restarts at every process start, the single run only at input
# jumps, so the two are different numerical solutions of the same ODE: they
# agree to the solver's global error, which is ~1e-4 K at rtol 1e-6 for
# temperatures near 20 degC (measured against rtol 1e-10: 1.2e-4 K over
# these 20 steps), and far below 1e-6 K at rtol 1e-10.
@pytest.mark.parametrize("rtol, atol", [(1e-6, 1e-3), (1e-10, 1e-6)])
def test_chain_of_one_step_processes_equals_one_run(tmp_path, rtol, atol):
    steps = 20
    # Start hot enough that the 20 steps see the heater switch both ways.
    params = ["--param", "T_a_start=20.5", "--param", "T_w_start=19", "--rtol", rtol]
    one = sim(tmp_path, "room", "--controller", "native:hysteresis", "--period", PERIOD,
              "--stop-time", steps * PERIOD, *params, "--output", tmp_path / "one.csv")
    assert one.returncode == 0, one.stderr
    ref = read_csv(tmp_path / "one.csv")

    # The chain: a master holds the controller; pyctrl-sim only integrates
    # one step per process, reading and writing the same state file.
    state = tmp_path / "state.txt"
    first = sim(tmp_path, "room", "--controller", "none", "--period", PERIOD, "--stop-time", 0, *params,
                "--final-state", state)
    assert first.returncode == 0, first.stderr
    ctrl = Hysteresis(low=20.0, high=21.0)
    times, temps, commands = [], [], []
    for k in range(steps + 1):
        values = read_state(state)
        t, t_a = float(values["time"]), float(values["state.T_a"])
        y = ctrl.exchange(t, np.array([t_a]))[0]
        times.append(t), temps.append(t_a), commands.append(y)
        if k == steps:
            break
        set_line(state, "input.y", y)
        step = sim(tmp_path, "room", "--controller", "none", "--initial-state", state, "--final-state", state,
                   "--period", PERIOD, "--stop-time", (k + 1) * PERIOD, "--rtol", rtol)
        assert step.returncode == 0, step.stderr

    assert np.array_equal(times, ref["time"])
    assert np.array_equal(commands, ref["y"])
    assert 0 < np.count_nonzero(np.diff(ref["y"])), "the horizon must exercise the controller"
    np.testing.assert_allclose(temps, ref["T_a"], rtol=0, atol=atol)
    np.testing.assert_allclose(float(read_state(state)["state.T_w"]), ref["T_w"][-1], rtol=0, atol=atol)


def test_file_holds_every_state_input_and_parameter_exactly(tmp_path):
    out = sim(tmp_path, "room", "--controller", "native:hysteresis", "--period", PERIOD, "--stop-time", 4 * PERIOD,
              "--param", "Q_h=2500", "--final-state", tmp_path / "s.txt", "--output", tmp_path / "r.csv")
    assert out.returncode == 0, out.stderr
    values = read_state(tmp_path / "s.txt")
    csv = read_csv(tmp_path / "r.csv")
    assert values["model"] == "room" and float(values["time"]) == 4 * PERIOD
    assert {"state.T_a", "state.T_w", "input.y"} <= values.keys()
    assert {k for k in values if k.startswith("parameter.")} == {
        "parameter." + n for n in ("C_a", "C_w", "R_aw", "R_ao", "R_wo", "Q_h", "T_out_mean", "T_out_amp",
                                   "t_shift", "T_a_start", "T_w_start")}
    assert float(values["parameter.Q_h"]) == 2500.0
    # %.17g: the values round-trip bit for bit to what the run computed.
    assert float(values["state.T_a"]) == csv["T_a"][-1] and float(values["input.y"]) == csv["y"][-1]
    assert float(values["output.Q"]) == 2500.0 * csv["y"][-1]

    # The next process continues with the file's parameters (no --param
    # given) and its time as start; --output is optional with --final-state.
    nxt = sim(tmp_path, "room", "--controller", "native:hysteresis", "--initial-state", tmp_path / "s.txt",
              "--period", PERIOD, "--stop-time", 8 * PERIOD, "--output", tmp_path / "n.csv")
    assert nxt.returncode == 0, nxt.stderr
    cont = read_csv(tmp_path / "n.csv")
    assert cont["time"][0] == 4 * PERIOD and cont["T_a"][0] == csv["T_a"][-1]
    assert set(np.unique(cont["Q"])) <= {0.0, 2500.0}


@pytest.mark.parametrize("edit, message", [
    (lambda t: t.replace("model = room", "model = other"), "is for model \"other\", not \"room\""),
    (lambda t: "\n".join(l for l in t.splitlines() if not l.startswith("state.T_w")), "missing state.T_w"),
    (lambda t: t.replace("input.y = 1", "input.y = warm"), "value of input.y, \"warm\", is not a finite number"),
    (lambda t: t + "state.T_x = 1\n", "model room has no variable \"state.T_x\""),
    (lambda t: t + "input.y = 0\n", "input.y is given twice"),
    (lambda t: "\n".join(l for l in t.splitlines() if not l.startswith("time")), "missing the \"time = ...\" line"),
])
def test_bad_state_files_are_refused_naming_the_line(tmp_path, edit, message):
    good = tmp_path / "s.txt"
    out = sim(tmp_path, "room", "--controller", "native:hysteresis", "--period", PERIOD, "--stop-time", PERIOD,
              "--final-state", good)
    assert out.returncode == 0, out.stderr
    bad = tmp_path / "bad.txt"
    bad.write_text(edit(good.read_text()))
    run = sim(tmp_path, "room", "--controller", "none", "--initial-state", bad, "--period", PERIOD,
              "--stop-time", 2 * PERIOD, "--final-state", tmp_path / "never.txt")
    assert run.returncode == 2 and message in run.stderr and str(bad) in run.stderr, run.stderr
    assert not (tmp_path / "never.txt").exists()


def test_start_time_must_agree_with_the_file(tmp_path):
    state = tmp_path / "s.txt"
    assert sim(tmp_path, "room", "--controller", "none", "--period", PERIOD, "--stop-time", PERIOD,
               "--final-state", state).returncode == 0
    run = sim(tmp_path, "room", "--controller", "none", "--initial-state", state, "--start-time", 0,
              "--period", PERIOD, "--stop-time", 2 * PERIOD, "--final-state", state)
    assert run.returncode == 2 and "--start-time 0 differs from time = 900" in run.stderr
    missing = sim(tmp_path, "room", "--controller", "none", "--initial-state", tmp_path / "nope.txt",
                  "--period", PERIOD, "--stop-time", PERIOD, "--final-state", state)
    assert missing.returncode == 2 and "nope.txt: cannot open" in missing.stderr
