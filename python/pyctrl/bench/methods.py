# SPDX-License-Identifier: BSD-3-Clause
"""The coupling methods of the benchmark: one function per method, one timed run each.

Every method simulates the same plant (a pyctrl-sim model with the same
weather file and solver tolerance) under the same 20/21 degC hysteresis on
the three zone temperatures, sampled every ``step`` seconds from t = 0:

==============  =========================================================================
``native``      ``pyctrl-sim MODEL --controller native:hysteresis``: the C hysteresis
                inside the harness, no Python at all (the paper's "pure Modelica" line)
``pyctrl``      ``pyctrl-sim MODEL --controller pyctrl.controllers:Hysteresis``: libpyctrl,
                the ExternalObject path (one interpreter, the object kept in memory); the
                command line, so the interpreter's start-up is included once
``pyctrl_inprocess``  the same through :func:`pyctrl.simulate` in this process (interpreter
                already running)
``spawn``       ``pyctrl-sim MODEL --controller spawn:pyctrl.controllers:Hysteresis``: a new
                interpreter process per exchange, the controller pickled to a file between
                calls (the Buildings library's C function in 2015)
``fmu``         the plant as an FMI 2.0 Co-Simulation FMU (``pyctrl fmu export``, CVODE
                inside) stepped by fmpy's FMU2Slave from Python against the Python
                Hysteresis (Python is the master)
``restart``     a Python master starting ``pyctrl-sim MODEL --controller none`` anew every
                step, the whole model state going through a text state file (the paper's
                dymosim method)
``omc_native``  the Modelica twin of the model in OpenModelica, hysteresis in Modelica
``omc_pyctrl``  the same, Python hysteresis through PyCtrl.Blocks.SampledController
``omc_buildings``  the same, Python hysteresis through the Buildings library's
                Python_3_12 coupling (see :mod:`pyctrl.bench.omc`)
==============  =========================================================================

What is timed is what a user waits for: process start-up, FMU instantiation,
the loop, result writing (pyctrl-sim runs write a binary .mat result, the
cheapest format it has; the Python masters keep the measurements in lists).
Building the FMU is a one-off export, not part of a run.

``spawn`` and ``restart`` cost tens of milliseconds per call, so a run may be
limited to ``max_calls`` exchanges: it is then simulated over a shorter
horizon at the same step and its time extrapolated linearly to the full
horizon (:attr:`Run.extrapolated`).

The omc methods time the compiled simulation executable (built once per
benchmark, see :mod:`pyctrl.bench.omc`); their :attr:`Run.stats` hold omc's
``LOG_STATS`` timers and :attr:`Run.phases` the initialisation apart from
the loop (simulation plus event handling).
"""
from __future__ import annotations

import functools
import math
import os
import subprocess
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Dict, List, Optional

import numpy as np

from .. import _paths
from ..errors import PyctrlError

#: The hysteresis of the paper, for every method.
SETTINGS = {"low": 20.0, "high": 21.0}
SETTINGS_JSON = '{"low": 20.0, "high": 21.0}'
PYTHON_TARGET = "pyctrl.controllers:Hysteresis"


class BenchError(PyctrlError, RuntimeError):
    """A benchmark run failed (the message names the method, model, step and the command's output)."""


@dataclass
class Trajectory:
    """Values at the sample instants t_k = k*step, after the exchange at t_k.

    ``T`` holds the measurements (zone air temperatures, one column per zone), ``y`` the
    controller outputs computed from them.
    """

    time: np.ndarray
    T: np.ndarray
    y: np.ndarray

    def switching_times(self):
        """Per column, the sample times at which the command changed."""
        return [self.time[1:][np.diff(self.y[:, j]) != 0] for j in range(self.y.shape[1])]


@dataclass
class Case:
    """What one run simulates and where it may write."""

    model: str
    step: float
    stop_time: float
    weather: Optional[str]
    workdir: Path
    rtol: float = 1e-6
    max_calls: int = 2000
    fmu: Optional[Path] = None       # the exported FMU (method fmu)
    fmu_dir: Optional[Path] = None   # where it is unpacked
    omc: Dict[str, object] = field(default_factory=dict)  # method -> pyctrl.bench.omc.Executable

    @property
    def calls(self):
        """Exchanges over the full horizon (samples k = 0..n)."""
        return int(math.floor(self.stop_time / self.step + 1e-9)) + 1

    @property
    def measurements(self):
        return signals(self.model)[0]

    @property
    def commands(self):
        return signals(self.model)[1]

    def params(self):
        # Only the models that read a weather file take one (the room has a sine).
        return ["--param", f"weather={self.weather}"] if self.weather and signals(self.model)[2] else []


@functools.lru_cache(maxsize=None)
def signals(model):
    """(measurement names, command names, whether it reads a weather file) of a pyctrl-sim model."""
    import pyctrl

    d = pyctrl.describe(model)
    return (tuple(d["measurements"]), tuple(d["commands"]),
            any(p["name"] == "weather" for p in d.get("string_parameters", [])))


@dataclass
class Run:
    """One timed run of one method."""

    method: str
    model: str
    step_s: float
    wall_s: float                 # over the full horizon (extrapolated if marked so)
    measured_wall_s: float
    measured_horizon_s: float
    full_horizon_s: float
    calls: int                    # exchanges actually made
    extrapolated: bool
    trajectory: Optional[Trajectory] = field(default=None, repr=False)
    result_file: Optional[Path] = None
    stats: Optional[dict] = field(default=None, repr=False)   # omc methods: LOG_STATS timers and counters
    phases: Optional[dict] = None                             # omc methods: init_s, loop_s, event_s, total_s


def child_env():
    """Environment for pyctrl-sim and Python children: the same interpreter and pyctrl as this process."""
    env = dict(os.environ)
    env.setdefault("PYCTRL_PYTHON", sys.executable)
    # The children must import this very pyctrl (a source tree or an
    # install), whatever the current directory is.
    root = str(Path(__file__).resolve().parents[2])
    env["PYTHONPATH"] = root + (os.pathsep + env["PYTHONPATH"] if env.get("PYTHONPATH") else "")
    return env


def _horizon(case, capped):
    """(measured horizon, calls) for a run: the full one, or max_calls steps if capped."""
    if capped and case.calls > case.max_calls:
        n = max(case.max_calls, 2) - 1
        return n * case.step, n + 1
    return case.stop_time, case.calls


def _finish(method, case, wall, horizon, calls, trajectory=None, result_file=None):
    extrapolated = horizon < case.stop_time
    full = wall * case.stop_time / horizon if extrapolated else wall
    return Run(method, case.model, case.step, full, wall, horizon, case.stop_time, calls, extrapolated,
               trajectory, result_file)


def _sim(case, controller, horizon, output, settings=SETTINGS_JSON, what=""):
    cmd = [str(_paths.sim_executable()), case.model, "--controller", controller, "--settings", settings,
           "--period", repr(case.step), "--stop-time", repr(horizon), "--rtol", repr(case.rtol),
           *case.params(), "--output", str(output)]
    env = child_env()
    t0 = time.perf_counter()
    p = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    wall = time.perf_counter() - t0
    if p.returncode != 0:
        raise BenchError(f"{what or controller} on {case.model} at step {case.step:g} s: "
                         f"{' '.join(cmd)} exited with {p.returncode}:\n{p.stderr[-3000:]}")
    return wall


def read_mat(path, names):
    """Columns ``names`` of a pyctrl-sim .mat result (Dymola "binTrans" layout), as a dict of arrays."""
    import scipy.io

    d = scipy.io.loadmat(str(path), chars_as_strings=False)
    raw = d["name"]
    # binTrans: one name per column of the character matrix.
    chars = raw.T if d["Aclass"].shape[0] == 4 and "".join(d["Aclass"][3]).startswith("binTrans") else raw
    all_names = ["".join(row).rstrip("\x00 ") for row in chars]
    info = d["dataInfo"]
    data_2 = d["data_2"]
    out = {}
    for name in names:
        try:
            j = all_names.index(name)
        except ValueError:
            raise BenchError(f"{path}: no variable {name!r}") from None
        which, col = int(info[0, j]), int(info[1, j])
        if which == 0:  # the time axis
            which, col = 2, 1
        src = d["data_1"] if which == 1 else data_2
        values = src[abs(col) - 1, :] * (1.0 if col > 0 else -1.0)
        if which == 1:
            values = np.full(data_2.shape[1], values[0])
        out[name] = values
    return out


def trajectory_from_mat(path, measurements, commands):
    """A pyctrl-sim .mat result (one row per sample) as a :class:`Trajectory`."""
    cols = read_mat(path, ["time"] + list(measurements) + list(commands))
    return Trajectory(cols["time"], np.column_stack([cols[v] for v in measurements]),
                      np.column_stack([cols[v] for v in commands]))


#: The zones of the building models (figure 1).
ZONES = (1, 2, 3)


# ---------------------------------------------------------------- methods

def run_native(case, keep=False):
    out = case.workdir / f"{case.model}_native_{case.step:g}.mat"
    wall = _sim(case, "native:hysteresis", case.stop_time, out)
    return _finish("native", case, wall, case.stop_time, case.calls, result_file=out)


def run_pyctrl(case, keep=False):
    out = case.workdir / f"{case.model}_pyctrl_{case.step:g}.mat"
    wall = _sim(case, PYTHON_TARGET, case.stop_time, out)
    return _finish("pyctrl", case, wall, case.stop_time, case.calls, result_file=out)


def run_pyctrl_inprocess(case, keep=False):
    import pyctrl

    params = {"weather": case.weather} if case.weather else None
    t0 = time.perf_counter()
    r = pyctrl.simulate(case.model, PYTHON_TARGET, dict(SETTINGS), period=case.step, stop_time=case.stop_time,
                        rtol=case.rtol, params=params)
    wall = time.perf_counter() - t0
    traj = None
    if keep:
        traj = Trajectory(np.asarray(r.time), np.column_stack([r[v] for v in case.measurements]),
                          np.column_stack([r[v] for v in case.commands]))
    return _finish("pyctrl_inprocess", case, wall, case.stop_time, case.calls, traj)


def run_spawn(case, keep=False):
    horizon, calls = _horizon(case, capped=True)
    out = case.workdir / f"{case.model}_spawn_{case.step:g}.mat"
    wall = _sim(case, "spawn:" + PYTHON_TARGET, horizon, out)
    return _finish("spawn", case, wall, horizon, calls, result_file=out)


def _fmu_slave(case):
    import fmpy
    from fmpy.fmi2 import FMU2Slave

    md = fmpy.read_model_description(str(case.fmu))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    slave = FMU2Slave(guid=md.guid, unzipDirectory=str(case.fmu_dir),
                      modelIdentifier=md.coSimulation.modelIdentifier, instanceName=case.model)
    return slave, vr


def run_fmu(case, keep=False):
    from ..controllers import Hysteresis

    if case.fmu is None:
        raise BenchError(f"fmu on {case.model}: no FMU was exported")
    n = case.calls - 1
    h = case.step
    times, Ts, ys = [], [], []
    t0 = time.perf_counter()
    fmu, vr = _fmu_slave(case)
    meas = [vr[v] for v in case.measurements]
    cmds = [vr[v] for v in case.commands]
    fmu.instantiate()
    try:
        if case.weather and signals(case.model)[2]:
            fmu.setString([vr["weather"]], [case.weather])
        fmu.setupExperiment(tolerance=case.rtol, startTime=0.0, stopTime=case.stop_time)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        ctrl = Hysteresis(**SETTINGS)
        for k in range(n + 1):
            t = k * h
            T = fmu.getReal(meas)
            y = ctrl.exchange(t, np.array(T))
            fmu.setReal(cmds, list(y))
            if keep:
                times.append(t)
                Ts.append(T)
                ys.append(list(y))
            if k < n:
                fmu.doStep(currentCommunicationPoint=t, communicationStepSize=h)
        fmu.terminate()
    finally:
        fmu.freeInstance()
    wall = time.perf_counter() - t0
    traj = Trajectory(np.array(times), np.array(Ts), np.array(ys)) if keep else None
    return _finish("fmu", case, wall, case.stop_time, n + 1, traj)


def _read_state(path):
    """The state file as (lines, {name: line index}); values stay text until asked for."""
    with open(path, encoding="utf-8") as f:
        lines = f.read().splitlines()
    index = {}
    for i, line in enumerate(lines):
        if line and not line.startswith("#"):
            name, sep, _ = line.partition(" = ")
            if sep:
                index[name] = i
    return lines, index


def _state_value(lines, index, name, path):
    try:
        return float(lines[index[name]].partition(" = ")[2])
    except KeyError:
        raise BenchError(f"restart: state file {path} has no line {name!r}") from None


def run_restart(case, keep=False):
    from ..controllers import Hysteresis

    horizon, calls = _horizon(case, capped=True)
    n = calls - 1
    h = case.step
    sim = str(_paths.sim_executable())
    state = str(case.workdir / f"{case.model}_restart_{case.step:g}.state")
    env = child_env()
    times, Ts, ys = [], [], []

    def start(cmd):
        p = subprocess.run(cmd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        if p.returncode != 0:
            raise BenchError(f"restart on {case.model} at step {h:g} s: {' '.join(cmd)} exited with "
                             f"{p.returncode}:\n{p.stderr[-3000:]}")

    t0 = time.perf_counter()
    # The initial state (t = 0, outputs included) from a zero-length run.
    start([sim, case.model, "--controller", "none", "--period", repr(h), "--stop-time", "0", "--rtol",
           repr(case.rtol), *case.params(), "--final-state", state])
    ctrl = Hysteresis(**SETTINGS)
    meas = [f"output.{v}" for v in case.measurements]
    cmds = [f"input.{v}" for v in case.commands]
    for k in range(n + 1):
        t = k * h
        lines, index = _read_state(state)
        T = [_state_value(lines, index, name, state) for name in meas]
        y = ctrl.exchange(t, np.array(T))
        for name, value in zip(cmds, y):
            if name not in index:
                raise BenchError(f"restart: state file {state} has no line {name!r}")
            lines[index[name]] = f"{name} = {float(value)!r}"
        with open(state, "w", encoding="utf-8") as f:
            f.write("\n".join(lines) + "\n")
        if keep:
            times.append(t)
            Ts.append(T)
            ys.append(list(y))
        if k < n:
            start([sim, case.model, "--controller", "none", "--period", repr(h), "--stop-time", repr(t + h),
                   "--rtol", repr(case.rtol), "--initial-state", state, "--final-state", state])
    wall = time.perf_counter() - t0
    traj = Trajectory(np.array(times), np.array(Ts), np.array(ys)) if keep else None
    return _finish("restart", case, wall, horizon, calls, traj)


def _run_omc(name):
    def run(case, keep=False):
        from . import omc

        ex = case.omc.get(name)
        if ex is None:
            raise BenchError(f"{name} on {case.model}: the model was not built for omc")
        out = case.workdir / f"{case.model}_{name}_{case.step:g}.mat"
        try:
            wall, stats, _ = omc.run_executable(ex, case.step, case.stop_time, case.rtol, out)
            ph = omc.phases(stats)
        except (RuntimeError, ValueError) as e:
            raise BenchError(str(e)) from None
        r = _finish(name, case, wall, case.stop_time, case.calls, result_file=out)
        r.stats, r.phases = stats, ph
        return r

    run.__name__ = f"run_{name}"
    return run


run_omc_native = _run_omc("omc_native")
run_omc_pyctrl = _run_omc("omc_pyctrl")
run_omc_buildings = _run_omc("omc_buildings")


@dataclass(frozen=True)
class Method:
    """A coupling method: its name, label for plots, run function, and whether max_calls applies."""

    name: str
    label: str
    run: Callable[..., Run]
    capped: bool = False


METHODS: Dict[str, Method] = {m.name: m for m in (
    Method("native", "native C hysteresis (no Python)", run_native),
    Method("pyctrl", "pyctrl (ExternalObject, pyctrl-sim CLI)", run_pyctrl),
    Method("pyctrl_inprocess", "pyctrl (pyctrl.simulate, in-process)", run_pyctrl_inprocess),
    Method("spawn", "C function, new interpreter per call", run_spawn, capped=True),
    Method("fmu", "FMU + fmpy master", run_fmu),
    Method("restart", "process restart per step (dymosim)", run_restart, capped=True),
    Method("omc_native", "OpenModelica, hysteresis in Modelica", run_omc_native),
    Method("omc_pyctrl", "OpenModelica + PyCtrl (ExternalObject)", run_omc_pyctrl),
    Method("omc_buildings", "OpenModelica + Buildings Python_3_12", run_omc_buildings),
)}

#: The methods that run in OpenModelica, and the reference the others are compared with there.
OMC_METHODS = ("omc_native", "omc_pyctrl", "omc_buildings")


def reference_of(method: str) -> str:
    """The method a run is checked against: omc_native in omc (same solver), else native (pyctrl-sim)."""
    return "omc_native" if method in OMC_METHODS and method != "omc_native" else "native"



def trajectory(run: Run) -> Optional[Trajectory]:
    """The run's trajectory: kept in memory (Python masters) or read from its .mat result."""
    if run.trajectory is not None:
        return run.trajectory
    if run.result_file is None or not Path(run.result_file).exists():
        return None
    if run.method in OMC_METHODS:
        from . import omc

        try:
            t, T, y = omc.trajectory(run.result_file, run.model, run.step_s, run.measured_horizon_s)
        except ValueError as e:
            raise BenchError(str(e)) from None
        return Trajectory(t, T, y)
    return trajectory_from_mat(run.result_file, *signals(run.model)[:2])


def compare(reference: Trajectory, other: Trajectory) -> dict:
    """How far ``other`` is from ``reference`` over their common samples.

    Returns the number of samples compared, the largest zone temperature difference (K) and
    the number of samples where any command differs.
    """
    n = min(len(reference.time), len(other.time))
    if n == 0:
        return {"samples": 0, "max_dT_K": float("nan"), "command_mismatches": 0}
    if not np.allclose(reference.time[:n], other.time[:n], rtol=0, atol=1e-6):
        raise BenchError("compare: the two trajectories are not sampled at the same times")
    dT = float(np.max(np.abs(reference.T[:n] - other.T[:n])))
    mismatches = int(np.count_nonzero(np.any(reference.y[:n] != other.y[:n], axis=1)))
    return {"samples": int(n), "max_dT_K": dT, "command_mismatches": mismatches}


def method_names() -> List[str]:
    return list(METHODS)
