# SPDX-License-Identifier: BSD-3-Clause
"""The coupling benchmark in OpenModelica: methods ``omc_native``, ``omc_pyctrl`` and ``omc_buildings``.

Each method compiles a small wrapper of a PyCtrl example once (``buildModel``) and then
times the generated simulation executable, run with ``-lv=LOG_STATS``:

================  ======================================================================
``omc_native``    the hysteresis written in Modelica (``PyCtrl.Blocks.SampledHysteresis``)
``omc_pyctrl``    the Python ``pyctrl.controllers:Hysteresis`` through libpyctrl
                  (``PyCtrl.Blocks.SampledController``, one interpreter, the object kept)
``omc_buildings`` the same law in Python (:mod:`pyctrl.bench.buildings_hysteresis`) through
                  the Modelica Buildings library's ``Python_3_12.Functions.exchange``, from a
                  block sampled exactly like SampledController, with ``passPythonObject``
================  ======================================================================

The step and the horizon are changed at run time (``-override``), so one executable
serves every step.  omc's statistics split the run into phases; the benchmark keeps
all of them and reports the initialisation (``pre-initialization`` + ``initialization``,
where libpyctrl starts its interpreter) apart from the loop (``simulation`` +
``event-handling``: omc books the when-clauses, hence every controller call, under
event handling).

``omc_buildings`` needs the Buildings library and its Python library:

- ``PYCTRL_BUILDINGS_LIBRARY``: the path of Buildings' ``package.mo`` (it uses the MSL 4.1.0,
  which omc must be able to load);
- ``PYCTRL_BUILDINGS_PYTHON``: the Python 3.12 that Buildings' ``Python_3_12`` links
  (``-lpython3.12``); default ``python3.12`` on PATH;
- its C library built from ``Resources/src/Utilities/IO/Python_3_12`` against that Python:
  ``python -m pyctrl.bench.omc build-buildings`` compiles it into
  ``<Buildings>/Resources/Library/x86_64-linux``, the platform folder omc searches before the
  ``linux64`` folder that holds the shipped binary.

Where any of it is missing the method is skipped with a message (:class:`Unavailable`).
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Tuple

import numpy as np

from .. import _omc

BUILDINGS_ENV = "PYCTRL_BUILDINGS_LIBRARY"
BUILDINGS_PYTHON_ENV = "PYCTRL_BUILDINGS_PYTHON"
METHOD_NAMES = ("omc_native", "omc_pyctrl", "omc_buildings")
#: Not in the default set: omc_buildings' model run through pyctrl's Buildings drop-in
#: (pyctrl.buildings), installed into a HOME of the benchmark's own (issue 21).
DROPIN = "omc_dropin"
#: The Python module and function that Buildings calls (this folder goes on its PYTHONPATH).
BUILDINGS_MODULE = "buildings_hysteresis"
BUILDINGS_FUNCTION = "hysteresis"
BUILDINGS_LIB = "libModelicaBuildingsPython_3_12.so"


class Unavailable(Exception):
    """A method cannot run here (no omc, no Buildings, the model is not written yet): the message says why."""


@dataclass(frozen=True)
class OmcModel:
    """How a bench model maps onto a Modelica example."""

    cls: str                       # the Modelica class
    nu: int                        # controller inputs (= outputs)
    period: str                    # the parameter that -override sets to the step
    measurements: Tuple[str, ...]  # result variables read as T
    commands: Tuple[str, ...]      # result variables read as y
    weather: bool                  # has a top-level "parameter String weatherFile"
    extra: Tuple[str, ...] = ()    # further result variables kept (figure 1)


MODELS: Dict[str, OmcModel] = {
    "room": OmcModel("PyCtrl.Examples.HysteresisRoom", 1, "con.samplePeriod", ("T_a",), ("y",), False,
                     ("T_out", "Q")),
    "building": OmcModel("PyCtrl.Examples.Building", 3, "samplePeriod", ("T1", "T2", "T3"), ("y1", "y2", "y3"),
                         True, ("T_out", "Q1", "Q2", "Q3")),
    "hydronic": OmcModel("PyCtrl.Examples.Hydronic", 3, "samplePeriod", ("T1", "T2", "T3"), ("y1", "y2", "y3"),
                         True, ("T_out", "Q1", "Q2", "Q3")),
}


def _package_mo() -> Path:
    from .. import _paths

    try:
        return Path(_paths.modelica_package()).resolve()
    except FileNotFoundError as e:
        raise Unavailable(str(e)) from None


def model_available(model: str) -> Optional[str]:
    """None if ``model`` can be built in omc, else why not."""
    m = MODELS.get(model)
    if m is None:
        return f"no Modelica twin of pyctrl-sim model {model!r} (known: {', '.join(MODELS)})"
    pkg = _package_mo().parent
    name = m.cls.split(".")[-1]
    if not (pkg / "Examples" / f"{name}.mo").is_file():
        return f"{m.cls} is not in {pkg} (yet)"
    return None


def buildings_package() -> Path:
    """Buildings' package.mo from PYCTRL_BUILDINGS_LIBRARY, or :class:`Unavailable`."""
    given = os.environ.get(BUILDINGS_ENV, "").strip()
    if not given:
        raise Unavailable(f"${BUILDINGS_ENV} is not set (the path of the Modelica Buildings library's package.mo)")
    p = Path(given).expanduser()
    if p.is_dir():
        p = p / "package.mo"
    if not p.is_file():
        raise Unavailable(f"${BUILDINGS_ENV}={given}: no such package.mo")
    if not (p.parent / "Utilities" / "IO" / "Python_3_12").is_dir():
        raise Unavailable(f"${BUILDINGS_ENV}={given}: this Buildings has no Utilities.IO.Python_3_12")
    return p.resolve()


def buildings_python() -> Tuple[str, Path, Path]:
    """(executable, LIBDIR, include dir) of the Python 3.12 that Buildings links, or :class:`Unavailable`."""
    exe = os.environ.get(BUILDINGS_PYTHON_ENV, "").strip() or "python3.12"
    code = ("import sys, sysconfig; print(sys.executable); print(sysconfig.get_config_var('LIBDIR')); "
            "print(sysconfig.get_paths()['include']); print('%d.%d' % sys.version_info[:2])")
    try:
        p = subprocess.run([exe, "-c", code], capture_output=True, text=True, timeout=60)
    except (OSError, subprocess.TimeoutExpired) as e:
        raise Unavailable(f"Python for Buildings ({exe}; set ${BUILDINGS_PYTHON_ENV}): {e}") from None
    lines = p.stdout.split("\n")
    if p.returncode != 0 or len(lines) < 4:
        raise Unavailable(f"Python for Buildings ({exe}; set ${BUILDINGS_PYTHON_ENV}) does not run: "
                          f"{(p.stderr.strip().splitlines() or ['?'])[0]}")
    if lines[3] != "3.12":
        raise Unavailable(f"{exe} is Python {lines[3]}; Buildings' Python_3_12 links libpython3.12 "
                          f"(set ${BUILDINGS_PYTHON_ENV})")
    libdir = Path(lines[1])
    if not (libdir / "libpython3.12.so").exists():
        raise Unavailable(f"{exe}: no shared libpython3.12.so in {libdir}")
    return lines[0], libdir, Path(lines[2])


def build_buildings_library(package: Path, python: str = "") -> Path:
    """Compile Buildings' Python_3_12 C sources against ``python``; returns the library written.

    The library goes to ``<Buildings>/Resources/Library/x86_64-linux/``: omc puts that folder
    before ``linux64`` (the shipped binary) on the link line and in the run path.
    """
    if python:
        os.environ[BUILDINGS_PYTHON_ENV] = python
    _, libdir, include = buildings_python()
    src = package.parent / "Resources" / "src" / "Utilities" / "IO" / "Python_3_12" / "pythonInterpreter.c"
    if not src.is_file():
        raise Unavailable(f"{src}: not found")
    out_dir = package.parent / "Resources" / "Library" / "x86_64-linux"
    out_dir.mkdir(parents=True, exist_ok=True)
    out = out_dir / BUILDINGS_LIB
    cc = os.environ.get("CC", "cc")
    cmd = [cc, "-std=c99", "-O2", "-fPIC", "-shared", f"-I{include}", "-o", str(out), str(src),
           f"-L{libdir}", "-lpython3.12", f"-Wl,-rpath,{libdir}", f"-Wl,-soname,{BUILDINGS_LIB}"]
    p = subprocess.run(cmd, capture_output=True, text=True)
    if p.returncode != 0:
        raise Unavailable(f"building {out} failed: {' '.join(cmd)}\n{p.stderr[-2000:]}")
    return out


def buildings_ready() -> Tuple[Path, Path]:
    """(Buildings package.mo, libpython3.12 folder) when omc_buildings can run, else :class:`Unavailable`."""
    package = buildings_package()
    _, libdir, _ = buildings_python()
    lib = package.parent / "Resources" / "Library" / "x86_64-linux" / BUILDINGS_LIB
    if not lib.is_file():
        raise Unavailable(f"{lib} is not built: run `python -m pyctrl.bench.omc build-buildings` "
                          f"(with ${BUILDINGS_ENV} and ${BUILDINGS_PYTHON_ENV} set)")
    return package, libdir


def find_omc() -> Path:
    omc = _omc.find_omc()
    if omc is None:
        raise Unavailable(_omc.not_found_message())
    return omc


def _mo_string(text: str) -> str:
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


_BUILDINGS_BLOCK = """
  block BuildingsPython "A Python function called through Buildings.Utilities.IO.Python_3_12 at each sample"
    extends PyCtrl.Interfaces.PartialSampledController;
    parameter String moduleName = "%(module)s";
    parameter String functionName = "%(function)s";
  protected
    Buildings.Utilities.IO.Python_3_12.Functions.BaseClasses.PythonObject pytObj =
      Buildings.Utilities.IO.Python_3_12.Functions.BaseClasses.PythonObject();
  equation
    // The same sampling as PyCtrl.Blocks.SampledController: only the coupling differs.
    when sample(startTime, samplePeriod) then
      y = Buildings.Utilities.IO.Python_3_12.Functions.exchange(
        moduleName=moduleName, functionName=functionName, dblWri=u, intWri={0}, nDblWri=nu, nDblRea=ny,
        nIntWri=0, nIntRea=0, nStrWri=0, strWri={""}, pytObj=pytObj, passPythonObject=true);
    end when;
  end BuildingsPython;
"""


def class_name(model: str, method: str) -> str:
    return f"PyCtrlBench.{model}_{method}"


def package_text(model: str, method: str, weather: Optional[str]) -> str:
    """The wrapper package: one model, ``model`` under ``method``'s controller."""
    from .methods import SETTINGS, SETTINGS_JSON

    m = MODELS[model]
    # The room's controller carries its own period; the buildings bind it to the top level.
    period = "samplePeriod=900" if m.period.startswith("con.") else "samplePeriod=samplePeriod"
    size = f"nu={m.nu}, ny={m.nu}, {period}"
    if method == "omc_native":
        con = (f"redeclare PyCtrl.Blocks.SampledHysteresis con({size}, low={SETTINGS['low']!r}, "
               f"high={SETTINGS['high']!r})")
    elif method == "omc_pyctrl":
        from .methods import PYTHON_TARGET

        con = (f"redeclare PyCtrl.Blocks.SampledController con({size}, target={_mo_string(PYTHON_TARGET)}, "
               f"settings={_mo_string(SETTINGS_JSON)})")
    elif method in ("omc_buildings", DROPIN):
        con = f"redeclare PyCtrlBench.BuildingsPython con({size})"
    else:
        raise ValueError(method)
    mods = ([f"weatherFile={_mo_string(weather)}"] if m.weather and weather else []) + [con]
    block = _BUILDINGS_BLOCK % {"module": BUILDINGS_MODULE, "function": BUILDINGS_FUNCTION} \
        if method in ("omc_buildings", DROPIN) else ""
    return (f'package PyCtrlBench "Written by pyctrl bench coupling"\n{block}'
            f"  model {model}_{method}\n    extends {m.cls}({', '.join(mods)});\n"
            f"  end {model}_{method};\nend PyCtrlBench;\n")


@dataclass
class Executable:
    """A compiled benchmark model."""

    model: str
    method: str
    folder: Path
    exe: Path
    env: Dict[str, str]


def compile_model(model: str, method: str, folder: Path, weather: Optional[str], rtol: float,
                  log=None, buildings_home: Optional[Path] = None) -> Executable:
    """buildModel() the wrapper of ``model`` under ``method`` in ``folder``; :class:`Unavailable` if it cannot.

    For ``omc_dropin``, ``buildings_home`` is a HOME whose ``.openmodelica/binaries/Buildings`` is used
    as it is (default: a new one beside ``folder`` with the drop-in installed).
    """
    omc = find_omc()
    why = model_available(model)
    if why:
        raise Unavailable(why)
    from .methods import child_env

    env = child_env()
    loads = [f"loadFile({_mo_string(str(_package_mo()))}); getErrorString();"]
    if method == "omc_buildings":
        package, libdir = buildings_ready()
        loads.append(f"loadFile({_mo_string(str(package))}); getErrorString();")
        # Buildings' link line names -lpython3.12 without a folder.
        env["LIBRARY_PATH"] = str(libdir) + (os.pathsep + env["LIBRARY_PATH"] if env.get("LIBRARY_PATH") else "")
        env["LD_LIBRARY_PATH"] = str(libdir) + (os.pathsep + env["LD_LIBRARY_PATH"]
                                                if env.get("LD_LIBRARY_PATH") else "")
        # Buildings puts PYTHONPATH on its isolated interpreter's sys.path: the module is in this folder.
        here = str(Path(__file__).resolve().parent)
        env["PYTHONPATH"] = here + os.pathsep + env.get("PYTHONPATH", "")
    if method == DROPIN:
        from ..buildings import InstallError
        from ..buildings import install as install_dropin

        package = buildings_package()
        loads.append(f"loadFile({_mo_string(str(package))}); getErrorString();")
        # omc links and runs with $HOME/.openmodelica/binaries/Buildings ahead of Buildings' folders.
        home = Path(buildings_home) if buildings_home else Path(folder).resolve().parent / f"{Path(folder).name}_home"
        if not buildings_home:
            try:
                install_dropin(folder=home / ".openmodelica" / "binaries" / "Buildings", versions=("Python_3_12",))
            except InstallError as e:
                raise Unavailable(f"the Buildings drop-in: {e}") from None
        env["HOME"] = str(home)
        here = str(Path(__file__).resolve().parent)
        env["PYTHONPATH"] = here + os.pathsep + env.get("PYTHONPATH", "")
    m = MODELS[model]
    keep = "|".join(re.escape(v) for v in ("time",) + m.measurements + m.commands + m.extra)
    folder = Path(folder).resolve()
    if folder.exists():
        shutil.rmtree(folder)
    folder.mkdir(parents=True)
    (folder / "PyCtrlBench.mo").write_text(package_text(model, method, weather))
    name = class_name(model, method)
    script = "\n".join(loads + [
        'loadFile("PyCtrlBench.mo"); getErrorString();',
        f'buildModel({name}, stopTime=86400, tolerance={rtol!r}, numberOfIntervals=96, '
        f'variableFilter="^({keep})$", fileNamePrefix="sim"); getErrorString();', ""])
    if log:
        log(f"omc: building {name} in {folder} ...")
    t0 = time.perf_counter()
    out = _omc.run_script(omc, script, folder, timeout=1800, check=False, env=env, name="build.mos")
    exe = folder / "sim"
    if not exe.is_file():
        raise Unavailable(f"omc could not build {name} ({folder / 'build.mos'}):\n{out[-3000:]}")
    if log:
        log(f"omc: built {name} in {time.perf_counter() - t0:.1f} s")
    return Executable(model, method, folder, exe, env)


# "|  ...  | |   0.154612s [ 54.1%] simulation"; the share can be "[-nan%]" in a very short run.
_TIMER = re.compile(r"^\|.*?\|\s+([0-9.eE+-]+)s\s+(?:\[[^\]]*\]\s+)?(\S.*?)\s*$")
_COUNT = re.compile(r"^\|.*?\|\s+(\d+)\s+(time events|state events|steps taken|calls of functionODE|"
                    r"evaluations of jacobian)\s*$")


def parse_stats(stdout: str) -> Dict[str, float]:
    """omc's LOG_STATS timers (seconds) and counters from a simulation executable's output."""
    stats: Dict[str, float] = {}
    for line in stdout.splitlines():
        c = _COUNT.match(line)
        if c:
            stats[c.group(2)] = int(c.group(1))
            continue
        t = _TIMER.match(line)
        if t:
            stats.setdefault(t.group(2), float(t.group(1)))
    return stats


def phases(stats: Dict[str, float]) -> Dict[str, float]:
    """omc's timers grouped:

    - init_s: pre-initialization + initialization (libpyctrl starts Python here);
    - loop_s: simulation + event-handling (the controller calls are in event-handling);
    - event_s: event-handling alone;
    - run_s: everything after the initialisation (loop_s plus the solver's own work, steps,
      output and overhead), that is total minus init_s;
    - total_s: omc's total;
    - cpu_s: the process's CPU time, user + system (not one of omc's timers).
    """
    try:
        init = stats["pre-initialization"] + stats["initialization"]
        return {"init_s": init,
                "loop_s": stats["simulation"] + stats["event-handling"],
                "event_s": stats["event-handling"],
                # omc's total leaves out reading the XML files.
                "run_s": stats["total"] - init,
                "total_s": stats["total"],
                "cpu_s": stats.get("process cpu", float("nan"))}
    except KeyError as e:
        raise ValueError(f"no {e.args[0]!r} timer in omc's LOG_STATS output") from None


def _experiment_file(ex: Executable, step: float, stop_time: float, rtol: float,
                     output_step: Optional[float] = None) -> Path:
    """A copy of the executable's init XML with this run's horizon, output step and tolerance.

    omc 1.26.9's ``-override`` rejects startTime/stopTime/stepSize/tolerance ("override
    variable name not found in model"), so the run gets its own setup file (``-f``) instead.
    """
    out = step if output_step is None else output_step
    path = ex.folder / f"sim_init_{step:g}_{stop_time:g}_{rtol:g}_{out:g}.xml"
    if not path.is_file():
        text = (ex.folder / "sim_init.xml").read_text()
        values = {"startTime": "0", "stopTime": repr(float(stop_time)), "stepSize": repr(float(out)),
                  "tolerance": repr(float(rtol))}
        for key, value in values.items():
            text, n = re.subn(rf'(<DefaultExperiment\b[^>]*?\b{key}\s*=\s*)"[^"]*"', rf'\g<1>"{value}"', text,
                              count=1, flags=re.S)
            if n != 1:
                raise RuntimeError(f"{ex.folder / 'sim_init.xml'}: no {key} in DefaultExperiment")
        path.write_text(text)
    return path


def run_executable(ex: Executable, step: float, stop_time: float, rtol: float, result: Path,
                   extra_env: Optional[Dict[str, str]] = None, wrap: Optional[List[str]] = None,
                   output_step: Optional[float] = None, flags: Tuple[str, ...] = ()):
    """Run the executable once; returns (process wall seconds, stats, stdout).

    The result has a row every ``output_step`` (default: every sample) plus the rows omc
    writes around each event (unless ``flags`` holds ``-noEventEmit``).  ``wrap`` is put in
    front of the command (``/usr/bin/time -v -o FILE``).
    """
    m = MODELS[ex.model]
    n = int(round(stop_time / step))
    setup = _experiment_file(ex, step, stop_time, rtol, output_step)
    cmd = (wrap or []) + [str(ex.exe), "-lv=LOG_STATS", f"-f={setup}", f"-override={m.period}={step!r}",
                          f"-r={Path(result).resolve()}", *flags]
    env = dict(ex.env, **(extra_env or {}))
    import resource

    r0 = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    p = subprocess.run(cmd, cwd=ex.folder, env=env, capture_output=True, text=True)
    wall = time.perf_counter() - t0
    r1 = resource.getrusage(resource.RUSAGE_CHILDREN)
    if p.returncode != 0 or "The simulation finished successfully" not in p.stdout:
        raise RuntimeError(f"{ex.method} on {ex.model} at step {step:g} s: {' '.join(cmd)} exited with "
                           f"{p.returncode}:\n{p.stdout[-3000:]}\n{p.stderr[-2000:]}")
    stats = parse_stats(p.stdout)
    # The process's CPU time (user + system): less sensitive than omc's real-time timers to
    # other work on a shared machine (runs are sequential, so the children's delta is this run).
    stats["process cpu"] = (r1.ru_utime - r0.ru_utime) + (r1.ru_stime - r0.ru_stime)
    missing = [k for k in ("pre-initialization", "initialization", "simulation", "event-handling", "total")
               if k not in stats]
    if missing:
        raise RuntimeError(f"{ex.method} on {ex.model} at step {step:g} s: no {', '.join(missing)} timer in "
                           f"omc's LOG_STATS output of {' '.join(cmd)}:\n{p.stdout[-3000:]}")
    if stats.get("time events", 0) < n + 1:
        raise RuntimeError(f"{ex.method} on {ex.model}: {stats.get('time events', 0)} time events for {n + 1} "
                           f"samples; did -override of {m.period} take effect?")
    return wall, stats, p.stdout + p.stderr


def trajectory(result: Path, model: str, step: float, stop_time: float):
    """(time, T, y) at the sample instants k*step, after the exchange: omc writes a row before and
    after every event, so the last row at each sample time is taken."""
    from .methods import read_mat

    m = MODELS[model]
    cols = read_mat(result, ("time",) + m.measurements + m.commands)
    t = cols["time"]
    n = int(round(stop_time / step))
    want = np.arange(n + 1) * step
    tol = 1e-9 * max(1.0, stop_time)
    idx = np.searchsorted(t, want + tol, side="right") - 1
    if np.any(idx < 0) or np.any(np.abs(t[np.clip(idx, 0, None)] - want) > tol):
        raise ValueError(f"{result}: not every sample instant of step {step:g} s is in the result")
    T = np.column_stack([cols[v][idx] for v in m.measurements])
    y = np.column_stack([cols[v][idx] for v in m.commands])
    return want, T, y


# ------------------------------------------------------------------ cost per call against the number of calls

def _max_rss_mb(path: Path) -> Optional[float]:
    try:
        text = path.read_text()
    except OSError:
        return None
    found = re.search(r"Maximum resident set size \(kbytes\):\s*(\d+)", text)
    return int(found.group(1)) / 1024.0 if found else None


def per_call(calls: List[int], step: float, folder: Path, methods=METHOD_NAMES, repeat: int = 1,
             rtol: float = 1e-6, log=None) -> dict:
    """``pyctrl bench calls``: HysteresisRoom for ``calls`` samples at ``step`` under each omc method.

    Each run is timed by omc (LOG_STATS) and measured by ``/usr/bin/time -v`` for its
    largest resident set; the result keeps 1000 grid rows and no event rows (``-noEventEmit``),
    so writing it costs the same for every length.  Returns the report (also written to
    ``folder/calls.json``).
    """
    import json
    import statistics

    from .coupling import check_output_folder

    check_output_folder(folder, "pyctrl bench calls: --output")
    folder = Path(folder).resolve()
    folder.mkdir(parents=True, exist_ok=True)
    timer = Path("/usr/bin/time")
    exes, skipped = {}, []
    for name in methods:
        try:
            exes[name] = compile_model("room", name, folder / "omc" / f"room_{name}", None, rtol, log=log)
        except Unavailable as e:
            skipped.append({"method": name, "reason": str(e)})
            print(f"pyctrl bench calls: {name} skipped: {e}", file=sys.stderr, flush=True)
    if "omc_native" not in exes:
        raise Unavailable("omc_native cannot run, so nothing can be compared: " +
                          "; ".join(s["reason"] for s in skipped if s["method"] == "omc_native"))
    rows = []
    for n in calls:
        stop = (n - 1) * step
        runs: Dict[str, list] = {name: [] for name in exes}
        finals = {}
        for rep in range(repeat):
            for name, ex in exes.items():
                res = folder / f"room_{name}_{n}.mat"
                rss_file = folder / f"room_{name}_{n}.time"
                wrap = [str(timer), "-v", "-o", str(rss_file)] if timer.is_file() else None
                wall, stats, _ = run_executable(ex, step, stop, rtol, res, wrap=wrap,
                                                output_step=stop / 1000.0, flags=("-noEventEmit",))
                ph = phases(stats)
                ph["wall_s"] = wall
                ph["max_rss_mb"] = _max_rss_mb(rss_file)
                runs[name].append(ph)
                from .methods import read_mat

                finals[name] = read_mat(res, ["time", "T_a"])["T_a"]
                res.unlink()
                if log:
                    log(f"[{rep + 1}/{repeat}] {n:8d} calls {name:14s}: loop {ph['loop_s']:.3f} s, "
                        f"init {ph['init_s']:.3f} s, max RSS {ph['max_rss_mb'] or float('nan'):.1f} MB")
        base = statistics.median(r["loop_s"] for r in runs["omc_native"])
        for name, rs in runs.items():
            med = {k: (statistics.median(r[k] for r in rs) if rs[0][k] is not None else None) for k in rs[0]}
            rows.append({"calls": n, "method": name, **med,
                         "us_per_call_over_native": (med["loop_s"] - base) / n * 1e6,
                         # Same law, same solver: the temperatures on the output grid must agree.
                         "max_dT_K_vs_native": float(np.max(np.abs(finals[name] - finals["omc_native"])))})
    report = {"model": "room (PyCtrl.Examples.HysteresisRoom)", "step_s": step, "repeat": repeat, "rtol": rtol,
              "results": rows, "skipped": skipped, "loadavg_at_end": list(os.getloadavg())}
    from .._atomic import write_json

    write_json(folder / "calls.json", report)
    return report


def format_calls(report: dict) -> str:
    lines = [f"{'calls':>9s}{'method':>15s}{'init_s':>9s}{'loop_s':>10s}{'us/call over native':>21s}"
             f"{'cpu_s':>9s}{'max RSS MB':>12s}{'max dT K':>10s}"]
    for r in report["results"]:
        rss = "-" if r["max_rss_mb"] is None else f"{r['max_rss_mb']:.1f}"
        lines.append(f"{r['calls']:9d}{r['method']:>15s}{r['init_s']:9.3f}{r['loop_s']:10.3f}"
                     f"{r['us_per_call_over_native']:21.2f}{r['cpu_s']:9.3f}{rss:>12s}"
                     f"{r['max_dT_K_vs_native']:10.2g}")
    lines.append(f"HysteresisRoom at a {report['step_s']:g} s step, median of {report['repeat']}; loop = omc's "
                 f"simulation + event-handling (real time); cpu = the process's user + system time")
    return "\n".join(lines)


# ------------------------------------------------------------------ per-call scaling

def _main(argv=None) -> int:
    import argparse

    ap = argparse.ArgumentParser(prog="python -m pyctrl.bench.omc",
                                 description="Helpers of the OpenModelica coupling benchmark.")
    sub = ap.add_subparsers(dest="cmd", required=True)
    b = sub.add_parser("build-buildings", help="compile Buildings' Python_3_12 C library against Python 3.12")
    b.add_argument("--library", default=None, help=f"Buildings' package.mo (default ${BUILDINGS_ENV})")
    b.add_argument("--python", default="", help=f"the Python 3.12 executable (default ${BUILDINGS_PYTHON_ENV} "
                                                f"or python3.12)")
    args = ap.parse_args(argv)
    try:
        if args.library:
            os.environ[BUILDINGS_ENV] = args.library
        out = build_buildings_library(buildings_package(), args.python)
    except Unavailable as e:
        print(f"python -m pyctrl.bench.omc: {e}", file=sys.stderr)
        return 1
    print(out)
    return 0


if __name__ == "__main__":
    sys.exit(_main())
