# SPDX-License-Identifier: BSD-3-Clause
"""One neighbourhood run: scenario, simulation, metrics and time series in one folder.

``run_case(target, settings, period, DIR, seed=...)`` (used by ``pyctrl neighborhood run`` and
by the sweep) makes or reuses the scenario, runs ``pyctrl.simulate("neighborhood", ...)`` with
``params={"scenario": SCENARIO_DIR}`` from the scenario's start to its stop, and writes

DIR/metrics.json     :func:`pyctrl.neighborhood.metrics.compute` (plus "strategy", "period")
DIR/timeseries.npz   every column of the result ("names" and "data"), compressed
DIR/run.json         the exact target, settings, seed, period, sample period, scenario folder
                     and the harness' counters, enough to repeat the run

Strategies are short names: :data:`NATIVE` maps those with a C implementation in pyctrl-sim
(the reference runs as native:dhw_reference unless ``native=False``); every other name is a
pyctrl target (pyctrl.targets.BUILTINS, entry points, or "module:Class").  A controller whose
constructor takes a ``scenario`` setting gets the scenario folder (its perfect predictions)
unless the settings give one.  The plant calls every controller each 60 s.
"""
import inspect
import json
import time
from pathlib import Path

import numpy as np

from . import metrics as _metrics
from .scenario import FORMAT, read_scenario, write_scenario

MODEL = "neighborhood"
SAMPLE_PERIOD_S = 60.0
#: Strategies with a C implementation in pyctrl-sim, used unless native=False.
NATIVE = {"reference": "native:dhw_reference"}


def _same_scenario(meta, period, seed, weather):
    want = "synthetic" if weather in (None, "synthetic") else str(Path(weather).resolve())
    return (meta.get("format") == FORMAT and meta.get("period") == period
            and meta.get("seed") == int(seed) and meta.get("weather") == want)


def _slug(period, seed, weather):
    import re

    stem = "synthetic" if weather in (None, "synthetic") else Path(weather).stem
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", f"{period}_seed{int(seed)}_{stem}")


def ensure_scenario(period, seed, directory, weather=None):
    """The scenario folder for (period, seed, weather), made if needed; returns it as a Path.

    ``directory`` is used as is when it already holds exactly that scenario (e.g. one written
    by ``pyctrl neighborhood scenario``); otherwise it is a folder of scenarios and the
    scenario lives in ``directory/<period>_seed<seed>_<weather>`` (reused when present), so
    scenarios of several periods can share one parent.
    """
    d = Path(directory)
    for candidate in (d, d / _slug(period, seed, weather)):
        meta_path = candidate / "scenario.json"
        if meta_path.is_file() and (candidate / "profiles.csv").is_file():
            try:
                meta = json.loads(meta_path.read_text(encoding="utf-8"))
            except json.JSONDecodeError:
                continue
            if _same_scenario(meta, period, seed, weather):
                return candidate
    target = d / _slug(period, seed, weather)
    write_scenario(target, period, seed, weather)
    return target


def _wants_scenario(target):
    from ..targets import resolve

    try:
        obj = resolve(target)
    except Exception:
        return False
    if "scenario" in tuple(getattr(obj, "SETTINGS", ())):
        return True
    try:
        return "scenario" in inspect.signature(obj).parameters
    except (TypeError, ValueError):
        return False


def controller_target(strategy, native=True):
    """The pyctrl target a strategy name runs."""
    if native and strategy in NATIVE:
        return NATIVE[strategy]
    return strategy


def run_case(target, settings, period, directory, seed=0, scenario_dir=None, weather=None,
             native=True, rtol=1e-6, sample_period=SAMPLE_PERIOD_S):
    """Run ``target`` on the neighbourhood for ``period`` and write DIR; returns the metrics dict.

    Parameters
    ----------
    target : str
        A strategy name ("reference", ...) or a pyctrl target.
    settings : dict or None
        Controller settings (JSON-serialisable).
    period : str
        "winter", "summer" or "START:END".
    directory : path
        Output folder (created).
    seed : int
        Scenario seed.
    scenario_dir : path, optional
        Where the scenario is made or reused; default DIR/scenario.
    weather : path, optional
        EPW or .mos file; None for the synthetic year.
    native : bool
        Use the C implementation of strategies listed in :data:`NATIVE`.
    """
    from ..simulate import simulate

    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    scen_dir = ensure_scenario(period, seed, scenario_dir or out / "scenario", weather)
    scenario = read_scenario(scen_dir)
    meta = scenario.meta
    resolved = controller_target(target, native)
    settings = dict(settings or {})
    if not resolved.startswith("native:") and "scenario" not in settings and _wants_scenario(resolved):
        settings["scenario"] = str(scen_dir.resolve())
    record = {"strategy": target, "target": resolved, "settings": settings, "period": period,
              "seed": int(seed), "scenario": str(scen_dir.resolve()), "start_time": meta["start"],
              "stop_time": meta["stop"], "sample_period": float(sample_period), "rtol": rtol,
              "model": MODEL}
    t0 = time.perf_counter()
    result = simulate(MODEL, resolved, settings or None, period=sample_period, stop_time=meta["stop"],
                      start_time=meta["start"], rtol=rtol, params={"scenario": str(scen_dir.resolve())})
    wall = time.perf_counter() - t0
    m = _metrics.compute(result, scenario, wall_s=wall)
    m.update({"strategy": target, "period": period, "seed": int(seed)})
    record["stats"] = result.stats
    np.savez_compressed(out / "timeseries.npz", names=np.array(result.names), data=result.data)
    (out / "metrics.json").write_text(json.dumps(m, indent=2) + "\n", encoding="utf-8")
    (out / "run.json").write_text(json.dumps(record, indent=2) + "\n", encoding="utf-8")
    return m


def load_timeseries(directory):
    """Read DIR/timeseries.npz back as a pyctrl Result."""
    from ..simulate import Result

    with np.load(Path(directory) / "timeseries.npz") as z:
        return Result([str(x) for x in z["names"]], z["data"])
