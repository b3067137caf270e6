# SPDX-License-Identifier: BSD-3-Clause
"""The case study's sweep: every control strategy in both periods, and where each lands
in the loss-benefit space.

A sweep is a list of :class:`Case` (a strategy with its settings) times a list of periods.
Each run writes its own folder ``OUT/<period>/<label>-<key>/`` (metrics.json,
timeseries.npz, run.json; ``OUT/<period>/<label>`` is a symbolic link to the one the last
sweep reported), where ``key`` hashes everything that determines the result
(:func:`pyctrl.neighborhood.run.run_identity`: target, settings, seed, weather content,
period, scenario format, pyctrl version).  A run is reused only when its folder holds that
key and every file passes :func:`pyctrl.neighborhood.run.check_run`; any other run is
(re)done, and its row's ``note`` says why.  So a sweep is resumable, and changing the seed,
the weather or a setting never reuses a result that it does not describe.

Isolation: every run is a process of its own (``python -c`` running :func:`_worker_main`,
in its own session), so that a segfault, ``os._exit``, an out-of-memory kill or a kill of
one worker marks only that run failed, in its error.json (exit code or signal, target, the
simulation time and phase from libpyctrl_sim's progress record, and the Python stack that
faulthandler printed), while the others go on.  A run longer than
``run_timeout`` is killed and marked so.  Workers die with the sweep (PR_SET_PDEATHSIG on
Linux, a Python thread that watches the parent pid, and libpyctrl_sim's watcher thread, which
needs no GIL and ends the worker by SIGKILL 3 s after the parent went, whatever its controller
does).  ``OUT/.sweep.lock``, an flock that the kernel releases however the sweep ends, refuses a
second sweep on the same folder.
SIGINT or SIGTERM stop a sweep within a fraction of a second: the workers are killed, the
finished runs are kept and :class:`SweepInterrupted` carries their rows; a second signal
ends the process at once.  With ``dask``, each Dask task starts the same isolated worker on
its Dask worker's machine, so a crash there is kept to its run as well.

The loss-benefit space (the paper's figures 6 and 7), per period, against the reference
run R of that period (the built-in reference strategy, whatever other case is labelled
"Reference")::

    x = (E_corr - E_use(R)) / E_use(R)             relative increase of electricity use
    y = (E_loss(R) - E_loss) / E_use(R)            relative reduction of losses (the paper's axis)
    E_corr = E_use - (dU_tank - dU_tank(R)) / COP_dhw - (dU_zone - dU_zone(R)) / COP_floor

with E_use the neighbourhood's electricity use over the evaluation window (heat pumps
and households, ``consumption_kwh``), dU_tank the change of the heat stored in the tanks
and dU_zone that in the zones with their slabs over the window
(``stored_heat_change_tanks_kwh``, ``stored_heat_change_zones_kwh``; > 0 when it ends with
more), and COP_dhw, COP_floor the run's own COP in each mode (``cop_dhw``, ``cop_floor``):
a run that ends with less heat stored than the reference did has borrowed it, and pays it
back at the COP of the mode that stores it (a tank's heat at about 2.4, a slab's at 3.8).
Each row also has ``consumption_corrected_kwh`` (E_corr), ``x_uncorrected`` (from E_use),
``x_mean_cop`` (the earlier correction, E_use - (dU - dU(R)) / cop_mean, one mean COP for
both modes) and ``x_correction`` = x - x_uncorrected (what the correction moved x by);
``x_basis`` says "corrected per mode", "corrected at the mean COP" where a run lacks the
per-mode figures (then x = x_mean_cop), or "uncorrected" where a run or its reference lacks
dU or COP (then x = x_uncorrected).  E_loss is the PV curtailment plus the feeder's ohmic
losses (``pv_curtailed_kwh + ohmic_loss_kwh``).  x and y are divided by the same quantity,
the reference's use, so y - x is the net saving as a fraction of it and the diagonal y = x
is the status quo: a strategy above it saves more than it spends.  The same cut as a share
of the reference's own losses, (E_loss(R) - E_loss) / E_loss(R), is ``y_loss_share``: a
second reading of the paper's "cuts the losses by 7 %", never to be confused with y (it is
E_use(R) / E_loss(R) times larger, 10-30x in the case study).  Comfort sits beside them:
``dhw_cold_draws`` and ``dhw_unmet_kwh`` (the DHW energy short of 45 degC, metrics.py).
"""
import contextlib
import json
import math
import os
import re
import signal
import subprocess
import sys
import time
import traceback
from dataclasses import asdict, dataclass, field
from pathlib import Path

from .. import _atomic
from ..errors import PyctrlError, SettingsError, TargetError

#: Metric keys every run reports (the neighbourhood's metrics JSON); a finished run has them all.
METRIC_KEYS = ("consumption_kwh", "hp_kwh", "household_kwh", "pv_produced_kwh", "pv_curtailed_kwh",
               "ohmic_loss_kwh", "self_consumption", "dhw_cold_draws", "zone_deficit_kh", "max_voltage_v",
               "inverter_trips", "wall_s", "stored_heat_change_kwh", "cop_mean", "dhw_unmet_kwh",
               "stored_heat_change_tanks_kwh", "stored_heat_change_zones_kwh", "hp_dhw_kwh", "hp_floor_kwh",
               "cop_dhw", "cop_floor")
PERIODS = ("winter", "summer")
#: Default per-run time limit (s): a 3-day run takes 2-10 s on one core, a simulated year
#: a few minutes, so only a hung controller reaches it.
DEFAULT_RUN_TIMEOUT_S = 1800.0
#: Targets that are the built-in reference strategy, the one every run is normalised against.
REFERENCE_TARGETS = ("reference", "native:dhw_reference", "pyctrl.controllers.reference:Reference")
LOCK_NAME = ".sweep.lock"
#: The plants a sweep can run on: pyctrl-sim's C plant, or the Modelica twin in OpenModelica
#: (:mod:`pyctrl.neighborhood.modelica_plant`).
PLANTS = ("c", "modelica")
#: Exit status of a worker whose run failed with a Python error it wrote to error.json.
_EXIT_RUN_FAILED = 3
#: Exit status of a worker that found its parent gone.
_EXIT_ORPHAN = 4


class SweepBusy(PyctrlError, RuntimeError):
    """Another sweep holds the output folder."""


class SweepInterrupted(KeyboardInterrupt):
    """A sweep stopped by SIGINT or SIGTERM; ``rows`` holds every run that finished (and those
    that did not, with status "interrupted"), ``signum`` the signal."""

    def __init__(self, rows, signum):
        super().__init__(f"sweep stopped by {signal.Signals(signum).name}")
        self.rows, self.signum = rows, signum


@dataclass(frozen=True)
class Case:
    """One control strategy with its settings.

    strategy : family name, used for the colour in the plot ("Reference", "Clock_DHW", ...)
    label    : unique name of the case, e.g. "MPC24 k=8"
    number   : the number drawn next to its dot (delta T or k), or None
    target   : the pyctrl target that runs it (a short name or "module:Name")
    settings : the controller settings
    """

    strategy: str
    label: str
    number: float = None
    target: str = ""
    settings: dict = field(default_factory=dict)

    @property
    def slug(self):
        return re.sub(r"[^A-Za-z0-9_.-]+", "_", self.label).strip("_")

    @property
    def is_reference(self):
        """Whether this case is the built-in reference (by its target, never by its label)."""
        return self.target in REFERENCE_TARGETS


def default_cases(delta_ts=(2, 4, 6, 8, 10), ks=(0, 2, 4, 6, 8)):
    """The paper's strategies: the reference, Clock_DHW and VGrid_var at each delta T
    (relative to 55 degC), MPC12 and MPC24 with the upper comfort bound 60 + k degC."""
    cases = [Case("Reference", "Reference", None, "reference", {})]
    for dt in delta_ts:
        cases.append(Case("Clock_DHW", f"Clock_DHW dT={dt:g}", dt, "clock_dhw", {"delta_T": dt}))
    for dt in delta_ts:
        cases.append(Case("VGrid_var", f"VGrid_var dT={dt:g}", dt, "vgrid_var", {"delta_T": dt}))
    for name, n in (("MPC12", 48), ("MPC24", 96)):
        for k in ks:
            cases.append(Case(name, f"{name} k={k:g}", k, "market_mpc", {"N": n, "T_max": 60.0 + k}))
    return cases


def _python_class(target):
    """The Python object a case's target runs (the native reference: its Python twin)."""
    from ..targets import BUILTINS, resolve

    if target in REFERENCE_TARGETS:
        target = BUILTINS["reference"]
    return resolve(target)


def _accepted_settings(obj):
    """The setting names ``obj`` takes, or None when it takes any (``**kwargs`` and no SETTINGS)."""
    import inspect

    declared = getattr(obj, "SETTINGS", None)
    if declared is not None:
        return tuple(declared)
    try:
        params = inspect.signature(obj).parameters.values()
    except (TypeError, ValueError):
        return None
    if any(p.kind is p.VAR_KEYWORD for p in params):
        return None
    return tuple(p.name for p in params if p.kind in (p.POSITIONAL_OR_KEYWORD, p.KEYWORD_ONLY))


def check_case(case):
    """Resolve a case's target and check its setting names, before any work: a
    :class:`TargetError` or :class:`SettingsError` naming the case otherwise."""
    from ..targets import RESERVED_SETTINGS

    try:
        obj = _python_class(case.target)
    except TargetError as e:
        raise TargetError(f"strategy {case.label!r}: {e}") from None
    except Exception as e:  # the module exists but importing it failed
        raise TargetError(f"strategy {case.label!r}: importing {case.target!r} failed: "
                          f"{type(e).__name__}: {e}") from None
    known = _accepted_settings(obj)
    if known is None:
        return
    unknown = sorted(k for k in case.settings if k not in known and k not in RESERVED_SETTINGS)
    if unknown:
        raise SettingsError(f"strategy {case.label!r} ({case.target}) has no setting "
                            f"{', '.join(map(repr, unknown))}; it takes: {', '.join(known) or 'none'}")


def select_cases(spec, extra_settings=None, delta_ts=None, ks=None):
    """Cases from a comma-separated list of families (reference, clock_dhw, vgrid_var, mpc12,
    mpc24) and user targets ("module:Class"); None means all the default cases.

    ``extra_settings`` apply to every chosen case: merged into a family's own settings (a key
    the family varies itself, such as Clock_DHW's delta_T, is refused), and checked against
    what each controller takes, so a misspelt name is an error here rather than being lost.
    A user case is labelled by its class name, or by its whole target when another case has
    that label.  A case given twice is run once.
    """
    extra = dict(extra_settings or {})
    # delta_ts / ks: the families' variants (default the paper's 2..10 K and k = 0..8).
    cases = default_cases(tuple(delta_ts) if delta_ts else (2, 4, 6, 8, 10), tuple(ks) if ks else (0, 2, 4, 6, 8))
    if spec is None:
        chosen = cases
    else:
        families = {c.strategy.lower(): c.strategy for c in cases}
        chosen = []
        items = [s.strip() for s in str(spec).split(",")]
        if not any(items):
            raise SettingsError(f"--strategies {spec!r} names no strategy; known: "
                                f"{', '.join(sorted(families))}, or a user controller as module:Class")
        for item in items:
            if not item:
                continue
            if item.lower() in families:
                chosen += [c for c in cases if c.strategy == families[item.lower()]]
            elif ":" in item:
                name = item.rsplit(":", 1)[1]
                chosen.append(Case(name, name, None, item, {}))
            else:
                raise SettingsError(f"unknown strategy {item!r}; known: {', '.join(sorted(families))}, "
                                    "or a user controller as module:Class")
    if extra:
        merged = []
        for c in chosen:
            clash = sorted(k for k in extra if k in c.settings)
            if clash:
                raise SettingsError(f"--settings sets {', '.join(map(repr, clash))}, which the "
                                    f"{c.strategy} family varies itself ({c.label}); leave it out, or run "
                                    "that case alone with `pyctrl neighborhood run`")
            merged.append(Case(c.strategy, c.label, c.number, c.target, {**c.settings, **extra}))
        chosen = merged
    unique = []
    for c in chosen:
        if not any(c.target == u.target and c.settings == u.settings and c.label == u.label for u in unique):
            unique.append(c)
    # A user's class must not pass for a built-in family (nor for the reference): where its
    # name is taken, it goes by its whole target.
    labels = [c.label for c in unique]
    families = {c.strategy for c in cases}
    return [c if ":" not in c.target or (labels.count(c.label) == 1 and c.strategy not in families)
            else Case(c.target, c.target, c.number, c.target, c.settings) for c in unique]


# --------------------------------------------------------------------------- one run

def check_plant(plant, cases=(), window_hours=None):
    """Refuse, before any work, what ``plant`` cannot run: an unknown plant, a case the
    Modelica plant has no counterpart of (a ``native:*`` target, named by its label:
    :func:`pyctrl.neighborhood.modelica_plant.check_supported`), or ``window_hours`` on the
    C plant (its runner has no stop time).  A :class:`SettingsError` otherwise."""
    if plant not in PLANTS:
        raise SettingsError(f"plant {plant!r}: give one of {', '.join(PLANTS)}")
    if window_hours is not None:
        if plant != "modelica":
            raise SettingsError("window_hours (a run shorter than its period) is for the Modelica plant only")
        if isinstance(window_hours, bool) or not isinstance(window_hours, (int, float)) or \
                not (math.isfinite(window_hours) and window_hours > 0):
            raise SettingsError(f"window_hours must be a positive number of hours, got {window_hours!r}")
    if plant == "modelica":
        from . import modelica_plant

        for c in cases:
            modelica_plant.check_supported(c.target, modelica_plant.SAMPLE_PERIOD_S, c.label)


def _stop_time(period, window_hours):
    """The absolute stop (s) of a run cut to ``window_hours`` of ``period``'s window, or None."""
    if window_hours is None:
        return None
    from .periods import parse_period

    p = parse_period(period)
    stop = p.start + 3600.0 * float(window_hours)
    if stop > p.stop:
        raise SettingsError(f"window_hours {window_hours!r}: period {period!r} has only "
                            f"{(p.stop - p.start) / 3600.0:g} h")
    return stop


def run_identity(case, period, seed=0, weather=None, plant="c", warmup_days=None, window_hours=None):
    """The identity (:func:`pyctrl.neighborhood.run.run_identity`) of ``case`` in ``period``
    on ``plant``; the Modelica plant's carries ``"plant": "modelica"``
    (:func:`pyctrl.neighborhood.modelica_plant.run_identity`), so its keys never equal the C
    plant's.  The C plant's identity has no plant field (the keys of earlier sweeps hold)."""
    from . import run as nbh_run

    if plant == "modelica":
        from . import modelica_plant

        return modelica_plant.run_identity(case.target, case.settings, period, seed, weather,
                                           warmup_days=warmup_days, stop_time=_stop_time(period, window_hours))
    check_plant(plant, (), window_hours)
    if warmup_days is None:
        return nbh_run.run_identity(case.target, case.settings, period, seed, weather)
    return nbh_run.run_identity(case.target, case.settings, period, seed, weather, warmup_days=warmup_days)


def run_dir(out, period, case, seed=0, weather=None, key=None, plant="c", warmup_days=None, window_hours=None):
    """``OUT/<period>/<label>-<key>``: the folder of ``case``'s run in ``period``."""
    from . import run as nbh_run

    if key is None:
        key = nbh_run.run_key(run_identity(case, period, seed, weather, plant, warmup_days, window_hours))
    return Path(out) / re.sub(r"[^A-Za-z0-9_.:-]+", "_", period) / f"{case.slug}-{key}"


def _base_row(case, period, seed=None, plant="c"):
    return {"strategy": case.strategy, "period": period, "seed": seed, "plant": plant, "label": case.label,
            "number": case.number, "target": case.target, "reference": case.is_reference, "note": ""}


#: MPC diagnostics (metrics.json "mpc", :meth:`MarketMPC.diagnostics`) copied into a row as
#: ``mpc_<name>``: what the statistics merge identical runs on and the summary reports.
MPC_ROW_KEYS = ("commands_sha256", "upper_bound_plans", "lower_bound_plans", "fallbacks", "plans",
                "qp_iterations_median", "qp_iterations_max", "bias_mean_k", "bias_std_k",
                "delivered_over_cleared", "theta_pred_max_c")


def _metric_values(metrics):
    """A row's metric columns from a run's metrics.json."""
    row = {k: metrics.get(k) for k in METRIC_KEYS}
    mpc = metrics.get("mpc")
    if isinstance(mpc, dict):
        row.update({f"mpc_{k}": mpc.get(k) for k in MPC_ROW_KEYS})
    return row


def _error_text(e):
    return "".join(traceback.format_exception_only(type(e), e)).strip()


def run_one(case, period, out, seed, scenario_dir, weather=None, key=None, plant="c", warmup_days=None,
            window_hours=None, planned=None):
    """Run one case (in a worker process) on ``plant``.  Returns its summary row; never raises
    but for a KeyboardInterrupt.  A failure writes error.json in the run's folder.

    ``key``/``planned``: the key and identity the sweep planned the run under; a run whose
    identity is no longer that one (the plant library or a source rebuilt meanwhile) fails
    saying what changed, rather than writing a result under a key it does not have."""
    from . import run as nbh_run
    if isinstance(case, dict):
        case = Case(**case)
    directory = None
    row = _base_row(case, period, int(seed), plant)
    t0 = time.perf_counter()
    try:
        identity = run_identity(case, period, seed, weather, plant, warmup_days, window_hours)
        own = nbh_run.run_key(identity)
        key = key or own
        directory = run_dir(out, period, case, key=key)
        directory.mkdir(parents=True, exist_ok=True)
        _atomic.remove_temporaries(directory)
        row.update({"key": key, "dir": str(directory)})
        if own != key:
            what = _identity_change(planned, identity) if isinstance(planned, dict) else f"key {key} -> {own}"
            raise SettingsError(f"the run's identity changed after the sweep planned it ({what}); was the plant "
                                "rebuilt during the sweep? Run the sweep again")
        kwargs = {} if warmup_days is None else {"warmup_days": warmup_days}
        if plant == "modelica":
            from . import modelica_plant

            metrics = modelica_plant.run_case(case.target, case.settings, period, directory, seed=seed,
                                              scenario_dir=scenario_dir, weather=weather, identity=identity,
                                              stop_time=_stop_time(period, window_hours), **kwargs)
        else:
            metrics = nbh_run.run_case(case.target, case.settings, period, directory, seed=seed,
                                       scenario_dir=scenario_dir, weather=weather, identity=identity, **kwargs)
        row.update(_metric_values(metrics))
        row["status"] = "ok"
    except BaseException as e:  # a failed run must not take the others down
        if isinstance(e, KeyboardInterrupt):
            raise
        text = _error_text(e)
        if directory is None:  # the identity itself failed: no folder of its own to write into
            raise
        _atomic.write_json(directory / "error.json", {
            "error": text, "traceback": traceback.format_exc(), "case": asdict(case), "target": case.target,
            "period": period, "seed": seed, "plant": plant, "key": key, "pid": os.getpid()})
        row["status"] = text.replace("\n", " ")[:500]
    row["wall_s"] = row.get("wall_s") or time.perf_counter() - t0
    return row


def completed_row(case, period, out, seed=0, weather=None, key=None, plant="c", warmup_days=None,
                  window_hours=None):
    """The summary row of a run already completed in ``out`` (its key matches and every file
    passes the check), or None."""
    row, _ = _completed(case, period, out, seed, weather, key, plant, warmup_days, window_hours)
    return row


def _completed(case, period, out, seed, weather, key, plant="c", warmup_days=None, window_hours=None,
               scenario=None):
    """(row, "") of a finished run, else (None, why).  ``scenario``: the scenario folder the run
    must have read (as it is now); None skips that check."""
    from . import run as nbh_run

    d = run_dir(out, period, case, seed, weather, key, plant, warmup_days, window_hours)
    why, record, metrics = nbh_run.check_run(d, key or d.name.rsplit("-", 1)[1])
    if not why and record.get("plant", "c") != plant:  # a key is a plant's: only a forged run.json gets here
        why = f"run.json is of the {record.get('plant', 'c')} plant, this sweep runs the {plant} plant"
    if not why and scenario is not None:
        why = nbh_run.scenario_change(record, scenario)
    if why:
        return None, why
    row = _base_row(case, period, int(seed), plant)
    row.update(_metric_values(metrics))
    row.update({"status": "ok", "key": record["key"], "dir": str(d)})
    return row, ""


def _identity_change(old, new):
    """"seed 0 -> 7, weather synthetic -> sha256:1a2b3c4d..." between two identities."""
    parts = []
    for k in new:
        if old.get(k) != new[k]:
            a, b = old.get(k), new[k]
            short = (lambda v: v[:15] + "..." if isinstance(v, str) and v.startswith("sha256:") else v)
            parts.append(f"{k} {short(a)} -> {short(b)}")
    return ", ".join(parts)


def _why_redone(d, why, identity):
    """The note of a run that is not done: "" for a run never tried, else why it is (re)done."""
    import glob

    if d.is_dir():
        err, _ = _read_json(d / "error.json")
        if err is not None and why == "run.json is missing":
            return f"retried: the previous attempt failed ({str(err.get('error', '?'))[:200]})"
        if why != "not run yet" and any(p.name in ("run.json", "metrics.json", "timeseries.npz")
                                        for p in d.iterdir()):
            return f"redone: {why}"
    # Another folder of the same label with another key: say what changed.
    if d.parent.is_dir():
        for sib in sorted(d.parent.glob(glob.escape(d.name.rsplit("-", 1)[0]) + "-*")):
            rec, _ = _read_json(sib / "run.json")
            if sib != d and rec is not None and isinstance(rec.get("identity"), dict):
                return f"new run: {_identity_change(rec['identity'], identity)}"
    return ""


def _read_json(path):
    try:
        v = json.loads(Path(path).read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None, "unreadable"
    return (v, "") if isinstance(v, dict) else (None, "not an object")


# --------------------------------------------------------------------------- the lock

_HELD = {}  # lock path -> [fd, depth]: this process's locks, so that nested holds are one


class hold:
    """``with hold(OUT):`` this process writes into OUT; any other sweep on it is refused.

    ``OUT/.sweep.lock`` is an exclusive flock.  The kernel drops an flock when its holder
    dies in any way (also kill -9), so a lock file left by a dead sweep does not block: its
    pid is only read for the message.  Holds nest within a process (:func:`execute` takes one,
    and the command line holds it from the first run to the last line of the summary).
    """

    def __init__(self, out):
        self.path = str(Path(out).resolve() / LOCK_NAME)

    def __enter__(self):
        import fcntl

        if self.path in _HELD:
            _HELD[self.path][1] += 1
            return self
        fd = os.open(self.path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            try:
                holder = os.read(fd, 200).decode("utf-8", "replace").split()
            finally:
                os.close(fd)
            who = f"pid {holder[0]}" if holder else "another process"
            raise SweepBusy(f"output folder {Path(self.path).parent} is in use by another sweep ({who}, lock "
                            f"{self.path}); wait for it to end or stop it, or give another --output") from None
        os.ftruncate(fd, 0)
        os.write(fd, f"{os.getpid()} {time.strftime('%Y-%m-%dT%H:%M:%S')}\n".encode())
        _HELD[self.path] = [fd, 1]
        return self

    def __exit__(self, *exc):
        held = _HELD.get(self.path)
        if held is None:
            return
        held[1] -= 1
        if held[1] == 0:
            del _HELD[self.path]
            with contextlib.suppress(OSError):
                os.ftruncate(held[0], 0)
            os.close(held[0])  # releases the flock; the file stays, empty, for the next sweep


# --------------------------------------------------------------------------- workers

#: Seconds between the first and the second SIGTERM that an orphaned worker gets from libpyctrl_sim's
#: watcher before its SIGKILL (a sweep's workers also have PR_SET_PDEATHSIG = SIGKILL).
_ORPHAN_GRACE_S = 2.0

_WORKER_CODE = "from pyctrl.neighborhood.sweep import _worker_main; _worker_main()"


def _die_with_parent(parent_pid, pdeathsig):
    """End this worker when the sweep that started it ends, however it ends."""
    import threading

    # The watcher that needs neither the GIL nor the controller's signal handlers (a controller stuck
    # in C, or one that ignores SIGTERM): libpyctrl_sim's thread (csrc/sim/orphan.c) sends SIGTERM,
    # again after _ORPHAN_GRACE_S, then SIGKILL.  Not by PR_SET_PDEATHSIG: that one is set below.
    try:
        import ctypes

        from .. import _paths

        watch = ctypes.CDLL(str(_paths.libpyctrl_sim_path())).pyctrl_sim_die_with_parent
        watch.argtypes, watch.restype = [ctypes.c_long, ctypes.c_double, ctypes.c_int], ctypes.c_int
        if watch(parent_pid, _ORPHAN_GRACE_S, 0) == 1:
            os._exit(_EXIT_ORPHAN)
    except (OSError, AttributeError, ValueError):
        pass  # the Python thread below still watches
    if pdeathsig and sys.platform.startswith("linux"):
        import ctypes
        try:  # PR_SET_PDEATHSIG = 1: the kernel sends SIGKILL when the parent thread ends
            ctypes.CDLL(None, use_errno=True).prctl(1, int(signal.SIGKILL), 0, 0, 0)
        except (OSError, AttributeError):
            pass
    if os.getppid() != parent_pid:  # the parent died before prctl took effect
        os._exit(_EXIT_ORPHAN)

    def watch():  # elsewhere (and at once when it gets the GIL): poll the parent pid
        while True:
            time.sleep(0.5)
            if os.getppid() != parent_pid:
                os._exit(_EXIT_ORPHAN)

    threading.Thread(target=watch, name="pyctrl.sweep.parent-watch", daemon=True).start()


# pyctrl_sim_progress (csrc/include/pyctrl_sim.h): int phase, int rows, double time,
# double last_row_time; and its PYCTRL_SIM_PHASE_* texts.
_PROGRESS_FORMAT = "=iidd"
_PROGRESS_FILE = "progress.bin"
_PHASES = {1: "while setting up the model", 2: "while creating the controller", 3: "while integrating to",
           4: "during the exchange at", 5: "while writing the results and closing the controller",
           6: "after the simulation had finished"}


def _share_progress(path):
    """Have libpyctrl_sim keep its progress record (phase, simulation time) in a file-backed
    shared page: what the worker was doing when it died stays readable by the sweep.
    Returns what must stay alive, or None where it cannot be done."""
    import ctypes
    import mmap

    from .. import _paths

    try:
        with open(path, "wb") as f:
            f.write(b"\0" * mmap.PAGESIZE)
        f = open(path, "r+b")
        page = mmap.mmap(f.fileno(), mmap.PAGESIZE)  # MAP_SHARED: stores reach the file's pages
        # The same file as simulate's cffi handle, so dlopen returns that one library.
        lib = ctypes.CDLL(str(_paths.libpyctrl_sim_path()))
        set_progress = lib.pyctrl_sim_set_progress
    except (OSError, AttributeError, ValueError):
        return None
    set_progress.argtypes, set_progress.restype = [ctypes.c_void_p], None
    buf = (ctypes.c_char * mmap.PAGESIZE).from_buffer(page)
    set_progress(ctypes.addressof(buf))
    return f, page, buf


def _progress_text(path):
    """"during the exchange at t=3600 s", from a dead worker's progress page, or ""."""
    import struct

    try:
        data = Path(path).read_bytes()[:struct.calcsize(_PROGRESS_FORMAT)]
        phase, _, t, _ = struct.unpack(_PROGRESS_FORMAT, data)
    except (OSError, struct.error):
        return ""
    what = _PHASES.get(phase)
    if what is None:
        return ""
    return f"{what} t={t:.17g} s" if phase in (3, 4) else f"{what} (t={t:.17g} s)"


def _worker_main():
    """Entry of a worker process: argv[1] is the run's spec as JSON."""
    import faulthandler

    spec = json.loads(sys.argv[1])
    _die_with_parent(spec["parent_pid"], spec["pdeathsig"])
    d = Path(spec["dir"])
    d.mkdir(parents=True, exist_ok=True)
    # A crash in C (or a fatal signal) prints the Python stack of every thread there: the
    # sweep puts it into error.json as the place where the run died.
    crash = open(d / "crash.log", "w")
    faulthandler.enable(crash, all_threads=True)
    shared = _share_progress(d / _PROGRESS_FILE)  # noqa: F841 - kept alive for the whole run
    try:
        row = run_one(Case(**spec["case"]), spec["period"], spec["out"], spec["seed"], spec["scenario"],
                      spec["weather"], spec["key"], spec.get("plant", "c"), spec.get("warmup_days"),
                      spec.get("window_hours"), spec.get("identity"))
    except KeyboardInterrupt:
        os._exit(128 + signal.SIGINT)
    faulthandler.disable()
    crash.close()
    for name in ("crash.log", _PROGRESS_FILE):
        with contextlib.suppress(OSError):
            os.unlink(d / name)
    sys.stdout.flush()
    sys.exit(0 if row["status"] == "ok" else _EXIT_RUN_FAILED)


def _signal_name(n):
    try:
        return signal.Signals(n).name
    except ValueError:
        return f"signal {n}"


_SIGNAL_HINT = {
    signal.SIGSEGV: "the controller or the simulation crashed (segmentation fault)",
    signal.SIGBUS: "the controller or the simulation crashed (bus error)",
    signal.SIGABRT: "the controller or the simulation aborted",
    signal.SIGFPE: "the controller or the simulation crashed (arithmetic fault)",
    signal.SIGKILL: "killed from outside, or by the kernel's out-of-memory killer",
    signal.SIGTERM: "terminated from outside",
}


def _crash_where(stack):
    """The innermost frame outside the standard library of the thread that crashed, from a
    faulthandler dump ('File "x.py", line 52 in fault'), or ""."""
    import sysconfig

    stdlib = sysconfig.get_paths()["stdlib"]
    block = stack.split("Current thread", 1)[1].split("\n\n", 1)[0] if "Current thread" in stack else ""
    frames = [ln.strip() for ln in block.splitlines() if ln.strip().startswith("File ")]
    for f in frames:
        if stdlib not in f:
            return f
    return frames[0] if frames else ""


class _Worker:
    """One run in a process of its own."""

    def __init__(self, spec, timeout, pdeathsig=True):
        self.spec = dict(spec, parent_pid=os.getpid(), pdeathsig=pdeathsig)
        self.timeout = timeout
        env = dict(os.environ)
        # The worker imports what this process can: its sys.path ('' is the current folder).
        paths = [p or os.getcwd() for p in sys.path]
        env["PYTHONPATH"] = os.pathsep.join(dict.fromkeys(paths))
        d = Path(spec["dir"])
        d.mkdir(parents=True, exist_ok=True)
        _atomic.remove_temporaries(d)
        self.t0 = time.monotonic()
        self.timed_out = False
        # Own session: a Ctrl-C in the terminal reaches the sweep only, which stops the workers
        # itself; killpg then also ends anything a controller started.
        self.proc = subprocess.Popen([sys.executable, "-c", _WORKER_CODE, json.dumps(self.spec)], env=env,
                                     stdin=subprocess.DEVNULL, close_fds=True, start_new_session=True)

    def poll(self):
        rc = self.proc.poll()
        if rc is None and self.timeout and time.monotonic() - self.t0 > self.timeout:
            self.timed_out = True
            self.kill()
            rc = self.proc.wait()
        return rc

    def kill(self):
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(self.proc.pid, signal.SIGKILL)
        with contextlib.suppress(ProcessLookupError):
            self.proc.kill()

    def row(self, rc):
        """The summary row once the worker has ended with status ``rc``."""
        from . import run as nbh_run

        spec = self.spec
        case = Case(**spec["case"])
        d = Path(spec["dir"])
        row = _base_row(case, spec["period"], spec["seed"], spec.get("plant", "c"))
        row.update({"key": spec["key"], "dir": str(d), "note": spec.get("note", "")})
        why, record, metrics = nbh_run.check_run(d, spec["key"])
        if rc == 0 and not why:
            row.update(_metric_values(metrics))
            row["status"] = "ok"
            self._drop_crash_log(d)
            return row
        if rc == _EXIT_RUN_FAILED:
            err, _ = _read_json(d / "error.json")
            if err is not None and err.get("pid") == self.proc.pid:
                row["status"] = str(err.get("error", "failed")).replace("\n", " ")[:500]
                self._drop_crash_log(d)
                return row
        wall = time.monotonic() - self.t0
        if self.timed_out:
            head, hint = f"timed out: killed after {self.timeout:g} s (--run-timeout)", ""
            extra = {"timeout_s": self.timeout}
        elif rc < 0:
            head, hint = f"worker killed by {_signal_name(-rc)}", _SIGNAL_HINT.get(-rc, "a fatal signal")
            extra = {"signal": _signal_name(-rc)}
        elif rc == 0:
            head, hint = "worker exited with code 0 before finishing", f"{why}; did the controller call os._exit?"
            extra = {"exit_code": rc}
        else:
            head, hint = f"worker exited with code {rc} before finishing", "did the controller call os._exit or exit?"
            extra = {"exit_code": rc}
        stack = ""
        with contextlib.suppress(OSError):
            stack = (d / "crash.log").read_text(errors="replace").strip()
        where = _crash_where(stack)
        when = _progress_text(d / _PROGRESS_FILE)
        # "T: worker killed by SIGSEGV during the exchange at t=3600 s (File "x.py", line 5 in f): hint"
        text = (f"{case.target}: {head}" + (f" {when}" if when else "") + (f" ({where})" if where else "")
                + (f": {hint}" if hint else ""))
        _atomic.write_json(d / "error.json", {
            "error": text, **extra, "target": case.target, "case": asdict(case), "period": spec["period"],
            "seed": spec["seed"], "plant": spec.get("plant", "c"), "key": spec["key"], "dir": str(d), "pid": self.proc.pid,
            "wall_s": wall, "when": when or None, "where": where or None, "stack": stack or None})
        self._drop_crash_log(d)
        row["status"] = text
        return row

    def finished_row(self):
        """The row of this worker's run if its outputs are complete (it finished), else None."""
        return self.finished_row_of(self.spec)

    @staticmethod
    def finished_row_of(spec):
        """The row of the run of ``spec`` if its outputs are complete (it finished), else None."""
        from . import run as nbh_run

        why, _, metrics = nbh_run.check_run(spec["dir"], spec["key"])
        if why:
            return None
        row = _base_row(Case(**spec["case"]), spec["period"], spec["seed"], spec.get("plant", "c"))
        row.update(_metric_values(metrics))
        row.update({"key": spec["key"], "dir": spec["dir"], "note": spec.get("note", ""), "status": "ok"})
        return row

    @staticmethod
    def _drop_crash_log(d):
        for name in ("crash.log", _PROGRESS_FILE):
            with contextlib.suppress(OSError):
                os.unlink(d / name)


_TASKS_LOCK = None  # made on first use: a Dask worker process's registry of the runs it started
_TASKS = {}        # stop token -> the _Worker processes of that sweep's running tasks
_STOPPED = set()   # stop tokens of sweeps that have been stopped: their late tasks do not start


def _tasks_lock():
    global _TASKS_LOCK
    if _TASKS_LOCK is None:
        import threading

        _TASKS_LOCK = threading.Lock()
    return _TASKS_LOCK


def run_isolated(spec, timeout=DEFAULT_RUN_TIMEOUT_S, pdeathsig=False):
    """Run one spec in a worker process, wait for it and return its row (the Dask task).

    A spec with a ``stop_token`` registers its process under that token, so that
    :func:`stop_tasks` (run by the stopped sweep on every Dask worker) can end it: cancelling
    a Dask future does not stop a task that is already running."""
    token = spec.get("stop_token")
    with _tasks_lock():
        if token in _STOPPED:
            case = Case(**spec["case"])
            return dict(_base_row(case, spec["period"], spec["seed"], spec.get("plant", "c")), key=spec["key"],
                        dir=spec["dir"], status="interrupted", note="not run: the sweep was stopped")
        w = _Worker(spec, timeout, pdeathsig=pdeathsig)
        if token is not None:
            _TASKS.setdefault(token, set()).add(w)
    try:
        while True:
            rc = w.poll()
            if rc is not None:
                return w.row(rc)
            time.sleep(0.1)
    finally:
        if w.proc.poll() is None:  # cancelled, or this process is going away
            w.kill()
        with _tasks_lock():
            _TASKS.get(token, set()).discard(w)


def stop_tasks(token):
    """End every run process of the sweep ``token`` in this process, and refuse its later
    tasks; returns how many were running.  Run on each Dask worker by a stopped sweep
    (``client.run``), which releases its lock only when every worker has answered."""
    with _tasks_lock():
        _STOPPED.add(token)
        running = list(_TASKS.pop(token, ()))
    for w in running:
        w.kill()
    for w in running:
        with contextlib.suppress(Exception):
            w.proc.wait(timeout=5)
    return len(running)


# --------------------------------------------------------------------------- the sweep

#: Seconds from the first SIGINT/SIGTERM to the watchdog's hard stop, should the orderly stop
#: (which takes well under a second) not have ended the sweep by then.
STOP_GRACE_S = 3.0


class _Stop:
    """SIGINT/SIGTERM while a sweep runs: the first asks it to stop, the second ends it at once.

    The handler only records the signal: every loop of the sweep (planning, preparing,
    dispatching, waiting) polls :attr:`signum` at least every 0.1 s and leaves by raising
    :class:`SweepInterrupted` itself.  An exception raised from a handler lands wherever the
    main thread happens to be, and there it can be swallowed (an "exception ignored" callback
    was seen to drop one, and the sweep went on for 43 minutes).  As a second line, a watchdog
    thread is woken by the signal through ``signal.set_wakeup_fd``, at C level, even while the
    main thread is busy in C; :data:`STOP_GRACE_S` after the first signal, or at once on a
    second one, it kills every worker and ends the process."""

    def __init__(self):
        self.signum = None
        self.workers = []
        self.helpers = []   # process groups of the preparation helpers
        self._old = {}
        self._wakeup = None
        self._old_wakeup = -1
        self._done = None

    def __enter__(self):
        import threading

        if threading.current_thread() is not threading.main_thread():
            return self
        r, w = os.pipe()
        os.set_blocking(w, False)
        self._wakeup, self._done = (r, w), threading.Event()
        self._old_wakeup = signal.set_wakeup_fd(w, warn_on_full_buffer=False)
        for s in (signal.SIGINT, signal.SIGTERM):
            self._old[s] = signal.signal(s, self._handle)
        threading.Thread(target=self._watchdog, name="pyctrl.sweep.stop-watchdog", daemon=True).start()
        return self

    def __exit__(self, *exc):
        for s, h in self._old.items():
            signal.signal(s, h)
        if self._wakeup is not None:
            signal.set_wakeup_fd(self._old_wakeup)
            self._done.set()
            os.close(self._wakeup[1])  # wakes the watchdog, which closes the read end

    def check(self):
        """Raise :class:`SweepInterrupted` (no rows) if a stop was asked for."""
        if self.signum is not None:
            raise SweepInterrupted([], self.signum)

    def _handle(self, signum, frame):
        if self.signum is not None:  # second signal: stop hard
            self._hard_stop(signum)
        self.signum = signum
        print(f"\npyctrl neighborhood sweep: {_signal_name(signum)}: stopping; finished runs are kept "
              "(send it again to stop at once)", file=sys.stderr, flush=True)

    def _hard_stop(self, signum, why=""):
        for w in list(self.workers):
            w.kill()
        for pgid in list(self.helpers):
            with contextlib.suppress(OSError):
                os.killpg(pgid, signal.SIGKILL)
        if why:
            with contextlib.suppress(Exception):
                os.write(2, f"pyctrl neighborhood sweep: {why}\n".encode())
        os._exit(128 + signum)

    def _watchdog(self):
        import select

        r = self._wakeup[0]
        first = deadline = None
        try:
            while not self._done.is_set():
                timeout = None if deadline is None else max(0.0, deadline - time.monotonic())
                ready, _, _ = select.select([r], [], [], timeout)
                if self._done.is_set():
                    return
                if not ready:  # the grace ran out and the sweep is still here
                    self._hard_stop(first, f"{_signal_name(first)}: the sweep did not stop within "
                                           f"{STOP_GRACE_S:g} s; ended by its watchdog")
                data = os.read(r, 64)
                if not data:
                    return
                for signum in data:
                    if signum not in (signal.SIGINT, signal.SIGTERM):
                        continue
                    if first is None:
                        first, deadline = signum, time.monotonic() + STOP_GRACE_S
                    else:  # a second signal, which the Python handler may not get to run
                        self._hard_stop(signum)
        finally:
            os.close(r)


def check_output_dir(out):
    """Make the output folder, or a :class:`SettingsError` naming why it cannot be one."""
    out = Path(out)
    if out.exists() and not out.is_dir():
        raise SettingsError(f"output {out} is a file, not a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
        with _atomic.replacing(out / ".write-test", "w") as f:
            f.write("")
        os.unlink(out / ".write-test")
    except OSError as e:
        raise SettingsError(f"output folder {out} cannot be written: {e.strerror or e}") from None
    return out


def seed_dir(out, seed, seeds):
    """Where a seed's runs live: ``OUT`` itself when the sweep has one seed (the layout of a
    single-seed sweep), else ``OUT/seed<N>`` (``OUT/seed<N>/<period>/<label>-<key>``)."""
    return Path(out) if len(seeds) == 1 else Path(out) / f"seed{int(seed)}"


def _prepare_seed(seed, periods, root, weather, identify, warmup_days=None, plant="c"):
    """The scenario folder of every period of one seed, in this order, and (for the periods in
    ``identify``) the MPC's identification, which then sits in its cache for the workers.
    For the Modelica plant also the scenario's profiles.csv (the model's table reader needs it).

    One seed's periods go one after another: they share its PV sizing, which the first one
    computes and caches (:mod:`pyctrl.neighborhood.sizing`), so that running two of them at once
    would only do it twice."""
    from . import run as nbh_run

    folders = {}
    for p in periods:
        # The scenario spans the run's warm-up too (run.scenario_period).
        span = nbh_run.scenario_period(p) if warmup_days is None else nbh_run.scenario_period(p, warmup_days)
        folders[p] = str(nbh_run.ensure_scenario(span, seed, root, weather))
        if plant == "modelica":
            from .modelica_plant import _ensure_profiles_csv

            _ensure_profiles_csv(folders[p])
        if p in identify and hasattr(nbh_run, "identification_for"):
            nbh_run.identification_for(p, seed, folders[p], weather)
    return folders


def _helper_init():
    """A preparation helper: its own process group (the sweep kills it with what it started),
    and the default dispositions, not the sweep's handlers, for the signals it inherits."""
    os.setpgrp()
    signal.set_wakeup_fd(-1)
    for s in (signal.SIGINT, signal.SIGTERM):
        signal.signal(s, signal.SIG_DFL)


def _prepare(seeds, periods_of, root, weather, identify_of, workers, warmup_days=None, plant="c", stop=None):
    """{(period, seed): scenario folder}, each seed prepared in a helper process (``workers``
    at a time), while this process polls ``stop`` (a :class:`_Stop`): building a scenario or
    identifying the MPC's model takes seconds to minutes in numpy and pyctrl-sim, and a stop
    must not wait for it.  A stop kills the helpers' process groups and raises
    :class:`SweepInterrupted`."""
    import concurrent.futures as cf
    import multiprocessing as mp

    jobs = [s for s in seeds if periods_of.get(s)]
    if not jobs:
        return {}
    found = {}
    ex = cf.ProcessPoolExecutor(max_workers=min(workers or os.cpu_count() or 1, len(jobs)),
                                mp_context=mp.get_context("fork"), initializer=_helper_init)

    def helpers():
        return [proc.pid for proc in list((getattr(ex, "_processes", None) or {}).values())]

    try:
        futs = {ex.submit(_prepare_seed, s, periods_of[s], root, weather, identify_of.get(s, []), warmup_days,
                          plant): s
                for s in jobs}
        pending = set(futs)
        while pending:
            if stop is not None:
                stop.helpers = helpers()
                stop.check()
            done, pending = cf.wait(pending, timeout=0.05, return_when=cf.FIRST_COMPLETED)
            for f in done:
                found.update({(p, futs[f]): d for p, d in f.result().items()})
    except BaseException:
        for pid in helpers():  # no helper, nor what it started, outlives a stop or a failure
            for kill in (os.killpg, os.kill):
                with contextlib.suppress(OSError):
                    kill(pid, signal.SIGKILL)
        ex.shutdown(wait=False, cancel_futures=True)
        raise
    finally:
        if stop is not None:
            stop.helpers = []
    ex.shutdown()
    return found


def _wants_identification(case):
    from . import run as nbh_run

    return getattr(nbh_run, "identifies", lambda t: False)(case.target)


def execute(cases, periods, out, seed=0, dask=None, workers=None, progress=True, weather=None,
            run_timeout=DEFAULT_RUN_TIMEOUT_S, seeds=None, plant="c", warmup_days=None, window_hours=None):
    """Run every (case, period, seed) not yet done in ``out``; return all summary rows.

    plant : "c" (pyctrl-sim, default) or "modelica": every run goes through
           :func:`pyctrl.neighborhood.modelica_plant.run_case` (OpenModelica), its identity and key
           carry ``"plant": "modelica"`` and its row ``plant``; CaseStudy is compiled (or found in
           its cache) once before the first run.  A case it cannot run (``native:*``) is refused
           before any work (:func:`check_plant`).
    warmup_days : days simulated before each period (default that of
           :func:`pyctrl.neighborhood.run.run_case`); part of the identity.
    window_hours : the Modelica plant only: each run stops this many hours into its period's
           window (tests, quick checks); part of the identity.

    seeds : list of seeds (each its own scenario: occupants and the PV sized on them), or None
           for ``[seed]``.  With more than one, each seed's runs go into ``OUT/seed<N>/``
           (:func:`seed_dir`); the scenarios of all seeds share ``OUT/scenarios``.

    dask : address of a Dask scheduler ("tcp://127.0.0.1:8786"), a distributed.Client,
           or None for local worker processes, ``workers`` at a time (default: every core).
    run_timeout : seconds one run may take before it is killed and marked failed (None or 0:
           no limit).

    Raises :class:`SweepBusy` when another sweep holds ``out``, :class:`SweepInterrupted`
    (with the rows) on SIGINT or SIGTERM.
    """
    from . import run as nbh_run
    if workers is not None and (isinstance(workers, bool) or int(workers) < 1):
        raise SettingsError(f"workers must be a positive number of processes, got {workers!r}")
    seeds = [int(seed)] if seeds is None else sorted({int(s) for s in seeds})
    if not seeds:
        raise SettingsError("no seed to run")
    if any(s < 0 for s in seeds):
        raise SettingsError(f"seed must be 0 or more, got {min(seeds)!r}")
    if run_timeout is not None and run_timeout < 0:
        raise SettingsError(f"run timeout must be 0 (none) or more seconds, got {run_timeout!r}")
    if not cases:
        raise SettingsError("no strategy to run")
    if not periods:
        raise SettingsError("no period to run")
    check_plant(plant, cases, window_hours)
    if warmup_days is not None:
        for period in periods:
            nbh_run.check_warmup(warmup_days, period)
    for period in periods:
        _stop_time(period, window_hours)
    out = check_output_dir(out).resolve()
    from ..weather import resolve as _resolve_weather

    weather = _resolve_weather(weather)
    weather = None if weather in (None, "synthetic") else str(Path(weather).resolve())
    # The scheduler first: an address that does not answer must fail before minutes of scenarios.
    client = _dask_client(dask) if dask is not None else None
    try:
        with hold(out), _Stop() as stop:
            return _execute(cases, periods, out, seeds, weather, plant, warmup_days, window_hours, workers,
                            client, run_timeout, progress, stop)
    finally:
        if client is not None and client is not dask:
            client.close()


def _execute(cases, periods, out, seeds, weather, plant, warmup_days, window_hours, workers, client,
             run_timeout, progress, stop):
    """:func:`execute` once its arguments are checked, holding the lock, with ``stop`` armed.

    Order: plan every run (its identity and key); make or check the scenario of every (period,
    seed) the sweep covers, since a finished run is only kept if it read the scenario as it now
    is (:func:`pyctrl.neighborhood.run.scenario_change`); then the MPC's identification for the
    periods that still have its runs to do; then the runs.  Each phase polls ``stop``."""
    from . import run as nbh_run

    rows, planned, todo, bar = [], [], [], None
    try:
        for s in seeds:
            s_out = seed_dir(out, s, seeds)
            for period in periods:
                for case in cases:
                    stop.check()
                    identity = run_identity(case, period, s, weather, plant, warmup_days, window_hours)
                    key = nbh_run.run_key(identity)
                    planned.append((case, period, s, key, run_dir(s_out, period, case, key=key), identity))
        # Scenarios of every (period, seed), including those whose runs all look finished.
        periods_of = {}
        for _, period, s, *_ in planned:
            periods_of.setdefault(s, {})[period] = None
        t_prep = time.monotonic()
        _tell(progress, f"scenarios of {len(periods)} window(s) x {len(seeds)} seed(s): "
                        "checked or made (seconds when cached; the PV sizing about 10 s more per new seed and weather)")
        scenarios = _prepare(seeds, {s: list(v) for s, v in periods_of.items()}, out / "scenarios", weather,
                             {}, workers if client is None else 1, warmup_days, plant, stop)
        _tell(progress, f"scenarios ready in {time.monotonic() - t_prep:.0f} s")
        for case, period, s, key, d, identity in planned:
            stop.check()
            done, why = _completed(case, period, seed_dir(out, s, seeds), s, weather, key, plant,
                                   scenario=scenarios[(period, s)])
            if done:
                rows.append(done)
            else:
                todo.append((case, period, s, key, d, _why_redone(d, why, identity), identity))
        bar = _Progress(len(todo), len(rows), enabled=progress)
        identify_of = {}
        for case, period, s, *_ in todo:
            if _wants_identification(case):
                identify_of.setdefault(s, {})[period] = None
        if identify_of:  # the fits then sit in their caches for the workers, which only read them
            t_prep = time.monotonic()
            _tell(progress, f"the MPC's plant model for {sum(len(v) for v in identify_of.values())} window(s): "
                            "identified or read from the cache (a 7-day run each when new)", bar)
            _prepare(seeds, {s: list(v) for s, v in identify_of.items()}, out / "scenarios", weather,
                     {s: list(v) for s, v in identify_of.items()}, workers if client is None else 1,
                     warmup_days, plant, stop)
            _tell(progress, f"the MPC's plant models ready in {time.monotonic() - t_prep:.0f} s", bar)
        if plant == "modelica" and todo and client is None:
            # One compile (minutes) here, not one per worker racing for the cache.
            from . import modelica_plant

            modelica_plant.build()
        stop.check()
        token = f"{os.getpid()}-{time.time_ns()}"
        specs = [{"case": asdict(case), "period": period, "out": str(seed_dir(out, s, seeds)), "seed": s,
                  "scenario": str(scenarios[(period, s)]), "weather": weather,
                  "key": key, "dir": str(d), "note": note, "plant": plant, "warmup_days": warmup_days,
                  "window_hours": window_hours, "identity": identity, "stop_token": token}
                 for case, period, s, key, d, note, identity in todo]
        if specs:
            if client is not None:
                rows += _dispatch_dask(specs, client, run_timeout or None, bar, stop)
            else:
                rows += _dispatch_local(specs, workers, run_timeout or None, bar, stop)
    except SweepInterrupted as e:
        rows += e.rows
        done_keys = {r.get("key") for r in rows}
        rows += [dict(_base_row(case, period, s, plant), key=key, dir=str(d), status="interrupted", note="not run")
                 for case, period, s, key, d, *_ in planned if key not in done_keys]
        _link_latest(rows)
        raise SweepInterrupted(_ordered(rows, cases, periods), e.signum) from None
    finally:
        if bar is not None:
            bar.close()
    _link_latest(rows)
    return _ordered(rows, cases, periods)


def _link_latest(rows):
    """``OUT/<period>/<label>`` -> ``<label>-<key>``: a stable name for the run each finished
    row describes (scripts and ``plot-day`` can name it without the key).  A real folder of
    that name (a layout of older versions) is left alone."""
    for r in rows:
        if r.get("status") != "ok" or not r.get("dir"):
            continue
        d = Path(r["dir"])
        link = d.parent / d.name.rsplit("-", 1)[0]
        if link.exists() and not link.is_symlink():
            continue
        tmp = link.with_name(f".{link.name}.{os.getpid()}.link")
        with contextlib.suppress(OSError):
            with contextlib.suppress(FileNotFoundError):
                os.unlink(tmp)
            os.symlink(d.name, tmp)
            os.replace(tmp, link)  # atomic: the name always points at a whole run


def _ordered(rows, cases, periods):
    order = {(c.label, p): i for i, (p, c) in enumerate((p, c) for p in periods for c in cases)}
    rows.sort(key=lambda r: (r.get("seed") or 0, order.get((r["label"], r["period"]), len(order))))
    add_coordinates(rows)
    return rows


def _expected_cost(spec):
    """A rank of a run's expected length, only its order used: the MPC's plans make its runs the
    longest, MPC24's (N = 96) longer than MPC12's (CPU per run measured with
    bench/sweep_run_split.py, relative to the reference: rules 1.1-1.2, MPC12 about 1.45,
    MPC24 about 1.55); every other run ranks 1."""
    case = spec.get("case") or {}
    if str(case.get("target", "")).endswith("market_mpc"):
        n = (case.get("settings") or {}).get("N", 96)
        return 1.0 + (n / 96.0 if isinstance(n, (int, float)) and not isinstance(n, bool) else 1.0)
    return 1.0


def _dispatch_local(specs, workers, timeout, bar, stop):
    workers = min(workers or os.cpu_count() or 1, len(specs))
    # Longest first (stable, so the sweep's order stays within a kind of run): the pool's last
    # runs are then short ones, and the core left idle at the end waits least.
    pending, running, rows = sorted(specs, key=_expected_cost, reverse=True), [], []
    stop.workers = running
    try:
        while (pending or running) and stop.signum is None:
            while pending and len(running) < workers and stop.signum is None:
                running.append(_Worker(pending.pop(0), timeout, pdeathsig=True))
            for w in list(running):
                rc = w.poll()
                if rc is not None:
                    running.remove(w)
                    row = w.row(rc)
                    rows.append(row)
                    bar.update(row)
            time.sleep(0.05)
    finally:
        for w in running:  # stopped: the runs going on are lost anyway, end them now
            w.kill()
        for w in running:
            w.proc.wait()
    if stop.signum is not None:
        # A run that wrote its last file just before the stop is finished: keep it.
        rows += [r for r in (w.finished_row() for w in running) if r is not None]
        raise SweepInterrupted(rows, stop.signum)
    return rows


def _dask_client(dask):
    """A distributed.Client for ``dask`` (an address, or a Client given by the caller), or a
    :class:`SettingsError` naming the address when the scheduler cannot be reached."""
    try:
        from distributed import Client
    except ImportError:
        from .. import _optional

        raise SettingsError(_optional.message("distributed", "--dask")) from None
    if isinstance(dask, Client):
        return dask
    try:
        return Client(dask, timeout=DASK_CONNECT_TIMEOUT_S)
    except Exception as e:  # OSError, TimeoutError, ValueError for a malformed address
        raise SettingsError(f"--dask {dask}: cannot connect to the scheduler: {_error_text(e)}") from None


#: Seconds to reach a Dask scheduler before the sweep gives up (before any work).
DASK_CONNECT_TIMEOUT_S = 10
#: Seconds a stopped Dask sweep waits for its workers to confirm that its runs are ended.
DASK_STOP_TIMEOUT_S = 10


def _dispatch_dask(specs, client, timeout, bar, stop):
    rows = []
    futures = {client.submit(run_isolated, s, timeout, pure=False): s for s in specs}
    try:
        while futures:
            if stop.signum is not None:
                raise SweepInterrupted(rows, stop.signum)
            for fut in [f for f in futures if f.done()]:
                spec = futures.pop(fut)
                try:
                    row = fut.result()
                except Exception as e:  # the Dask worker itself died (KilledWorker), cancelled...
                    case = Case(**spec["case"])
                    row = dict(_base_row(case, spec["period"], spec["seed"], spec.get("plant", "c")),
                               key=spec["key"], dir=spec["dir"],
                               status=f"{case.target}: Dask task failed: {_error_text(e)}"[:500])
                rows.append(row)
                bar.update(row)
            time.sleep(0.05)
    finally:
        if futures:
            _stop_dask_runs(client, futures, specs[0]["stop_token"], rows, bar)
    return rows


def _stop_dask_runs(client, futures, token, rows, bar):
    """Cancel the sweep's Dask tasks and end the runs already going on the workers (a cancel
    alone leaves them running, to write their results after the lock is gone); a run that had
    finished by then is kept in ``rows``."""
    client.cancel(list(futures))
    try:
        client.run(stop_tasks, token, wait=True, on_error="ignore")
    except TypeError:  # distributed releases without on_error
        with contextlib.suppress(Exception):
            client.run(stop_tasks, token, wait=True)
    except Exception as e:
        print(f"pyctrl neighborhood sweep: could not confirm that the Dask workers ended their runs: "
              f"{_error_text(e)}", file=sys.stderr)
    for spec in futures.values():
        row = _Worker.finished_row_of(spec)
        if row is not None:
            rows.append(row)
            bar.update(row)


def _tell(progress, text, bar=None):
    """One line on stderr about a phase of the sweep (when ``progress``), through the bar if there is one."""
    if not progress:
        return
    line = f"pyctrl neighborhood sweep: {text}"
    if bar is not None and bar.bar is not None:
        bar.bar.write(line, file=sys.stderr)
    else:
        print(line, file=sys.stderr, flush=True)


class _Progress:
    """Runs done, runs failed and the time left, on one line (tqdm if available)."""

    def __init__(self, total, skipped, enabled=True):
        self.total, self.done, self.failed = total, 0, 0
        self.t0 = time.perf_counter()
        self.bar = None
        if enabled and total:
            try:
                from tqdm import tqdm
                self.bar = tqdm(total=total, unit="run", desc="sweep", dynamic_ncols=True)
                if skipped:
                    self.bar.write(f"{skipped} runs already done in the output directory, not redone")
            except ImportError:
                pass

    def update(self, row):
        self.done += 1
        self.failed += row.get("status") != "ok"
        if self.bar is not None:
            self.bar.set_postfix(failed=self.failed)
            self.bar.update(1)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def _usable(r):
    return r.get("status") == "ok" and all(
        isinstance(r.get(k), (int, float)) and math.isfinite(r[k])
        for k in ("consumption_kwh", "pv_curtailed_kwh", "ohmic_loss_kwh"))


def add_coordinates(rows):
    """Add x, y and their companions (see the module docstring) to each row, against its
    period's and seed's reference: the first finished run of the built-in reference
    (``row["reference"]``), never a row that is only labelled so.

    Columns: ``x`` (per-mode corrected, else at the mean COP, else uncorrected; ``x_basis``
    says which), ``x_uncorrected``, ``x_mean_cop``, ``x_correction`` (x - x_uncorrected),
    ``consumption_corrected_kwh``, ``y`` (the paper's axis, % of the reference's use) and
    ``y_loss_share`` (the same cut as a share of the reference's losses; None when the
    reference lost nothing)."""
    refs = {}
    for r in rows:  # per period and seed: each seed is its own scenario
        if r.get("reference") and _usable(r) and r["consumption_kwh"] > 0:
            refs.setdefault((r["period"], r.get("seed")), r)
    for r in rows:
        ref = refs.get((r["period"], r.get("seed")))
        r["x"] = r["y"] = None
        for k in ("x_uncorrected", "x_mean_cop", "x_correction", "x_basis", "consumption_corrected_kwh",
                  "y_loss_share"):
            r[k] = None
        if ref is None or not _usable(r):
            continue
        use_ref = ref["consumption_kwh"]
        loss_ref = ref["pv_curtailed_kwh"] + ref["ohmic_loss_kwh"]
        loss = r["pv_curtailed_kwh"] + r["ohmic_loss_kwh"]
        per_mode = corrected_consumption(r, ref, per_mode=True)
        mean_cop = corrected_consumption(r, ref, per_mode=False)
        corrected = per_mode if per_mode is not None else mean_cop
        r["consumption_corrected_kwh"] = corrected
        r["x_uncorrected"] = (r["consumption_kwh"] - use_ref) / use_ref
        r["x_mean_cop"] = None if mean_cop is None else (mean_cop - use_ref) / use_ref
        r["x_basis"] = ("corrected per mode" if per_mode is not None else
                        "corrected at the mean COP" if mean_cop is not None else "uncorrected")
        r["x"] = r["x_uncorrected"] if corrected is None else (corrected - use_ref) / use_ref
        r["x_correction"] = r["x"] - r["x_uncorrected"]
        r["y"] = (loss_ref - loss) / use_ref
        r["y_loss_share"] = (loss_ref - loss) / loss_ref if loss_ref > 0 else None
    return rows


def _finite(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and math.isfinite(v)


def corrected_consumption(row, ref, per_mode=None):
    """E_corr of ``row`` against ``ref`` (module docstring), or None when it cannot be had.

    ``per_mode=True``: E_use - (dU_tank - dU_tank(ref)) / cop_dhw - (dU_zone - dU_zone(ref)) /
    cop_floor, each stored heat at the COP of the mode that stores it; None when either run
    lacks the two parts of dU or ``row`` a positive cop_dhw or cop_floor.
    ``per_mode=False``: the single-COP figure E_use - (dU - dU(ref)) / cop_mean; None when
    ``row`` or ``ref`` lacks ``stored_heat_change_kwh`` or ``row`` a positive ``cop_mean``.
    ``per_mode=None`` (default): what x uses, the per-mode figure where it can be had, else
    the single-COP one."""
    if per_mode is None:
        e = corrected_consumption(row, ref, True)
        return e if e is not None else corrected_consumption(row, ref, False)
    if not _finite(row.get("consumption_kwh")):
        return None
    if per_mode:
        parts = [(row.get("stored_heat_change_tanks_kwh"), ref.get("stored_heat_change_tanks_kwh"), row.get("cop_dhw")),
                 (row.get("stored_heat_change_zones_kwh"), ref.get("stored_heat_change_zones_kwh"),
                  row.get("cop_floor"))]
    else:
        parts = [(row.get("stored_heat_change_kwh"), ref.get("stored_heat_change_kwh"), row.get("cop_mean"))]
    if not all(_finite(du) and _finite(du_ref) and _finite(cop) and cop > 0 for du, du_ref, cop in parts):
        return None
    return row["consumption_kwh"] - sum((du - du_ref) / cop for du, du_ref, cop in parts)


# --------------------------------------------------------------------------- results

#: The files a sweep writes into its output folder beside the run folders: the summary table (CSV and
#: Markdown) and one loss-benefit plot per period (README's quick start names them; a test checks).
SUMMARY_CSV, SUMMARY_MD = "summary.csv", "summary.md"
LOSS_BENEFIT_PNG = "loss_benefit_{period}.png"

SUMMARY_COLUMNS = (("strategy", "period", "seed", "plant", "label", "number", "target", "key") + METRIC_KEYS
                   + tuple(f"mpc_{k}" for k in MPC_ROW_KEYS)
                   + ("consumption_corrected_kwh", "x", "x_uncorrected", "x_mean_cop", "x_correction", "x_basis",
                      "y", "y_loss_share", "status", "note"))
#: What summary.md shows of each row: where it sits (x, y and the loss share, the two readings
#: of the cut), what the stored-heat correction moved x by, and the comfort it did it at.
SUMMARY_SHOWN = ("period", "seed", "label", "consumption_kwh", "pv_curtailed_kwh", "ohmic_loss_kwh",
                 "max_voltage_v", "inverter_trips", "dhw_cold_draws", "dhw_unmet_kwh", "x", "x_uncorrected",
                 "x_correction", "y", "y_loss_share", "status", "note")
#: How summary.md titles a column where the key alone could be misread.
_SHOWN_TITLES = {"x": "x (% of ref. use)", "x_uncorrected": "x uncorrected (% of ref. use)",
                 "x_correction": "stored-heat correction of x (pp)", "y": "y (% of ref. use)",
                 "y_loss_share": "loss cut (% of ref. losses)", "dhw_unmet_kwh": "unmet DHW (kWh below 45 degC)"}


def write_summary(rows, out):
    """summary.csv and summary.md in ``out`` (each written atomically).

    ``note`` says why a run was (re)done: "redone: metrics.json lacks ...", "retried: the
    previous attempt failed (...)", "new run: seed 0 -> 7", or "not run" after a stop.
    summary.md titles y "(% of ref. use)", the paper's axis, and y_loss_share "(% of ref.
    losses)", so that neither reading is taken for the other.
    """
    import csv
    import io
    out = Path(out)
    buf = io.StringIO(newline="")
    w = csv.DictWriter(buf, fieldnames=SUMMARY_COLUMNS, extrasaction="ignore")
    w.writeheader()
    for r in rows:
        w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in SUMMARY_COLUMNS})
    with _atomic.replacing(out / SUMMARY_CSV, "w", newline="") as f:
        f.write(buf.getvalue())
    shown = SUMMARY_SHOWN
    lines = ["| " + " | ".join(_SHOWN_TITLES.get(k, k) for k in shown) + " |", "|" + "---|" * len(shown)]
    for r in rows:
        lines.append("| " + " | ".join(_fmt(r.get(k), k).replace("|", "/") for k in shown) + " |")
    _atomic.write_text(out / SUMMARY_MD, "\n".join(lines) + "\n")


def _fmt(v, key):
    if v is None:
        return ""
    if isinstance(v, float):
        if key in ("x", "x_uncorrected", "x_mean_cop", "y"):
            return f"{100 * v:+.2f} %"
        if key == "y_loss_share":
            return f"{100 * v:+.1f} % of losses"
        if key == "x_correction":
            return f"{100 * v:+.2f} pp"
        return f"{v:.2f}" if math.isfinite(v) else str(v)
    return str(v)


COLOURS = {"Reference": "black", "Clock_DHW": "tab:orange", "VGrid_var": "tab:green", "MPC12": "tab:blue",
           "MPC24": "tab:red"}
#: Marker and size per family: MPC12 and MPC24 often land on the same spot (the same plans over
#: the part of the horizon that matters), so MPC12 is a larger open ring around MPC24's dot and
#: neither hides the other.
#: Markers chosen so that no point hides another where two coincide (issue 25: the reference sat
#: under VGrid_var's points): Clock_DHW and MPC12 are outlines, the filled ones are drawn smaller
#: above larger (MPC24's dot over VGrid_var's diamond), and the built-in reference is a black cross
#: above all of them.  ZORDERS gives that order; points are never moved.
MARKERS = {"Reference": dict(marker="+", s=170, linewidths=2.0),
           "MPC12": dict(marker="o", s=120, facecolors="none", linewidths=1.6),
           "Clock_DHW": dict(marker="s", s=75, facecolors="none", linewidths=1.6),
           "VGrid_var": dict(marker="D", s=55), "MPC24": dict(marker="o", s=28)}
ZORDERS = {"VGrid_var": 3.0, "MPC24": 3.5, "Clock_DHW": 4.0, "MPC12": 4.0, "Reference": 5.0}


def _marker(strategy, colour):
    m = dict(MARKERS.get(strategy, dict(marker="o", s=60)))
    if m.get("facecolors") == "none":
        m["edgecolors"] = colour
    elif m["marker"] in ("+", "x", "1", "2", "3", "4", "|", "_"):  # line markers: no edge to draw
        m["color"] = colour
    else:
        m.update(color=colour, edgecolor="white")
    return m


def _style(r, colour):
    """The marker keywords and z-order of row ``r``'s point (the built-in reference by its flag)."""
    key = "Reference" if r.get("reference") else r["strategy"]
    if key == "Reference" and not r.get("reference"):
        key = "user"  # a user's controller that happens to be called Reference
    return dict(zorder=ZORDERS.get(key, 3.0), **_marker(key, colour))


#: Offsets (points) tried in turn for a point's label: right, then above, below, left.
_LABEL_OFFSETS = [(6, 4), (6, -10), (-6, 8), (-6, -14), (6, 14), (6, -20), (-6, 18), (-6, -24),
                  (14, 24), (14, -30), (-14, 28), (-14, -34), (20, 34), (20, -40), (-20, 38), (-20, -44),
                  (30, 0), (-30, 0), (30, 48), (30, -54)]


def place_labels(ax, items, fontsize):
    """Annotate ``items`` ([(x, y, text, colour), ...] in data coordinates) so that no label
    covers another or a point: each takes the first offset of :data:`_LABEL_OFFSETS` whose box
    (estimated from the text's length and the font size) overlaps no box placed before it and
    no marker, else the one that overlaps least.  Call it after the limits are final."""
    fig = ax.figure
    fig.canvas.draw()
    px = fig.dpi / 72.0
    points = [ax.transData.transform((x, y)) for x, y, _, _ in items]
    r = 6 * px  # a marker's half-size
    placed = [(x - r, y - r, x + r, y + r) for x, y in points]

    def overlap(a, b):
        w = min(a[2], b[2]) - max(a[0], b[0])
        h = min(a[3], b[3]) - max(a[1], b[1])
        return w * h if w > 0 and h > 0 else 0.0

    frame = ax.get_window_extent()
    inside = (frame.x0, frame.y0, frame.x1, frame.y1)

    def outside(box):  # a label past the axes' edge is clipped or runs over the tick labels
        area = (box[2] - box[0]) * (box[3] - box[1])
        return 10.0 * (area - overlap(box, inside))

    gap = 0.4 * fontsize * px  # labels that only touch read as one ("2" and "8" as "28")

    def padded(b):
        return (b[0] - gap, b[1] - gap, b[2] + gap, b[3] + gap)

    for (x, y, text, colour), (X, Y) in zip(items, points):
        w, h = 0.62 * fontsize * len(text) * px, 1.25 * fontsize * px
        best = None
        for dx, dy in _LABEL_OFFSETS:
            x0 = X + dx * px if dx >= 0 else X + dx * px - w
            box = (x0, Y + dy * px, x0 + w, Y + dy * px + h)
            cost = sum(overlap(padded(box), b) for b in placed) + outside(box)
            if best is None or cost < best[0]:
                best = (cost, dx, dy, box)
            if cost == 0:
                break
        _, dx, dy, box = best
        placed.append(box)
        # A label pushed away from its point gets a hairline back to it, so that it still
        # names one point among its neighbours.
        far = dx * dx + dy * dy > 18 * 18
        ax.annotate(text, (x, y), textcoords="offset points", xytext=(dx, dy), fontsize=fontsize, color=colour,
                    ha="left" if dx >= 0 else "right", va="bottom",
                    arrowprops=dict(arrowstyle="-", lw=0.5, color=colour, shrinkA=0, shrinkB=3) if far else None)


def _loss_share_axis(ax, pts):
    """A right-hand axis of ``ax`` reading y as a share of the reference's losses, when every
    point of ``pts`` has one reference (then y_loss_share = y x E_use(R) / E_loss(R) is the same
    linear map for all); else None, and the points carry their own share as a label."""
    factors = {round(r["y_loss_share"] / r["y"], 9) for r in pts
               if r.get("y_loss_share") is not None and r.get("y") not in (None, 0.0)}
    seeds = {r.get("seed") for r in pts}
    if len(seeds) != 1 or len(factors) != 1:
        return None
    f = factors.pop()
    sec = ax.secondary_yaxis("right", functions=(lambda y: y * f, lambda s: s / f))
    sec.set_ylabel("the same cut as a share of the reference's losses (%)")
    return f


def y_axis_title(pts):
    """The loss-benefit plot's y axis, in the words of what its runs measured: "curtailment +
    ohmic losses", or only "ohmic losses" when no run of the plot curtailed any PV."""
    curtailed = any(_finite(r.get("pv_curtailed_kwh")) and r["pv_curtailed_kwh"] > 0 for r in pts)
    if curtailed:
        return "y: reduction of curtailment + ohmic losses (% of ref. use)"
    return "y: reduction of ohmic losses (% of ref. use; no run curtailed PV)"


def plot(rows, out):
    """One PNG per period, OUT/loss_benefit_<period>.png: left, the loss-benefit space (y on the
    paper's axis, % of the reference's use, on the left; the same cut as a share of the
    reference's losses on the right-hand axis, or beside each point when the rows are of
    several seeds); right, comfort against the net saving: each run's unmet DHW energy (kWh
    below 45 degC), with its cold draws beside it.  No point hides another (:data:`MARKERS`)."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    paths = []
    for period in sorted({r["period"] for r in rows}):
        pts = [r for r in rows if r["period"] == period and r.get("x") is not None]
        if not pts:
            continue
        fig, (ax, cx) = plt.subplots(1, 2, figsize=(12, 5), gridspec_kw={"width_ratios": [1.2, 1]})
        lo = min(0.0, *(100 * r["x"] for r in pts), *(100 * r["y"] for r in pts))
        hi = max(0.5, *(100 * r["x"] for r in pts), *(100 * r["y"] for r in pts))
        pad = 0.05 * (hi - lo)
        ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], color="0.6", lw=1, ls="--", label="status quo")
        one_map = _loss_share_axis(ax, pts)
        seen = set()
        left_labels, right_labels = [], []
        for r in pts:
            colour = "black" if r.get("reference") else COLOURS.get(r["strategy"], "tab:purple")
            if r["strategy"] in COLOURS and not r.get("reference") and r["strategy"] == "Reference":
                colour = "tab:purple"  # a user's controller that happens to be called Reference
            lab = r["strategy"] if r["strategy"] not in seen else None
            seen.add(r["strategy"])
            style = _style(r, colour)
            ax.scatter(100 * r["x"], 100 * r["y"], label=lab, **style)
            text = "" if r.get("number") is None else f"{r['number']:g}"
            if one_map is None and r.get("y_loss_share") is not None and not r.get("reference"):
                text += f" ({100 * r['y_loss_share']:+.0f} % of losses)"
            if text:
                left_labels.append((100 * r["x"], 100 * r["y"], text.strip(), colour))
            unmet = r.get("dhw_unmet_kwh")
            if _finite(unmet):
                cx.scatter(100 * (r["y"] - r["x"]), unmet, **style)
                draws = r.get("dhw_cold_draws")
                right_labels.append((100 * (r["y"] - r["x"]), unmet,
                                     ("" if r.get("number") is None else f"{r['number']:g}: ")
                                     + ("" if draws is None else f"{draws:g} cold"), colour))
        ax.set_xlabel("x: relative increase of electricity use (% of reference use)")
        ax.set_ylabel(y_axis_title(pts))
        ax.set_title(f"Loss-benefit space, {period}")
        ax.grid(alpha=0.3)
        ref = next((r for r in pts if r.get("reference")), None)
        if ref is not None and _finite(ref.get("dhw_unmet_kwh")):
            cx.axhline(ref["dhw_unmet_kwh"], color="black", ls=":", lw=1, label="reference's unmet DHW")
        cx.axvline(0.0, color="0.6", ls="--", lw=1)
        cx.set_xlabel("net saving y - x (% of reference use)")
        cx.set_ylabel("unmet DHW energy (kWh below 45 degC), all dwellings")
        cx.set_title("comfort: lower is better; cold draws beside each point")
        cx.grid(alpha=0.3)
        cx.margins(x=0.14, y=0.08)  # room for the labels of the outermost points
        # One legend for both panels, below them: a legend box inside an axes can cover a point.
        handles, names = ax.get_legend_handles_labels()
        more = cx.get_legend_handles_labels()
        fig.legend(handles + more[0], names + more[1], loc="lower center", ncol=len(names) + len(more[1]),
                   fontsize=8, frameon=False)
        fig.tight_layout(rect=(0, 0.05, 1, 1))
        place_labels(ax, left_labels, 8)
        place_labels(cx, right_labels, 7)
        path = Path(out) / LOSS_BENEFIT_PNG.format(period=period)
        try:
            _atomic.savefig(fig, path, dpi=110)
        finally:
            plt.close(fig)
        paths.append(path)
    return paths
