# SPDX-License-Identifier: BSD-3-Clause
"""One neighbourhood run: scenario, simulation, metrics and time series in one folder.

``run_case(target, settings, period, DIR, seed=...)`` (used by ``pyctrl neighborhood run`` and
by the sweep) makes or reuses the scenario, runs ``pyctrl.simulate("neighborhood", ...)`` with
``params={"scenario": SCENARIO_DIR}`` from the start of the warm-up to the period's stop, and
writes

DIR/metrics.json     :func:`pyctrl.neighborhood.metrics.compute` over the evaluation window
                     only (plus "strategy", "period", "warmup_days")
DIR/timeseries.npz   every column of the result ("names" and "data") over the window, compressed
                     (a run of more than LONG_RUN_DAYS keeps metrics.LONG_RUN_COLUMNS only)
DIR/run.json         the exact target, settings, seed, period, warm-up, sample period, scenario
                     folder and the harness' counters, enough to repeat the run, plus the run's
                     identity and its key (below); written last, so it marks a finished run.
                     "start_time" is where the simulation started (the warm-up's start),
                     "window_start_time" where the evaluation window starts.

**Warm-up.**  Every run first simulates ``warmup_days`` whole days (default
:data:`DEFAULT_WARMUP_DAYS`) under the same controller, so that the window starts from a state
the strategy itself produced instead of the plant's artificial initial one (every tank at
55 degC, zones at 20 degC); the metrics and the time series cover only the window.  The
scenario therefore spans warm-up + window (:func:`scenario_period`).  0 is allowed (and
recorded); a warm-up cannot start before 1 January of the typical year.

Every file is written atomically (:mod:`pyctrl._atomic`): a run killed at any instant leaves
either the previous file or the complete new one.

A run's *identity* (:func:`run_identity`) is everything that determines its result: the
controller target, its settings, the seed, the weather file by the SHA-256 of its content,
the period's start and stop, the warm-up length, the sample period and tolerance, the
scenario format and the pyctrl version.  Its *key* (:func:`run_key`) is a short hash of it.  :func:`check_run` says
whether a folder holds a finished run of a given key whose every file passes a check; the
sweep redoes any run that does not, and says why.

Strategies are short names: :data:`NATIVE` maps those with a C implementation in pyctrl-sim
(the reference runs as native:dhw_reference unless ``native=False``); every other name is a
pyctrl target (pyctrl.targets.BUILTINS, entry points, or "module:Class").  A controller whose
constructor takes a ``scenario`` setting gets the scenario folder (its perfect predictions)
unless the settings give one.  The plant calls every controller each 60 s.
"""
import datetime as _dt
import hashlib
import inspect
import json
import os
import re
import time
from pathlib import Path

import numpy as np

from .. import _atomic
from ..errors import SettingsError
from . import metrics as _metrics
from .periods import CALENDAR_YEAR, DAY_S, YEAR_DAYS, parse_period

#: Runs whose scenario spans more days keep only metrics.LONG_RUN_COLUMNS of the result (in
#: memory and in timeseries.npz), so that a year fits in memory; shorter ones keep every column.
LONG_RUN_DAYS = 31
from .. import _profiles
from .scenario import (DEFAULT_PV_FACTOR, FORMAT, PV_FACTOR_MAX, check_folder, content_id, made_by_change,
                       pv_factor_ok, read_scenario, write_scenario)
from .sweep import METRIC_KEYS

MODEL = "neighborhood"
SAMPLE_PERIOD_S = 60.0
#: Strategies with a C implementation in pyctrl-sim, used unless native=False.
NATIVE = {"reference": "native:dhw_reference"}
#: Metrics the loss-benefit space is computed from: a finished run has them as finite numbers.
NUMERIC_METRICS = ("consumption_kwh", "pv_curtailed_kwh", "ohmic_loss_kwh", "max_voltage_v")
#: Fields a finished run's run.json has.
RUN_FIELDS = ("key", "identity", "strategy", "target", "settings", "period", "seed", "scenario",
              "start_time", "stop_time")
OUTPUTS = ("timeseries.npz", "metrics.json", "run.json")
#: Days simulated under the same controller before the evaluation window.
DEFAULT_WARMUP_DAYS = 4
#: Longest warm-up accepted (days).
MAX_WARMUP_DAYS = 60


def weather_id(weather):
    """"synthetic", or "sha256:<hex>" of the weather file's content (what the run depends on,
    unlike its path).  A missing file is a :class:`SettingsError`."""
    if weather in (None, "synthetic"):
        return "synthetic"
    try:
        return _profiles.digest(weather)  # memoised on the file's inode, size and times
    except IsADirectoryError:
        raise SettingsError(f"--weather {weather}: is a folder, not an EPW or .mos file") from None
    except OSError as e:
        raise SettingsError(f"--weather {weather}: cannot read it ({e.strerror or e})") from None


def controller_target(strategy, native=True):
    """The pyctrl target a strategy name runs."""
    if native and strategy in NATIVE:
        return NATIVE[strategy]
    return strategy


def check_warmup(warmup_days, period=None):
    """``warmup_days`` as an int in 0..:data:`MAX_WARMUP_DAYS` that fits before ``period``'s
    start (when given); a :class:`SettingsError` naming the value otherwise."""
    if isinstance(warmup_days, bool):
        warmup_days = None
    try:
        w = float(warmup_days)
    except (TypeError, ValueError):
        raise SettingsError(f"--warmup-days {warmup_days!r} is not a number of days") from None
    if not (np.isfinite(w) and w == int(w) and 0 <= w <= MAX_WARMUP_DAYS):
        raise SettingsError(f"--warmup-days {warmup_days!r}: give a whole number of days from 0 to "
                            f"{MAX_WARMUP_DAYS} (default {DEFAULT_WARMUP_DAYS})")
    w = int(w)
    if period is not None:
        p = parse_period(period)
        room = int(p.start // DAY_S)
        if w > room:
            raise SettingsError(f"--warmup-days {w}: period {period!r} starts {room} day(s) after 1 January, "
                                "and a warm-up cannot start before it; give --warmup-days "
                                f"{room} or less, or a later period")
    return w


def _date(seconds):
    return _dt.date(CALENDAR_YEAR, 1, 1) + _dt.timedelta(days=int(seconds // DAY_S))


def scenario_period(period, warmup_days=DEFAULT_WARMUP_DAYS):
    """The period the scenario of a run must span: ``period`` itself without warm-up, else
    "START:END" from ``warmup_days`` before its start to its stop."""
    w = check_warmup(warmup_days, period)
    if w == 0:
        return period
    p = parse_period(period)
    if p.start % DAY_S or p.stop % DAY_S:
        raise SettingsError(f"period {period!r} does not start and end at midnight")
    end = _dt.date(CALENDAR_YEAR + 1, 1, 1) if p.stop >= YEAR_DAYS * DAY_S else _date(p.stop)
    return f"{_date(p.start - w * DAY_S).isoformat()}:{end.isoformat()}"


def run_identity(target, settings, period, seed=0, weather=None, native=True, rtol=1e-6,
                 sample_period=SAMPLE_PERIOD_S, warmup_days=DEFAULT_WARMUP_DAYS, pv_factor=DEFAULT_PV_FACTOR,
                 integrator="auto"):
    """Everything that determines a run's result, as a JSON-serialisable dict: the case, and the
    plant as built here (the C library's and the profile generators' SHA-256, the parameters:
    :func:`.sizing.plant_identity`), so that a rebuilt plant never reuses an older result."""
    from .. import __version__
    from .sizing import plant_identity

    p = parse_period(period)
    plant = plant_identity()
    return {"target": controller_target(target, native), "settings": dict(settings or {}),
            "seed": int(seed), "weather": weather_id(weather), "start": p.start, "stop": p.stop,
            "warmup_days": check_warmup(warmup_days, period), "pv_factor": check_pv_factor(pv_factor),
            "sample_period": float(sample_period), "rtol": float(rtol), "integrator": check_integrator(integrator),
            "model": MODEL, "scenario_format": FORMAT, "pyctrl_version": __version__,
            "plant_library_sha256": plant["library_sha256"], "generators_sha256": plant["generators_sha256"]}


def check_integrator(integrator):
    """``integrator`` if pyctrl-sim has one by that name (:data:`pyctrl.simulate.INTEGRATORS`)."""
    from ..simulate import INTEGRATORS

    if integrator not in INTEGRATORS:
        raise SettingsError(f"integrator must be one of {', '.join(INTEGRATORS)}, got {integrator!r}")
    return integrator


def check_pv_factor(pv_factor):
    """``pv_factor`` as a float in (0, 10] (the PV sizing factor; 1.0 is the paper's rule)."""
    try:
        f = float(pv_factor)
    except (TypeError, ValueError):
        raise SettingsError(f"--pv-factor {pv_factor!r} is not a number") from None
    if not pv_factor_ok(f):
        raise SettingsError(f"--pv-factor must be in (0, {PV_FACTOR_MAX:g}], got {pv_factor!r} "
                            "(1.0: PV covers the yearly use)")
    return f


def run_key(identity):
    """A 12-hex-digit hash of an identity (stable: canonical JSON)."""
    try:
        text = json.dumps(identity, sort_keys=True, separators=(",", ":"), allow_nan=False)
    except (TypeError, ValueError) as e:
        raise SettingsError(f"settings cannot be written as JSON: {e}") from None
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:12]


def _read_json_object(path):
    try:
        value = json.loads(Path(path).read_text(encoding="utf-8"))
    except FileNotFoundError:
        return None, f"{Path(path).name} is missing"
    except (OSError, UnicodeDecodeError, ValueError) as e:
        return None, f"{Path(path).name} is unreadable ({type(e).__name__})"
    if not isinstance(value, dict):
        return None, f"{Path(path).name} is not a JSON object"
    return value, ""


def _finite_number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v)


def check_metrics(metrics):
    """"" when ``metrics`` (a dict) has every key a sweep reads, else what is wrong."""
    missing = [k for k in METRIC_KEYS if k not in metrics]
    if missing:
        return f"metrics.json lacks {', '.join(missing)}"
    bad = [k for k in NUMERIC_METRICS if not _finite_number(metrics[k])]
    if bad:
        return f"metrics.json has no number for {', '.join(bad)}"
    return ""


def check_timeseries(path):
    """"" when ``path`` is a readable timeseries.npz with consistent arrays, else what is wrong."""
    try:
        with np.load(path, allow_pickle=False) as z:
            if "names" not in z.files or "data" not in z.files:
                return "timeseries.npz lacks the arrays 'names' and 'data'"
            names, data = z["names"], z["data"]  # reading them checks every CRC
    except FileNotFoundError:
        return "timeseries.npz is missing"
    except Exception as e:  # zipfile, OSError, ValueError, EOFError...: all mean a broken file
        return f"timeseries.npz is unreadable ({type(e).__name__})"
    if data.ndim != 2 or data.shape[1] != len(names) or len(names) == 0 or data.shape[0] == 0:
        return f"timeseries.npz holds data of shape {data.shape} for {len(names)} names"
    if str(names[0]) != "time":
        return "timeseries.npz does not start with a time column"
    return ""


def check_run(directory, key=None):
    """Whether ``directory`` holds a finished run (of ``key``, if given): ("", record, metrics)
    when it does, else (reason, None, None) with a short reason such as "metrics.json is missing".
    """
    d = Path(directory)
    if not d.is_dir():
        return "not run yet", None, None
    record, why = _read_json_object(d / "run.json")
    if record is None:
        return why, None, None
    missing = [f for f in RUN_FIELDS if f not in record]
    if missing:
        return f"run.json lacks {', '.join(missing)}", None, None
    if key is not None and record["key"] != key:
        return f"run.json is of another run (key {record['key']}, expected {key})", None, None
    metrics, why = _read_json_object(d / "metrics.json")
    if metrics is None:
        return why, None, None
    why = check_metrics(metrics) or check_timeseries(d / "timeseries.npz")
    if why:
        return why, None, None
    return "", record, metrics


# --------------------------------------------------------------------------- scenarios

def _want_weather(weather):
    return "synthetic" if weather in (None, "synthetic") else str(Path(weather).resolve())


def _scenario_mismatch(meta, period, seed, weather, pv_factor=DEFAULT_PV_FACTOR):
    """What differs between a scenario's meta and the asked (period, seed, weather, PV factor), or ""."""
    p = parse_period(period)
    have, want = [], []
    factor = (meta.get("pv_sizing") or {}).get("factor", DEFAULT_PV_FACTOR)
    if factor != float(pv_factor):
        have.append(f"PV factor {factor!r}")
        want.append(f"PV factor {float(pv_factor)!r}")
    if meta.get("format") != FORMAT:
        have.append(f"format {meta.get('format')!r}")
        want.append(f"format {FORMAT}")
    if meta.get("seed") != int(seed):
        have.append(f"seed {meta.get('seed')!r}")
        want.append(f"seed {int(seed)}")
    if (meta.get("start"), meta.get("stop")) != (p.start, p.stop):
        have.append(f"period {meta.get('period')!r}")
        want.append(f"period {period!r}")
    if meta.get("weather") != _want_weather(weather):
        have.append(f"weather {meta.get('weather')!r}")
        want.append(f"weather {_want_weather(weather)!r}")
    if not have:
        return ""
    return f"it holds {', '.join(have)}; this run asks for {', '.join(want)}"


def _slug(period, seed, weather, pv_factor=DEFAULT_PV_FACTOR):
    wid = weather_id(weather)
    stem = "synthetic" if wid == "synthetic" else f"{Path(weather).stem}_{wid[7:15]}"
    pv = "" if float(pv_factor) == DEFAULT_PV_FACTOR else f"_pv{float(pv_factor):g}"
    return re.sub(r"[^A-Za-z0-9_.-]+", "_", f"{period}_seed{int(seed)}_{stem}{pv}")


def _read_meta(folder):
    meta, why = _read_json_object(folder / "scenario.json")
    if meta is not None and not any((folder / f).is_file() for f in (_profiles.BIN, _profiles.CSV)):
        return None, f"it has neither {_profiles.BIN} nor {_profiles.CSV}"
    return meta, why


def ensure_scenario(period, seed, directory, weather=None, pv_factor=DEFAULT_PV_FACTOR):
    """The scenario folder for (period, seed, weather), made if needed; returns it as a Path.

    When ``directory`` holds a scenario.json it is a scenario folder (e.g. written by
    ``pyctrl neighborhood scenario``): it is used if it is that scenario, and a
    :class:`SettingsError` says what differs otherwise.  Else it is a folder of scenarios and
    the scenario lives in ``directory/<period>_seed<seed>_<weather>`` (reused when it matches,
    rewritten when not), so scenarios of several periods and seeds can share one parent.  A
    weather file's folder name carries a hash of its content: an edited file makes a new one.
    """
    d = Path(directory)
    if (d / "scenario.json").exists():
        # A folder the user named: never rewritten here, so anything wrong with it is an error.
        meta, why = _read_meta(d)
        if meta is None:
            raise SettingsError(f"scenario folder {d}: {why}; make it again with "
                                "`pyctrl neighborhood scenario` or give another folder")
        diff = _scenario_mismatch(meta, period, seed, weather, pv_factor)
        if diff:
            raise SettingsError(f"scenario folder {d} is not the scenario of this run: {diff}; "
                                "give matching --period/--seed/--weather/--pv-factor (a run's scenario "
                                "spans its warm-up too), or another folder")
        why = made_by_change(meta) or check_folder(d, meta)
        if why:
            raise SettingsError(f"scenario folder {d}: {why}; make it again with `pyctrl neighborhood scenario` "
                                "(same --period/--seed/--weather) or give another folder")
        return d
    # A folder of scenarios: each one is a cache of what this code generates, so one that was
    # made by other generators, edited or damaged is made again rather than read.
    target = d / _slug(period, seed, weather, pv_factor)
    meta, _ = _read_meta(target)
    if meta is not None and not (_scenario_mismatch(meta, period, seed, weather, pv_factor)
                                 or made_by_change(meta) or check_folder(target, meta)):
        return target
    write_scenario(target, period, seed, weather, pv_factor=pv_factor)
    return target


def scenario_change(record, scen_dir):
    """"" when the run recorded in ``record`` (run.json) read the scenario now in ``scen_dir``,
    else why not: a run is only as current as the profiles it read."""
    meta, why = _read_json_object(Path(scen_dir) / "scenario.json")
    if meta is None:
        return f"its scenario {scen_dir}: {why}"
    had, now = record.get("scenario_sha256"), content_id(meta)
    if had is None:
        return "run.json does not record the scenario it read (written by an older pyctrl)"
    if had != now:
        return f"it read scenario profiles {str(had)[:15]}..., {scen_dir} now holds {str(now)[:15]}..."
    return ""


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


# --------------------------------------------------------------------------- the MPC's model

def identifies(target):
    """Whether ``target`` is the central MPC (MarketMPC or a subclass), whose aggregated model
    is identified on the plant before its run (:func:`identification_for`)."""
    from ..targets import resolve

    try:
        obj = resolve(controller_target(target))
    except Exception:
        return False
    # By name along the MRO: importing market_mpc (OSQP, SciPy) takes seconds on a loaded
    # machine, which every other run would pay before its first exchange (and a sweep's
    # --run-timeout counts it).
    return isinstance(obj, type) and any(
        c.__name__ == "MarketMPC" and c.__module__ == "pyctrl.controllers.market_mpc" for c in obj.__mro__)


def identification_for(period, seed, scen_dir, weather):
    """(record for run.json, MarketMPC settings): the model fitted by LM on a reference run
    before ``period`` (:func:`pyctrl.neighborhood.identification.identify_plant`), cached in
    ``scen_dir/identification``.  When the fit fails, the MPC falls back to its computed
    defaults: a warning says so and the record's "source" is "default"."""
    import warnings

    from ..errors import PyctrlError
    from .identification import identify_plant

    try:
        fit = identify_plant(period, seed, weather, cache_dir=Path(scen_dir) / "identification")
    except PyctrlError as e:
        warnings.warn(f"MPC identification failed ({e}); the run uses the model's computed defaults")
        return {"source": "default", "error": str(e)}, {}
    return dict(fit.record(), source="identified"), fit.settings()


# --------------------------------------------------------------------------- one run

def run_case(target, settings, period, directory, seed=0, scenario_dir=None, weather=None,
             native=True, rtol=1e-6, sample_period=SAMPLE_PERIOD_S, identity=None,
             warmup_days=DEFAULT_WARMUP_DAYS, pv_factor=DEFAULT_PV_FACTOR, integrator="auto"):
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
    identity : dict, optional
        The run's :func:`run_identity` when the caller has it already.
    warmup_days : int
        Whole days simulated under the same controller before ``period``; the metrics cover
        ``period`` only.  The scenario spans both (:func:`scenario_period`).
    pv_factor : float
        The scenario's PV sizing factor (1.0: PV covers the yearly use, the paper's rule).
    integrator : str
        pyctrl-sim's integrator: "auto" (each dwelling on its own), "cvode" (CVODE over the
        whole plant, the integrator before 2026-12) or "blocks"; part of the run's identity.
    """
    from ..simulate import simulate
    from ..weather import resolve as _resolve_weather

    weather = _resolve_weather(weather)  # 'uccle' is the shipped file
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    warmup_days = check_warmup(warmup_days, period)
    if identity is None:
        identity = run_identity(target, settings, period, seed, weather, native, rtol, sample_period,
                                warmup_days, pv_factor, integrator)
    key = run_key(identity)
    window = parse_period(period)
    scen_dir = ensure_scenario(scenario_period(period, warmup_days), seed, scenario_dir or out / "scenario",
                               weather, pv_factor)
    # Only scenario.json here: the profiles (the largest input of a long run) are read only
    # when the result lacks a plant total that the metrics would estimate from them.
    meta, why = _read_json_object(scen_dir / "scenario.json")
    if meta is None:
        raise SettingsError(f"scenario folder {scen_dir}: {why}")
    resolved = controller_target(target, native)
    settings = dict(settings or {})
    if not resolved.startswith("native:") and "scenario" not in settings and _wants_scenario(resolved):
        # Derived from the scenario, which the identity already fixes: not part of the key.
        settings["scenario"] = str(scen_dir.resolve())
    mpc_report = fit_record = None
    if identifies(resolved):  # derived from period, seed and weather: not part of the key either
        fit_record, fitted = identification_for(period, seed, scen_dir, weather)
        mpc_report = out / "mpc_diagnostics.json"
        settings = {**fitted, "report": str(mpc_report), "report_from": parse_period(period).start, **settings}
    record = {"key": key, "identity": identity, "strategy": target, "target": resolved,
              "settings": settings, "period": period, "seed": int(seed),
              "scenario": str(scen_dir.resolve()), "scenario_sha256": content_id(meta), "start_time": meta["start"],
              "window_start_time": window.start, "stop_time": meta["stop"], "warmup_days": warmup_days,
              "sample_period": float(sample_period), "rtol": rtol, "integrator": integrator, "model": MODEL}
    # A long run keeps the plant's sums and totals only (the metrics are the same, see
    # metrics.LONG_RUN_COLUMNS): every column of every 60 s row is 11 MB per simulated day.
    long_run = meta["stop"] - meta["start"] > LONG_RUN_DAYS * DAY_S
    record["columns"] = "long-run" if long_run else "all"
    t0 = time.perf_counter()
    result = simulate(MODEL, resolved, settings or None, period=sample_period, stop_time=meta["stop"],
                      start_time=meta["start"], rtol=rtol, integrator=integrator,
                      params={"scenario": str(scen_dir.resolve())},
                      columns=_metrics.LONG_RUN_COLUMNS if long_run else None)
    wall = time.perf_counter() - t0
    names = list(result.names)
    scenario = None if all(k in result for k in _metrics.SCENARIO_FREE) else read_scenario(scen_dir)
    m = _metrics.compute(result, scenario, wall_s=wall, window_start=window.start,
                         n_dwellings=int(meta["n_dwellings"]))
    m.update({"strategy": target, "period": period, "seed": int(seed), "warmup_days": warmup_days})
    if mpc_report is not None:  # the MPC's diagnostics over the window, and its model's fit
        m["mpc"], _ = _read_json_object(mpc_report)
        record["identification"] = fit_record
    record["stats"] = result.stats
    del scenario
    # Only the window is kept: what the metrics cover, and a warm-up's days less on disk.
    rows = _metrics.window_rows(result["time"], window.start)
    data = result.data[rows]
    del result  # the full table is the largest object of a run: free it before compressing
    # run.json last: it is what marks the folder as a finished run of this key.
    _atomic.save_npz(out / "timeseries.npz", names=np.array(names), data=data)
    _atomic.write_json(out / "metrics.json", m)
    _atomic.write_json(out / "run.json", record)
    try:
        os.unlink(out / "error.json")  # a failure of an earlier attempt no longer holds
    except FileNotFoundError:
        pass
    return m


def load_timeseries(directory):
    """Read DIR/timeseries.npz back as a pyctrl Result; a missing or broken file is a ValueError
    naming it."""
    from ..simulate import Result

    path = Path(directory) / "timeseries.npz"
    why = check_timeseries(path)
    if why:
        raise ValueError(f"{directory}: {why}; run it again with `pyctrl neighborhood run`")
    with np.load(path, allow_pickle=False) as z:
        return Result([str(x) for x in z["names"]], z["data"])
