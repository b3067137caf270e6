# SPDX-License-Identifier: BSD-3-Clause
"""``pyctrl bench coupling``: simulation time against communication step, per coupling method.

The analogue of the paper's Figures 3 and 4 (and Figure 1) for the "building"
and "hydronic" models: every method of :mod:`pyctrl.bench.methods` simulates
``days`` days at each communication step, ``repeat`` times, with the methods
interleaved inside each repetition (and their order rotated from one
repetition to the next) so that machine noise hits them alike.

Writes into the output folder:

- ``coupling.csv``: model, method, step_s, wall_s (median over the runs), runs, states,
  extrapolated, measured_horizon_s, calls, and for the omc methods the medians of omc's own
  timers: init_s (pre-initialization + initialization), loop_s (simulation + event-handling),
  event_s (event-handling alone), run_s (all after the initialisation, solver included) and
  cpu_s (the process's user + system CPU time, which other work on the machine disturbs less);
- ``coupling.json``: the configuration, every run's time, and the agreement of every
  method with the native run (largest zone temperature difference, command mismatches);
- ``coupling_<model>.png``: time against step, log-log, one line per method;
- ``figure1.png``: zone temperatures and heat input over the horizon at 900 s, both models;
- ``trajectories/<model>_<method>_<step>.csv``: time, T1..Tn, y1..yn (the model's
  measurements and commands in order) of the last repetition (what the agreement was
  computed from);
- ``omc/<model>_<method>/``: the omc methods' compiled executables.

The omc methods are checked against ``omc_native`` (same tool, same solver), ``omc_native``
against pyctrl-sim's ``native``; the others against ``native``.  An omc method that cannot
run here (no omc, no Buildings, the Modelica model not written) is skipped with a message,
kept in the JSON under ``skipped``.
- ``weather_synthetic.mos`` when no weather file is given: pvlib's clear sky with seeded
  clouds (:func:`pyctrl.weather.synthetic`), written once so every method reads the same file.
"""
from __future__ import annotations

import csv
import json
import os
import platform
import statistics
import sys
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Dict, List, Optional, Sequence

from . import DEFAULT_METHODS, DEFAULT_MODELS, DEFAULT_STEPS
from . import methods as M
#: The step of the paper's Figure 1.
FIGURE1_STEP = 900.0

CSV_COLUMNS = ("model", "method", "step_s", "wall_s", "runs", "states", "extrapolated", "measured_horizon_s",
               "calls", "init_s", "loop_s", "event_s", "run_s", "cpu_s")
#: The models that figure 1 shows (zones T1..T3, heat Q1..Q3, outdoor T_out).
FIGURE1_MODELS = ("building", "hydronic")


@dataclass
class Config:
    """What ``pyctrl bench coupling`` runs (validated by :func:`check_config`)."""

    output: Path
    days: float = 7.0
    steps: Sequence[float] = DEFAULT_STEPS
    models: Sequence[str] = DEFAULT_MODELS
    methods: Sequence[str] = DEFAULT_METHODS
    repeat: int = 3
    weather: Optional[str] = None
    max_calls: int = 2000
    rtol: float = 1e-6
    quiet: bool = False


def check_output_folder(path, what: str) -> None:
    """Raise :class:`~pyctrl.bench.methods.BenchError` unless ``path`` is, or can be made, a writable folder."""
    p = Path(path)
    if p.exists():
        if not p.is_dir():
            raise M.BenchError(f"{what}: output folder {p} exists and is not a folder")
        if not os.access(p, os.W_OK | os.X_OK):
            raise M.BenchError(f"{what}: output folder {p} is not writable")
        return
    parent = p.absolute().parent
    while not parent.exists():
        parent = parent.parent
    if not parent.is_dir():
        raise M.BenchError(f"{what}: cannot create output folder {p}: {parent} is not a folder")
    if not os.access(parent, os.W_OK | os.X_OK):
        raise M.BenchError(f"{what}: cannot create output folder {p}: {parent} is not writable")


def check_config(cfg: Config) -> None:
    """Raise :class:`~pyctrl.bench.methods.BenchError` naming the first bad setting."""
    if not cfg.days > 0:
        raise M.BenchError(f"pyctrl bench coupling: --days must be > 0, got {cfg.days}")
    if not cfg.steps or any(not s > 0 for s in cfg.steps):
        raise M.BenchError(f"pyctrl bench coupling: --steps must be positive seconds, got {list(cfg.steps)}")
    horizon = cfg.days * 86400.0
    for s in cfg.steps:
        if abs(horizon / s - round(horizon / s)) > 1e-9:
            raise M.BenchError(f"pyctrl bench coupling: the horizon ({horizon:g} s) is not a whole number of "
                               f"steps of {s:g} s")
    unknown = [m for m in cfg.methods if m not in M.METHODS]
    if unknown or not cfg.methods:
        raise M.BenchError(f"pyctrl bench coupling: unknown method(s) {', '.join(unknown) or '(none given)'}; "
                           f"known: {', '.join(M.METHODS)}")
    from .. import _optional

    if "fmu" in cfg.methods and _optional.missing("fmpy"):
        raise M.BenchError(_optional.message("fmpy", "pyctrl bench coupling: method fmu") +
                           "; or leave fmu out of --methods")
    if cfg.repeat < 1:
        raise M.BenchError(f"pyctrl bench coupling: --repeat must be >= 1, got {cfg.repeat}")
    if cfg.max_calls < 2:
        raise M.BenchError(f"pyctrl bench coupling: --max-calls must be >= 2, got {cfg.max_calls}")
    if cfg.weather is not None and not Path(cfg.weather).is_file():
        raise M.BenchError(f"pyctrl bench coupling: weather file {cfg.weather} does not exist")
    if not cfg.models:
        raise M.BenchError("pyctrl bench coupling: --models is empty")
    import pyctrl
    from ..errors import PyctrlError

    for model in cfg.models:
        try:
            pyctrl.describe(model)
        except PyctrlError as e:
            raise M.BenchError(f"pyctrl bench coupling: --models: {str(e).splitlines()[0]}") from None
    check_output_folder(cfg.output, "pyctrl bench coupling: --output")


def _log(cfg, text):
    if not cfg.quiet:
        print(text, file=sys.stderr, flush=True)


def _weather(cfg: Config) -> str:
    if cfg.weather is not None:
        return str(Path(cfg.weather).resolve())
    from .. import weather

    path = cfg.output / "weather_synthetic.mos"
    weather.write_mos(path, weather.synthetic(), city="synthetic-Uccle")
    return str(path.resolve())


def _states(model: str) -> int:
    import pyctrl

    return sum(1 for v in pyctrl.describe(model)["variables"] if v["causality"] == "state")


def _export_fmus(cfg: Config, folder: Path) -> Dict[str, tuple]:
    import fmpy

    from ..fmu import export_fmu

    fmus = {}
    folder.mkdir(parents=True, exist_ok=True)
    for model in cfg.models:
        path = folder / f"{model}.fmu"
        _log(cfg, f"exporting {model} as {path} ...")
        export_fmu(model, path, stop_time=cfg.days * 86400.0, step_size=FIGURE1_STEP, tolerance=cfg.rtol)
        unzipped = folder / model
        fmus[model] = (path, Path(fmpy.extract(str(path), unzipdir=str(unzipped))))
    return fmus


def _write_trajectory(path: Path, traj: M.Trajectory) -> None:
    from .._atomic import replacing

    with replacing(path, "w", encoding="ascii", newline="") as f:
        w = csv.writer(f)
        n = traj.T.shape[1]
        w.writerow(["time"] + [f"T{z}" for z in range(1, n + 1)] + [f"y{z}" for z in range(1, n + 1)])
        for k in range(len(traj.time)):
            w.writerow([repr(float(traj.time[k]))] + [repr(float(v)) for v in traj.T[k]]
                       + [repr(float(v)) for v in traj.y[k]])


def read_trajectory(path) -> M.Trajectory:
    """A ``trajectories/*.csv`` file written by :func:`run` as a :class:`~pyctrl.bench.methods.Trajectory`."""
    import numpy as np

    data = np.genfromtxt(path, delimiter=",", names=True)
    n = (len(data.dtype.names) - 1) // 2
    return M.Trajectory(np.atleast_1d(data["time"]),
                        np.column_stack([np.atleast_1d(data[f"T{z}"]) for z in range(1, n + 1)]),
                        np.column_stack([np.atleast_1d(data[f"y{z}"]) for z in range(1, n + 1)]))


def _build_omc(cfg: Config, weather: str):
    """Compile every (model, omc method) once; returns ({(model, method): Executable}, [skip messages])."""
    from . import omc

    exes, skipped = {}, []
    for model in cfg.models:
        for name in cfg.methods:
            if name not in M.OMC_METHODS:
                continue
            try:
                exes[(model, name)] = omc.compile_model(model, name, cfg.output / "omc" / f"{model}_{name}",
                                                        weather, cfg.rtol, log=lambda t: _log(cfg, t))
            except omc.Unavailable as e:
                msg = f"{name} on {model} skipped: {e}"
                skipped.append({"model": model, "method": name, "reason": str(e)})
                print(f"pyctrl bench coupling: {msg}", file=sys.stderr, flush=True)
    return exes, skipped


def run(cfg: Config) -> dict:
    """Run the benchmark and write every output file; returns the JSON report as a dict."""
    check_config(cfg)
    cfg.output.mkdir(parents=True, exist_ok=True)
    runs_dir = cfg.output / "runs"
    traj_dir = cfg.output / "trajectories"
    runs_dir.mkdir(exist_ok=True)
    traj_dir.mkdir(exist_ok=True)
    weather = _weather(cfg)
    horizon = cfg.days * 86400.0
    fmus = _export_fmus(cfg, cfg.output / "fmu") if "fmu" in cfg.methods else {}
    states = {m: _states(m) for m in cfg.models}
    exes, skipped = _build_omc(cfg, weather)

    times: Dict[tuple, List[M.Run]] = {}
    last: Dict[tuple, M.Run] = {}
    started = time.perf_counter()
    order = list(cfg.methods)
    for rep in range(cfg.repeat):
        # Rotate so that no method always runs first (cold caches) or last.
        rot = order[rep % len(order):] + order[:rep % len(order)]
        for model in cfg.models:
            for step in cfg.steps:
                fmu, fmu_dir = fmus.get(model, (None, None))
                case = M.Case(model, float(step), horizon, weather, runs_dir, rtol=cfg.rtol,
                              max_calls=cfg.max_calls, fmu=fmu, fmu_dir=fmu_dir,
                              omc={n: e for (m, n), e in exes.items() if m == model})
                for name in rot:
                    if name in M.OMC_METHODS and name not in case.omc:
                        continue
                    keep = rep == cfg.repeat - 1
                    r = M.METHODS[name].run(case, keep=keep)
                    times.setdefault((model, name, float(step)), []).append(r)
                    if keep:
                        last[(model, name, float(step))] = r
                    _log(cfg, f"[{rep + 1}/{cfg.repeat}] {model:9s} {name:17s} step {step:6g} s: "
                              f"{r.wall_s:9.3f} s" + (f" (extrapolated from {r.measured_wall_s:.3f} s over "
                                                      f"{r.measured_horizon_s:g} s)" if r.extrapolated else "")
                              + (f" (omc: init {r.phases['init_s']:.3f} s, simulation + event-handling "
                                 f"{r.phases['loop_s']:.3f} s)" if r.phases else ""))

    rows = []
    for (model, name, step), rs in times.items():
        rows.append({
            "model": model, "method": name, "step_s": step,
            "wall_s": statistics.median(r.wall_s for r in rs), "runs": len(rs), "states": states[model],
            "extrapolated": any(r.extrapolated for r in rs),
            "measured_horizon_s": min(r.measured_horizon_s for r in rs), "calls": rs[0].calls,
            **{k: (statistics.median(r.phases[k] for r in rs) if rs[0].phases else None)
               for k in ("init_s", "loop_s", "event_s", "run_s", "cpu_s")},
        })
    rows.sort(key=lambda r: (cfg.models.index(r["model"]), r["step_s"], cfg.methods.index(r["method"])))
    from .._atomic import replacing, write_json

    with replacing(cfg.output / "coupling.csv", "w", encoding="ascii", newline="") as f:
        w = csv.DictWriter(f, fieldnames=CSV_COLUMNS)
        w.writeheader()
        for r in rows:
            w.writerow({**r, "wall_s": f"{r['wall_s']:.6g}", "extrapolated": str(r["extrapolated"]).lower(),
                        **{k: ("" if r[k] is None else f"{r[k]:.6g}")
                           for k in ("init_s", "loop_s", "event_s", "run_s", "cpu_s")}})

    # Agreement with the native run, from the last repetition's trajectories.
    agreement = []
    trajs = {}
    for key, r in last.items():
        traj = M.trajectory(r)
        if traj is not None:
            trajs[key] = traj
            model, name, step = key
            _write_trajectory(traj_dir / f"{model}_{name}_{step:g}.csv", traj)
    for (model, name, step), traj in trajs.items():
        ref_name = M.reference_of(name)
        ref = trajs.get((model, ref_name, step))
        if ref is not None and name != ref_name:
            agreement.append({"model": model, "method": name, "reference": ref_name, "step_s": step,
                              **M.compare(ref, traj)})

    report = {
        "config": {"days": cfg.days, "steps": list(cfg.steps), "models": list(cfg.models),
                   "methods": list(cfg.methods), "repeat": cfg.repeat, "weather": weather,
                   "max_calls": cfg.max_calls, "rtol": cfg.rtol},
        "machine": {"platform": platform.platform(), "python": sys.version.split()[0],
                    "cpus": os.cpu_count(), "loadavg_at_end": list(os.getloadavg())},
        "total_wall_s": time.perf_counter() - started,
        "results": rows,
        "runs": [{"model": m, "method": n, "step_s": s, "wall_s": [r.wall_s for r in rs],
                  "measured_wall_s": [r.measured_wall_s for r in rs],
                  "measured_horizon_s": rs[0].measured_horizon_s, "full_horizon_s": rs[0].full_horizon_s,
                  "calls": rs[0].calls, "extrapolated": rs[0].extrapolated,
                  "omc_stats": [r.stats for r in rs] if rs[0].stats else None}
                 for (m, n, s), rs in times.items()],
        "skipped": skipped,
        "agreement_with_native": agreement,
        "labels": {n: M.METHODS[n].label for n in cfg.methods},
    }
    write_json(cfg.output / "coupling.json", report)

    from . import plots

    plots.coupling_plots(report, cfg.output)
    if any(m in FIGURE1_MODELS for m in cfg.models):
        plots.figure1(_figure1_data(cfg, last, weather), cfg.output / "figure1.png", cfg.days)
    return report


def _figure1_data(cfg: Config, last: Dict[tuple, M.Run], weather: str) -> Dict[str, dict]:
    """Per model, time, zone temperatures and total heat input at 900 s (pyctrl's run, else a native one)."""
    out = {}
    for model in cfg.models:
        if model not in FIGURE1_MODELS:
            continue
        path = None
        for name in ("pyctrl", "native", "spawn"):
            r = last.get((model, name, FIGURE1_STEP))
            if r is not None and r.result_file is not None and not r.extrapolated:
                path = r.result_file
                break
        if path is None:
            # Not among the timed runs: one untimed native run for the figure.
            case = M.Case(model, FIGURE1_STEP, cfg.days * 86400.0, weather, cfg.output / "runs", rtol=cfg.rtol)
            path = M.run_native(case).result_file
        names = ["time", "T_out"] + [f"T{z}" for z in M.ZONES] + [f"Q{z}" for z in M.ZONES]
        out[model] = M.read_mat(path, names)
    return out
