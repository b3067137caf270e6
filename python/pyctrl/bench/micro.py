# SPDX-License-Identifier: BSD-3-Clause
"""``pyctrl bench micro``: the cost of one controller exchange, per coupling mechanism, in microseconds.

Every mechanism carries the coupling benchmark's exchange (3 temperatures in, the 20/21 degC
Hysteresis, 3 commands out):

``pyctrl (C loop)``
    pyctrl_exchange() called from a C loop (``exchange_loop.c``, compiled here with ``$CC``
    or ``cc`` against the libpyctrl in use): the ExternalObject's per-sample cost, nothing
    else in the figure.
``pyctrl (ctypes loop)``
    the same call from a Python loop through ctypes: adds ctypes' own call overhead, shown
    only to make that overhead visible.
``Hysteresis.exchange alone``
    the controller called from a Python loop: its own work (numpy on 3 inputs), which every
    mechanism pays; what pyctrl adds is the difference to ``pyctrl (C loop)``.
``FMU step (fmpy)``
    one ``setReal`` + ``doStep`` + ``getReal`` of FMU2Slave on the "room" model's FMU
    (2 states, 60 s step, so CVODE's integration of a tiny model is in it) plus the
    Python Hysteresis call; ``FMU set+get only`` leaves out doStep.
``new interpreter per call``
    ``python -m pyctrl.bench.onecall`` started with subprocess for every call, the
    controller pickled in between (method 3); ``bare interpreter`` is ``python -c pass``,
    the floor of any process-per-call scheme.
``file ping-pong``
    two processes, this one and a controller process, exchanging a request and a reply
    file per call (written to a temporary name and renamed; both sides poll).
"""
from __future__ import annotations

import ctypes
import json
import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from .. import _paths
from ..errors import PyctrlError
from .methods import PYTHON_TARGET, SETTINGS, SETTINGS_JSON, child_env


class MicroError(PyctrlError, RuntimeError):
    """A micro-benchmark could not run (missing compiler, FMU export failure, a child failed)."""


def _include_dir():
    try:
        return _paths.include_dir()
    except FileNotFoundError:
        # A source checkout: the headers are in csrc/include.
        d = Path(__file__).resolve().parents[3] / "csrc" / "include"
        if (d / "pyctrl.h").is_file():
            return d
        raise


def c_loop(workdir: Path, calls: int, repeat: int) -> list:
    """ns per pyctrl_exchange() from C, one figure per repetition."""
    lib = _paths.libpyctrl_path()
    exe = workdir / "exchange_loop"
    cc = os.environ.get("CC") or shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        raise MicroError("pyctrl bench micro: no C compiler ($CC, cc or gcc) to build the exchange loop")
    cmd = [cc, "-std=c99", "-O2", "-Wall", "-o", str(exe), str(Path(__file__).with_name("exchange_loop.c")),
           f"-I{_include_dir()}", str(lib), f"-Wl,-rpath,{lib.parent}"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise MicroError(f"pyctrl bench micro: compiling the exchange loop failed: {' '.join(cmd)}\n{p.stderr}")
    p = subprocess.run([str(exe), PYTHON_TARGET, SETTINGS_JSON, str(calls), str(repeat)], env=child_env(),
                       capture_output=True, text=True)
    if p.returncode != 0:
        raise MicroError(f"pyctrl bench micro: the exchange loop failed ({p.returncode}):\n{p.stderr[-3000:]}")
    return json.loads(p.stdout)["ns_per_call"]


def ctypes_loop(calls: int, repeat: int) -> list:
    """ns per pyctrl_exchange() through ctypes, from this interpreter (libpyctrl attaches to it)."""
    lib = ctypes.CDLL(str(_paths.libpyctrl_path()))
    lib.pyctrl_new.restype = ctypes.c_void_p
    lib.pyctrl_new.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_int]
    lib.pyctrl_exchange.restype = ctypes.c_int
    lib.pyctrl_exchange.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_void_p, ctypes.c_int,
                                    ctypes.c_void_p, ctypes.c_int]
    lib.pyctrl_free.argtypes = [ctypes.c_void_p]
    lib.pyctrl_last_error.restype = ctypes.c_char_p
    c = lib.pyctrl_new(PYTHON_TARGET.encode(), SETTINGS_JSON.encode(), 3, 3)
    if not c:
        raise MicroError(f"pyctrl bench micro: pyctrl_new failed: {lib.pyctrl_last_error().decode()}")
    lo, hi = (ctypes.c_double * 3)(19.5, 19.5, 19.5), (ctypes.c_double * 3)(21.5, 21.5, 21.5)
    y = (ctypes.c_double * 3)()
    pa, pb, py = ctypes.addressof(lo), ctypes.addressof(hi), ctypes.addressof(y)
    exchange = lib.pyctrl_exchange
    out = []
    try:
        for _ in range(repeat):
            t0 = time.perf_counter()
            for k in range(calls):
                if exchange(c, k * 60.0, pb if k & 1 else pa, 3, py, 3) != 0:
                    raise MicroError(f"pyctrl bench micro: exchange failed: {lib.pyctrl_last_error().decode()}")
            out.append((time.perf_counter() - t0) / calls * 1e9)
    finally:
        lib.pyctrl_free(c)
    return out


def controller_alone(calls: int, repeat: int) -> list:
    """ns per Hysteresis.exchange() called from Python: the controller's own work, no coupling."""
    import numpy as np

    from ..controllers import Hysteresis

    lo, hi = np.full(3, 19.5), np.full(3, 21.5)
    out = []
    for _ in range(repeat):
        ctrl = Hysteresis(**SETTINGS)
        exchange = ctrl.exchange
        t0 = time.perf_counter()
        for k in range(calls):
            exchange(k * 60.0, hi if k & 1 else lo)
        out.append((time.perf_counter() - t0) / calls * 1e9)
    return out


def fmu_steps(workdir: Path, calls: int, repeat: int) -> dict:
    """ns per (set, doStep, get) + Hysteresis on the room FMU, and per (set, get) alone."""
    import fmpy
    import numpy as np
    from fmpy.fmi2 import FMU2Slave

    from ..controllers import Hysteresis
    from ..fmu import export_fmu

    path = workdir / "room.fmu"
    if not path.exists():
        export_fmu("room", path)
    md = fmpy.read_model_description(str(path))
    unzipped = fmpy.extract(str(path), unzipdir=str(workdir / "room"))
    vr = {v.name: v.valueReference for v in md.modelVariables}
    meas, cmd = [vr["T_a"]], [vr["y"]]
    full, setget = [], []
    h = 60.0
    for _ in range(repeat):
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                        instanceName="micro")
        fmu.instantiate()
        fmu.setupExperiment(tolerance=1e-6, startTime=0.0)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        ctrl = Hysteresis(**SETTINGS)
        t0 = time.perf_counter()
        for k in range(calls):
            y = ctrl.exchange(k * h, np.array(fmu.getReal(meas)))
            fmu.setReal(cmd, y)
            fmu.doStep(currentCommunicationPoint=k * h, communicationStepSize=h)
        full.append((time.perf_counter() - t0) / calls * 1e9)
        t0 = time.perf_counter()
        for k in range(calls):
            fmu.setReal(cmd, fmu.getReal(meas))
        setget.append((time.perf_counter() - t0) / calls * 1e9)
        fmu.terminate()
        fmu.freeInstance()
    return {"full": full, "set_get": setget}


def process_per_call(workdir: Path, calls: int, repeat: int) -> dict:
    """ns per onecall process (method 3) and per bare ``python -c pass``."""
    env = child_env()
    python = env["PYCTRL_PYTHON"]
    onecall, bare = [], []
    for r in range(repeat):
        state = workdir / f"onecall_{r}.pickle"
        t0 = time.perf_counter()
        for k in range(calls):
            u = "19.5" if k % 2 == 0 else "21.5"
            p = subprocess.run([python, "-m", "pyctrl.bench.onecall", str(state), PYTHON_TARGET, SETTINGS_JSON, "3",
                                repr(k * 60.0), u, u, u], env=env, capture_output=True, text=True)
            if p.returncode != 0:
                raise MicroError(f"pyctrl bench micro: onecall failed ({p.returncode}):\n{p.stderr[-3000:]}")
            expected = "1.0" if k % 2 == 0 else "0.0"
            if p.stdout.split() != [expected] * 3:
                raise MicroError(f"pyctrl bench micro: onecall replied {p.stdout!r}, expected {expected} x 3")
        onecall.append((time.perf_counter() - t0) / calls * 1e9)
        state.unlink(missing_ok=True)
        t0 = time.perf_counter()
        for _ in range(calls):
            subprocess.run([python, "-c", "pass"], env=env, check=True)
        bare.append((time.perf_counter() - t0) / calls * 1e9)
    return {"onecall": onecall, "bare": bare}


# The controller side of file ping-pong, run as `python -c`: it polls for
# the request file, answers through a reply file, and stops on "stop".
_PONG = r"""
import os, sys
import numpy as np
from pyctrl.controllers import Hysteresis
d = sys.argv[1]
req, rep, tmp = os.path.join(d, "req"), os.path.join(d, "rep"), os.path.join(d, "rep.tmp")
ctrl = Hysteresis(low=20.0, high=21.0)
open(os.path.join(d, "ready"), "w").close()
while True:
    try:
        with open(req) as f:
            text = f.read()
    except FileNotFoundError:
        continue
    os.remove(req)
    if text == "stop":
        break
    parts = [float(v) for v in text.split()]
    y = ctrl.exchange(parts[0], np.array(parts[1:]))
    with open(tmp, "w") as f:
        f.write(" ".join(repr(float(v)) for v in y))
    os.replace(tmp, rep)
"""


def file_pingpong(workdir: Path, calls: int, repeat: int) -> list:
    """ns per round trip: write the request, wait for and read the reply."""
    env = child_env()
    out = []
    for r in range(repeat):
        d = workdir / f"pingpong_{r}"
        d.mkdir()
        req, tmp, rep = d / "req", d / "req.tmp", d / "rep"
        child = subprocess.Popen([env["PYCTRL_PYTHON"], "-c", _PONG, str(d)], env=env)
        try:
            deadline = time.monotonic() + 60
            while not (d / "ready").exists():
                if child.poll() is not None or time.monotonic() > deadline:
                    raise MicroError("pyctrl bench micro: the ping-pong controller process did not start")
                time.sleep(0.001)
            t0 = time.perf_counter()
            for k in range(calls):
                u = "19.5" if k % 2 == 0 else "21.5"
                with open(tmp, "w") as f:
                    f.write(f"{k * 60.0!r} {u} {u} {u}")
                os.replace(tmp, req)
                while True:
                    try:
                        with open(rep) as f:
                            text = f.read()
                        break
                    except FileNotFoundError:
                        if child.poll() is not None:
                            raise MicroError("pyctrl bench micro: the ping-pong controller process died") from None
                os.remove(rep)
                if text.split()[0] != ("1.0" if k % 2 == 0 else "0.0"):
                    raise MicroError(f"pyctrl bench micro: ping-pong reply {text!r} is wrong at call {k}")
            out.append((time.perf_counter() - t0) / calls * 1e9)
            with open(tmp, "w") as f:
                f.write("stop")
            os.replace(tmp, req)
            child.wait(timeout=30)
        finally:
            if child.poll() is None:
                child.kill()
                child.wait()
    return out


def run(calls=100000, slow_calls=30, pingpong_calls=2000, repeat=3, workdir=None, output=None) -> dict:
    """Run every micro-benchmark; returns (and writes to ``output`` if given) the report."""
    if min(calls, slow_calls, pingpong_calls, repeat) < 1:
        raise MicroError("pyctrl bench micro: --calls, --slow-calls, --pingpong-calls and --repeat must be >= 1")
    with tempfile.TemporaryDirectory(prefix="pyctrl-micro-") as tmp:
        work = Path(workdir) if workdir is not None else Path(tmp)
        work.mkdir(parents=True, exist_ok=True)
        ns = {}
        ns["pyctrl (C loop)"] = c_loop(work, calls, repeat)
        ns["pyctrl (ctypes loop)"] = ctypes_loop(calls, repeat)
        ns["Hysteresis.exchange alone (Python)"] = controller_alone(calls, repeat)
        f = fmu_steps(work, calls, repeat)
        ns["FMU step (fmpy)"] = f["full"]
        ns["FMU set+get only (fmpy)"] = f["set_get"]
        ns["file ping-pong"] = file_pingpong(work, pingpong_calls, repeat)
        p = process_per_call(work, slow_calls, repeat)
        ns["new interpreter per call (onecall)"] = p["onecall"]
        ns["bare interpreter (python -c pass)"] = p["bare"]
    counts = {"pyctrl (C loop)": calls, "pyctrl (ctypes loop)": calls, "FMU step (fmpy)": calls,
              "Hysteresis.exchange alone (Python)": calls,
              "FMU set+get only (fmpy)": calls, "file ping-pong": pingpong_calls,
              "new interpreter per call (onecall)": slow_calls, "bare interpreter (python -c pass)": slow_calls}
    report = {
        "unit": "microseconds per exchange (median of repetitions)",
        "repeat": repeat,
        "results": [{"mechanism": k, "us": statistics.median(v) / 1000.0, "runs_us": [x / 1000.0 for x in v],
                     "calls": counts[k]} for k, v in ns.items()],
        "python": sys.version.split()[0],
        "loadavg_at_end": list(os.getloadavg()),
    }
    if output is not None:
        from .._atomic import write_json

        write_json(output, report)
    return report


def format_table(report: dict) -> str:
    base = next(r["us"] for r in report["results"] if r["mechanism"] == "pyctrl (C loop)")
    lines = [f"{'mechanism':38s}{'us/exchange':>14s}{'x pyctrl':>12s}{'calls':>9s}"]
    for r in report["results"]:
        lines.append(f"{r['mechanism']:38s}{r['us']:14.2f}{r['us'] / base:12.0f}{r['calls']:9d}")
    lines.append(f"median of {report['repeat']} repetitions")
    return "\n".join(lines)
