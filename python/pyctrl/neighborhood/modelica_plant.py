# SPDX-License-Identifier: BSD-3-Clause
"""The neighbourhood in OpenModelica: PyCtrl.Examples.Neighbourhood.CaseStudy as a second plant.

``run_case(target, settings, period, DIR, ...)`` does what :func:`pyctrl.neighborhood.run.run_case`
does with the C plant (same scenario folder, same controller targets, same metrics.json,
timeseries.npz and run.json), but simulates the Modelica twin of the plant in omc, with the
controller called through ``PyCtrl.Blocks.SampledController``.  ``pyctrl neighborhood run
--plant modelica`` calls it.

Compiling the 33 dwellings takes minutes, so :func:`build` compiles once into a cache folder
(:func:`cache_dir`) keyed by the Modelica sources and the omc version, and every run reuses the executable: the
scenario folder, the controller's target and settings, the start and stop times and the
tolerance are run-time values (``-overrideFile``).  omc splits override values at commas, so the
controller is given through :class:`Configured`, a target whose only setting names a JSON file
holding the real target and settings.

The result keeps, at every sample, omc's row after the event (as pyctrl-sim records the row
after the exchange); its columns carry the C plant's output names, so
:func:`pyctrl.neighborhood.metrics.compute` reads either plant's result.
"""
import fcntl
import hashlib
import json
import os
import re
import shutil
import subprocess
import tempfile
import time
from pathlib import Path

import numpy as np

from .. import _atomic, _omc
from ..errors import SettingsError, SimulationError
from . import interface
from . import metrics as _metrics

MODEL = "PyCtrl.Examples.Neighbourhood.CaseStudy"
PREFIX = "CaseStudy"
SAMPLE_PERIOD_S = 60.0
#: Integrator: IDA with its sparse linear solver (the DASSL default factors a dense 600 x 600
#: matrix after each of the thousands of events).
SOLVER = "ida"
#: s, IDA's first step after each event (flag -initialStepSize).  IDA restarts at every event,
#: i.e. every 60 s, and by itself starts each time from a step of milliseconds, taking 14 steps
#: and as many Jacobians per minute; from 20 s it takes 3 (the C plant's CVODE takes 3.5), and
#: its error control still rejects a first step that is too long.
INITIAL_STEP_S = 20.0
CACHE_ENV = "PYCTRL_CACHE_DIR"
#: The C plant's per-dwelling outputs (result columns NAME[k]) besides the measurements.
DWELLING_OUTPUTS = ("COP", "Q_hp", "T_cond", "T_zone")
#: C state columns NAME[k] the metrics read (the stored heat), and the twin's variables.
DWELLING_STATES = {"T_mass": "dw[{k}].zone.T_mass", "T_slab": "dw[{k}].zone.T_slab"}
#: Its neighbourhood outputs (running totals and the feeder now).
PLANT_OUTPUTS = ("hp_kwh", "household_kwh", "consumption_kwh", "pv_produced_kwh", "pv_curtailed_kwh",
                 "ohmic_loss_kwh", "import_kwh", "export_kwh", "self_consumption_head", "dhw_cold_draws",
                 "zone_deficit_kh", "max_voltage_v", "inverter_trips", "tank_heat_kwh", "draw_kwh",
                 "tank_loss_kwh", "tank_energy_kwh", "fh_heat_kwh", "zone_gain_kwh", "zone_loss_kwh",
                 "zone_energy_kwh", "P_loss", "P_head", "V_max")


def package_dir():
    """The folder of PyCtrl's package.mo (PYCTRL_MODELICA_DIR, else the installed copy)."""
    from .._paths import modelica_package

    try:
        return modelica_package().parent
    except FileNotFoundError as e:
        raise SimulationError(str(e)) from None


def result_names(n=interface.N_DWELLINGS):
    """The columns a run keeps: the C plant's names (time, T_out, measurements, outputs, metrics)."""
    names = list(interface.measurement_names(n))
    for q in DWELLING_OUTPUTS + tuple(DWELLING_STATES):
        names += [f"{q}[{k}]" for k in range(1, n + 1)]
    return names + list(PLANT_OUTPUTS)


def _twin_name(name):
    """The CaseStudy variable of a result column (the same name but for the C states)."""
    m = re.fullmatch(r"(\w+)\[(\d+)\]", name)
    if m and m.group(1) in DWELLING_STATES:
        return DWELLING_STATES[m.group(1)].format(k=m.group(2))
    return name


#: What CaseStudy is compiled from, in the package: a change elsewhere (another example)
#: keeps the compiled model.
SOURCES = ("package.mo", "package.order", "Controller.mo", "exchange.mo", "Blocks", "Interfaces",
           "Examples/package.mo", "Examples/Neighbourhood", "Resources/Include")


def _hash_sources(h, package):
    files = []
    for name in SOURCES:
        p = Path(package) / name
        files += sorted(p.rglob("*")) if p.is_dir() else [p]
    for p in files:
        if p.is_file():
            h.update(str(p.relative_to(package)).encode())
            h.update(p.read_bytes())
    return h


def sources_sha256():
    """SHA-256 of the Modelica sources CaseStudy is compiled from (:data:`SOURCES`): part of a
    run's identity, so that a changed model never reuses an earlier model's result."""
    return _hash_sources(hashlib.sha256(), package_dir()).hexdigest()


def _sources_key(package, omc):
    h = _hash_sources(hashlib.sha256(), package)
    h.update(str(omc).encode())
    try:
        h.update(subprocess.run([str(omc), "--version"], capture_output=True, text=True, timeout=60).stdout.encode())
    except (OSError, subprocess.SubprocessError):
        pass
    return h.hexdigest()[:16]


def cache_dir():
    """Where compiled models are kept, beside the PV sizing cache: ``$PYCTRL_CACHE_DIR/omc``,
    else ``$XDG_CACHE_HOME/pyctrl/omc``, else ``~/.cache/pyctrl/omc``."""
    given = os.environ.get(CACHE_ENV, "").strip()
    if given:
        return Path(given).expanduser() / "omc"
    xdg = os.environ.get("XDG_CACHE_HOME", "").strip()
    return (Path(xdg) if xdg else Path.home() / ".cache") / "pyctrl" / "omc"


def find_omc():
    """omc, or a SimulationError saying where it was looked for."""
    omc = _omc.find_omc()
    if omc is None:
        raise SimulationError(_omc.not_found_message())
    return omc


def build(omc=None, folder=None, timeout=3600):
    """Compile CaseStudy (once per source and omc version) and return ``(executable, times)``.

    ``folder``: where to build (default: a folder of :func:`cache_dir` named by the sources'
    hash, reused when it holds the executable).  ``times``: ``{"build_s": wall time of the
    build}``, empty when reused.  A failed build is a :class:`~pyctrl.errors.SimulationError`
    with omc's output.
    """
    omc = Path(omc) if omc else find_omc()
    package = package_dir()
    folder = Path(folder) if folder else cache_dir() / f"neighbourhood-{_sources_key(package, omc)}"
    exe = folder / PREFIX
    if exe.is_file() and (folder / f"{PREFIX}_init.xml").is_file():
        return exe, {}
    folder.mkdir(parents=True, exist_ok=True)
    with open(folder / ".build.lock", "w") as lock:
        # Runs that start together (parallel `run --plant modelica`, a sweep's Dask workers on one
        # machine): one compiles, the others wait for it and take its executable.
        fcntl.flock(lock, fcntl.LOCK_EX)
        if exe.is_file() and (folder / f"{PREFIX}_init.xml").is_file():
            return exe, {}
        return _compile(omc, package, folder, timeout)


def _compile(omc, package, folder, timeout):
    exe = folder / PREFIX
    # Built in a temporary folder beside it and renamed: a build killed halfway leaves no
    # executable that a later run would take for a good one.
    tmp = Path(tempfile.mkdtemp(prefix=".build-", dir=folder))
    # The colored numerical Jacobian needs its sparsity pattern from omc; without it IDA
    # takes a dense numerical one, 600 residuals per Jacobian (most of the run time).
    script = (f'setCommandLineOptions("--generateDynamicJacobian=numeric"); getErrorString();\n'
              f'loadModel(Modelica, {{"4.1.0"}}); getErrorString();\n'
              f'loadFile("{package / "package.mo"}"); getErrorString();\n'
              f'buildModel({MODEL}, tolerance=1e-6, method="{SOLVER}", fileNamePrefix="{PREFIX}", '
              f'outputFormat="mat"); getErrorString();\n')
    t0 = time.perf_counter()
    try:
        out = _omc.run_script(omc, script, tmp, timeout=timeout, name="build.mos")
    except _omc.OmcError as e:
        shutil.rmtree(tmp, ignore_errors=True)
        raise SimulationError(str(e)) from None
    if not (tmp / PREFIX).is_file():
        shutil.rmtree(tmp, ignore_errors=True)
        raise SimulationError(f"omc could not build {MODEL}:\n{out[-4000:]}")
    times = {"build_s": time.perf_counter() - t0}
    # What the executable reads when it runs (the sparsity pattern is a .bin file); the
    # generated C and objects (30 MB) are not kept.
    # The executable last: it is what marks a finished build.
    for f in sorted(tmp.iterdir(), key=lambda f: f.name == PREFIX):
        if f.is_file() and (f.name == PREFIX or f.name.startswith(PREFIX + "_")) and \
                f.suffix in ("", ".xml", ".json", ".bin"):
            os.replace(f, folder / f.name)
    shutil.rmtree(tmp, ignore_errors=True)
    return exe, times


class Configured:
    """A controller given by a JSON file: ``{"target": ..., "settings": {...}}`` (setting ``file``).

    How a run passes any target and settings to the compiled model through one string that
    has no comma (omc splits ``-override`` values at commas).  It builds the target with the
    settings and hands every call on to it.
    """

    SETTINGS = ("file",)

    def __init__(self, file=None, **unknown):
        from ..targets import resolve

        if unknown or not isinstance(file, str):
            raise SettingsError("Configured: the only setting is 'file', the path of a JSON file "
                                "{\"target\": ..., \"settings\": {...}}")
        try:
            spec = json.loads(Path(file).read_text(encoding="utf-8"))
        except (OSError, ValueError) as e:
            raise SettingsError(f"Configured: cannot read {file}: {e}") from None
        if not isinstance(spec, dict) or not isinstance(spec.get("target"), str):
            raise SettingsError(f"Configured: {file} holds no object with a \"target\" string")
        settings = spec.get("settings") or {}
        self.inner = resolve(spec["target"])(**settings)
        self.inputs = getattr(self.inner, "inputs", None)
        self.outputs = getattr(self.inner, "outputs", None)

    def exchange(self, t, u):
        return self.inner.exchange(t, u)

    def close(self):
        close = getattr(self.inner, "close", None)
        if close is not None:
            close()


def _modelica_string(text):
    if any(c in text for c in ',"\n'):
        raise SettingsError(f"{text!r}: a comma, quote or newline cannot pass through omc's -overrideFile")
    return text


# "|   0.544s [  0.2%] initialization" (the timer lines of the STATISTICS block)
_STAT = re.compile(r"\|\s+([0-9.]+(?:e[+-]?[0-9]+)?)s\s+(?:\[\s*[0-9.]+%\]\s+)?([A-Za-z][^|\[\]]*?)\s*$")


def log_stats(text):
    """The timers of ``-lv=LOG_STATS`` (s), by name: "initialization", "steps", "simulation", ..."""
    out = {}
    for line in text.splitlines():
        m = _STAT.search(line)
        if m:
            out[m.group(2)] = float(m.group(1))
    return out


def simulate(exe, scenario, target, settings, start, stop, workdir, rtol=1e-6, interval=SAMPLE_PERIOD_S,
             timeout=7200, keep=None, params=None, keep_mat=False):
    """Run the compiled CaseStudy once; returns ``(Result, stats)``.

    ``scenario`` the scenario folder; ``target``/``settings`` the controller (settings a dict);
    ``start``/``stop`` in s; ``keep`` the result columns (default :func:`result_names`).
    ``params``: plant parameters by their C names ({"V_trip": 245.0}), set in the record ``par``.
    ``keep_mat``: leave omc's result file (workdir/CaseStudy_res.mat) in place.
    ``stats``: wall time and the ``-lv=LOG_STATS`` timers.  A failed run is a
    :class:`~pyctrl.errors.SimulationError` with omc's messages.
    """
    from ..simulate import Result

    workdir = Path(workdir).resolve()
    workdir.mkdir(parents=True, exist_ok=True)
    spec = workdir / "controller.json"
    _atomic.write_json(spec, {"target": target, "settings": dict(settings or {})})
    overrides = {
        "scenario": _modelica_string(str(Path(scenario).resolve())),
        "con.target": "pyctrl.neighborhood.modelica_plant:Configured",
        "con.settings": '{"file": "%s"}' % _modelica_string(str(spec)),
    }
    for name, value in (params or {}).items():
        overrides[f"par.{name}"] = repr(float(value))
    ofile = workdir / "overrides.txt"
    ofile.write_text("".join(f"{k}={v}\n" for k, v in overrides.items()))
    mat = workdir / f"{PREFIX}_res.mat"
    keep = list(keep or result_names())
    # Only what is kept goes into the result file (all variables are 10^4 columns).
    twin = [_twin_name(n) for n in keep]
    pattern = "|".join(re.escape(n) for n in sorted({re.sub(r"\[\d+\]", "[*]", n) for n in twin}))
    pattern = pattern.replace(r"\[\*\]", r"\[[0-9]+\]")
    args = [f"-overrideFile={ofile}", f"-startTime={float(start)!r}", f"-stopTime={float(stop)!r}",
            f"-stepSize={float(interval)!r}", f"-tolerance={float(rtol)!r}", f"-s={SOLVER}",
            f"-initialStepSize={INITIAL_STEP_S!r}", "-lv=LOG_STATS",
            f"-r={mat}",
            f"-variableFilter=({pattern})"]
    env = _omc.environment(_omc.find_omc() or Path(exe))
    try:
        mat.unlink()  # an earlier run's result must not pass for this one's
    except FileNotFoundError:
        pass
    t0 = time.perf_counter()
    try:
        p = _omc.run_executable(exe, args, cwd=workdir, timeout=timeout, env=env)
    except _omc.OmcError as e:
        raise SimulationError(str(e)) from None
    wall = time.perf_counter() - t0
    text = p.stdout + p.stderr
    (workdir / "omc.log").write_text(text)
    if p.returncode != 0 or not mat.is_file():
        lines = [ln for ln in text.splitlines() if "LOG_STATS" not in ln and "| timer" not in ln]
        raise SimulationError(f"{exe.name} (OpenModelica, {MODEL}) failed with exit status {p.returncode}; "
                              f"log {workdir / 'omc.log'}:\n" + "\n".join(lines[-40:]))
    read = _omc.read_result(mat, twin)
    cols = {name: read[t] for name, t in zip(keep, twin)}
    if not keep_mat:
        mat.unlink()  # tens of MB for three days; the kept columns are returned
    t = cols["time"]
    # the row after the event at each sample (omc writes an event instant twice)
    samples = start + SAMPLE_PERIOD_S * np.arange(int(np.floor((stop - start) / SAMPLE_PERIOD_S + 1e-9)) + 1)
    last = np.searchsorted(t, samples + 1e-6 * (1.0 + abs(stop)), side="right") - 1
    if np.any(last < 0) or np.any(np.abs(t[last] - samples) > 1e-6 * (1.0 + abs(stop))):
        raise SimulationError(f"{mat}: the result lacks some sample times (expected every "
                              f"{SAMPLE_PERIOD_S:g} s from {start:g} to {stop:g} s)")
    data = np.column_stack([cols[n][last] for n in keep])
    stats = {"wall_s": wall, "solver": SOLVER, **{f"omc_{k}": v for k, v in log_stats(text).items()}}
    return Result(keep, data, stats), stats


def check_supported(target, sample_period=SAMPLE_PERIOD_S, strategy=None):
    """A :class:`~pyctrl.errors.SettingsError` naming ``strategy`` (default the target) when
    the Modelica plant cannot run it: a C controller of pyctrl-sim (``native:*``), which
    CaseStudy has no counterpart of, or a controller period other than its
    :data:`SAMPLE_PERIOD_S` (the plant's step, fixed in the model)."""
    name = target if strategy is None else strategy
    if str(target).startswith("native:"):
        raise SettingsError(f"strategy {name!r} ({target}) is a C controller of pyctrl-sim, which the Modelica "
                            "plant does not have; it runs Python controllers only (the reference as its "
                            "Python rule, pyctrl.controllers.reference:Reference)")
    try:
        ok = float(sample_period) == SAMPLE_PERIOD_S
    except (TypeError, ValueError):
        ok = False
    if not ok:
        raise SettingsError(f"strategy {name!r}: the Modelica plant calls its controller every "
                            f"{SAMPLE_PERIOD_S:g} s, got sample period {sample_period!r}")


def run_identity(target, settings, period, seed=0, weather=None, rtol=1e-6, sample_period=SAMPLE_PERIOD_S,
                 warmup_days=None, stop_time=None):
    """:func:`pyctrl.neighborhood.run.run_identity` of a run on this plant: the Python target
    (never the native one), ``"plant": "modelica"``, the model's :func:`sources_sha256`, and
    ``"stop_time"`` when the run ends before the period does, so that no key of it equals a C
    plant's, another model's or a whole run's."""
    from . import run as _run

    warmup_days = _run.DEFAULT_WARMUP_DAYS if warmup_days is None else warmup_days
    identity = _run.run_identity(target, settings, period, seed, weather, False, rtol, sample_period, warmup_days)
    identity["plant"] = "modelica"
    del identity["integrator"]  # omc's own solver integrates this plant
    identity["modelica_sources_sha256"] = sources_sha256()
    if stop_time is not None:
        identity["stop_time"] = float(stop_time)
    return identity


def _ensure_profiles_csv(scen_dir):
    """The scenario's profiles.csv, which the model's table reader needs: written from the
    folder's other format by :func:`pyctrl.neighborhood.scenario.ensure_csv` where that exists."""
    if (Path(scen_dir) / "profiles.csv").is_file():
        return
    from . import scenario as _scenario

    ensure_csv = getattr(_scenario, "ensure_csv", None)
    if ensure_csv is None:
        raise SettingsError(f"scenario folder {scen_dir} has no profiles.csv, which the Modelica plant reads; "
                            "make it again with `pyctrl neighborhood scenario`")
    ensure_csv(scen_dir)
    if not (Path(scen_dir) / "profiles.csv").is_file():
        raise SettingsError(f"scenario folder {scen_dir}: ensure_csv wrote no profiles.csv")


def run_case(target, settings, period, directory, seed=0, scenario_dir=None, weather=None, native=False,
             rtol=1e-6, sample_period=SAMPLE_PERIOD_S, identity=None, warmup_days=None, stop_time=None,
             omc=None, build_folder=None):
    """:func:`pyctrl.neighborhood.run.run_case` with the Modelica plant; returns the metrics dict.

    The same scenario (warm-up included), target resolution (no native controllers:
    ``reference`` is the Python rule, which native:dhw_reference mirrors; a ``native:*``
    target is refused, :func:`check_supported`), MPC identification (on the C plant, so both
    plants' MPC runs get the same fitted model), window and output files; run.json records
    ``"plant": "modelica"`` and the identity carries it (:func:`run_identity`), so the key
    differs from the C plant's.  ``stop_time`` ends the run early (s; default the scenario's
    stop), for tests and quick checks; it is part of the identity.
    """
    from . import run as _run

    check_supported(_run.controller_target(target, False), sample_period, target)
    out = Path(directory)
    out.mkdir(parents=True, exist_ok=True)
    warmup_days = _run.check_warmup(_run.DEFAULT_WARMUP_DAYS if warmup_days is None else warmup_days, period)
    if identity is None:
        identity = run_identity(target, settings, period, seed, weather, rtol, sample_period, warmup_days,
                                stop_time)
    identity = dict(identity, plant="modelica")
    if stop_time is not None:
        identity["stop_time"] = float(stop_time)
    key = _run.run_key(identity)
    window = _run.parse_period(period)
    scen_dir = _run.ensure_scenario(_run.scenario_period(period, warmup_days), seed,
                                    scenario_dir or out / "scenario", weather)
    _ensure_profiles_csv(scen_dir)
    scenario = _run.read_scenario(scen_dir)
    meta = scenario.meta
    resolved = _run.controller_target(target, False)
    settings = dict(settings or {})
    if "scenario" not in settings and _run._wants_scenario(resolved):
        settings["scenario"] = str(scen_dir.resolve())
    mpc_report = fit_record = None
    if _run.identifies(resolved):  # as the C plant's run: the MPC's model fitted to the C plant
        fit_record, fitted = _run.identification_for(period, seed, scen_dir, weather)
        mpc_report = out / "mpc_diagnostics.json"
        settings = {**fitted, "report": str(mpc_report), "report_from": window.start, **settings}
    stop = meta["stop"] if stop_time is None else float(stop_time)
    if not window.start < stop <= meta["stop"]:
        raise SettingsError(f"stop time {stop!r} s is not within the window of period {period!r} "
                            f"({window.start:g} to {meta['stop']:g} s)")
    exe, build_times = build(omc, build_folder)
    t0 = time.perf_counter()
    result, stats = simulate(exe, scen_dir, resolved, settings, meta["start"], stop, out / "omc", rtol)
    wall = time.perf_counter() - t0
    m = _metrics.compute(result, scenario, wall_s=wall, window_start=window.start)
    m.update({"strategy": target, "period": period, "seed": int(seed), "warmup_days": warmup_days,
              "plant": "modelica"})
    if mpc_report is not None:
        m["mpc"], _ = _run._read_json_object(mpc_report)
        record_ident = fit_record
    else:
        record_ident = None
    record = {"key": key, "identity": identity, "strategy": target, "target": resolved,
              "settings": settings, "period": period, "seed": int(seed),
              "scenario": str(scen_dir.resolve()), "scenario_sha256": _run.content_id(meta),
              "start_time": meta["start"], "window_start_time": window.start, "stop_time": stop, "warmup_days": warmup_days,
              "sample_period": float(sample_period), "rtol": rtol, "model": MODEL, "plant": "modelica",
              "executable": str(exe), "stats": dict(stats, **build_times)}
    if record_ident is not None:
        record["identification"] = record_ident
    rows = _metrics.window_rows(result["time"], window.start)
    _atomic.save_npz(out / "timeseries.npz", names=np.array(result.names), data=result.data[rows])
    _atomic.write_json(out / "metrics.json", m)
    _atomic.write_json(out / "run.json", record)
    try:
        os.unlink(out / "error.json")
    except FileNotFoundError:
        pass
    return m


__all__ = ["run_case", "run_identity", "check_supported", "build", "simulate", "Configured", "result_names", "log_stats", "MODEL"]
