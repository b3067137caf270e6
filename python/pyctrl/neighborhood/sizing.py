# SPDX-License-Identifier: BSD-3-Clause
"""Each dwelling's yearly electricity use, taken from the plant itself, for the PV sizing.

The paper sizes every PV system "to cover, on a yearly basis, the total electricity
consumption" of its dwelling.  That use is the household's (appliances and lighting, which
the plant passes through from the profiles unchanged, so the occupants' year gives it
exactly) plus the heat pump's, which only the plant knows: it follows from the zone, the tank,
the draws, the weather and the heat-pump map.  So this module runs the plant
(``pyctrl-sim``'s ``neighborhood``) under the reference controller (``native:dhw_reference``,
the paper's hysteresis) and integrates each dwelling's heat-pump power.

How (the lowest layer that keeps what is needed):

* The plant runs through :func:`pyctrl.simulate` directly, not through the run layer: no
  metrics, no time-series file.  Each run's rows are reduced at once to 33 sums and dropped.
* ``P_hp[k]`` is piecewise constant over each 60 s step (the plant fixes the operating point
  at its instants and the command at the samples), and a row holds the value in force from
  its time on, so ``60 s x sum of the rows`` is the exact energy.  The plant's own integral of
  the neighbourhood's heat-pump electricity (``hp_kwh``) checks that assumption on every run
  (``check`` below: the largest relative difference, about 1e-12 today).
* The PV is left out of the sizing runs (``P_pv_avail = 0``): under the reference the heat
  pump follows the tank temperature only, so its use does not depend on the PV, and the
  sizing result does not depend on the sizing factor.
* A plant run starts from the plant's fixed initial state (tanks at 55 degC, zones at 20 degC);
  each evaluated window is preceded by a warm-up of ``warmup`` days that is simulated but not
  counted.

Two sets of windows (:class:`Window`: warm-up start, start, stop, weight):

``"windows"`` (the default, :func:`representative_windows`)
    :data:`WINDOW_COUNT` windows of :data:`WINDOW_DAYS` days, one in the middle of each equal
    part of the year, each after :data:`WARMUP_DAYS` days of warm-up: about 60 days of plant.
    Scaling their electricity by 365/36 alone is biased and noisy: the plant's initial state
    holds more heat than a running dwelling does (the massive zone starts at 20 degC), which a
    short warm-up does not remove, and three days of taps a month are not a dwelling's year of
    taps.  So (:func:`year_estimate`):

    * floor heating: each window's electricity minus the heat its zone gave up (stored heat at
      the start minus the end, air + mass + slab) at the window's floor-heating COP, weighted by
      the share of minutes the floor heating ran (a zone floating above its set-point in summer
      owes the heat pump nothing), times the window's weight;
    * hot water: the windows' electricity minus the tank's stored-heat change at their DHW COP,
      scaled by the year's tap heat plus standing losses over the windows' (the occupants give
      each dwelling's taps of the whole year exactly).
``"year"`` (:func:`year_windows`)
    every day of the year, in chunks of :data:`CHUNK_DAYS` days, each after a warm-up (the
    first chunk, on January 1, starts from the initial state: nothing comes before it), summed
    as they are.  Slow (the whole year); the reference the representative windows are checked
    against (``bench/pv_sizing.py compare``).

The result is cached (:func:`default_cache_dir`, one JSON file per key) under everything that
determines it: the seed, the number of dwellings, the hash of the hourly weather year as read
(its values, site and radiation placement, so an EPW of the synthetic year shares the synthetic
year's entry and an edited file gets its own), the plant (its parameters' values and the
SHA-256 of the ``libpyctrl_sim`` that ran it), the sources of the profile generators (occupants, PV, weather, scenario and this
module), the scenario format, the controller, the tolerance and the windows.  The sizing
factor is not part of it: it only multiplies the result.
"""
import hashlib
import json
import logging
import os
import tempfile
import time
import warnings
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import _atomic

#: Bumped whenever the way the yearly use is computed changes (also invalidates the cache).
SIZING_VERSION = 2
MODEL = "neighborhood"
CONTROLLER = "native:dhw_reference"
RTOL = 1e-6
STEP_S = 60.0
DAY_S = 86400.0
#: Representative windows: days evaluated per month, and the warm-up before each.
WINDOW_DAYS = 3
WARMUP_DAYS = 2
WINDOW_COUNT = 12
#: The whole year: chunk length (days).
CHUNK_DAYS = 15
METHODS = ("windows", "year")
#: Where the cache lives: PYCTRL_CACHE_DIR, else $XDG_CACHE_HOME/pyctrl, else ~/.cache/pyctrl.
CACHE_ENV = "PYCTRL_CACHE_DIR"

log = logging.getLogger(__name__)


@dataclass(frozen=True)
class Window:
    """One plant run: simulated from ``warm_start``, counted over [``start``, ``stop``) s, and
    scaled by ``weight`` to the part of the year it stands for."""

    warm_start: float
    start: float
    stop: float
    weight: float

    def as_list(self):
        return [self.warm_start, self.start, self.stop, self.weight]


def representative_windows(days=WINDOW_DAYS, warmup=WARMUP_DAYS, count=WINDOW_COUNT):
    """``count`` windows of ``days`` days, one in the middle of each equal part of the year
    (365/count days, so the weights are equal), each after ``warmup`` days."""
    if not (1 <= int(days) <= 28 and 0 <= int(warmup) <= 10 and 1 <= int(count) <= 73):
        raise ValueError(f"representative windows: days={days} must be 1..28, warmup={warmup} 0..10, "
                         f"count={count} 1..73")
    part = 365.0 / int(count)
    out = []
    for i in range(int(count)):
        s = int(round(i * part + (part - int(days)) / 2.0))
        out.append(Window(max(s - int(warmup), 0) * DAY_S, s * DAY_S, (s + int(days)) * DAY_S, part / int(days)))
    return out


def year_windows(chunk_days=CHUNK_DAYS, warmup=WARMUP_DAYS):
    """Every day of the 365-day year in chunks of ``chunk_days``, each after ``warmup`` days."""
    out = []
    for a in range(0, 365, int(chunk_days)):
        b = min(a + int(chunk_days), 365)
        out.append(Window(max(a - int(warmup), 0) * DAY_S, a * DAY_S, b * DAY_S, 1.0))
    return out


def windows_of(method, windows=None):
    """The windows of a method name ("windows", "year"), or ``windows`` when given ("custom")."""
    if windows is not None:
        return list(windows)
    if method == "windows":
        return representative_windows()
    if method == "year":
        return year_windows()
    from ..errors import SettingsError

    raise SettingsError(f"PV sizing method {method!r} is not one of {', '.join(METHODS)}")


# --------------------------------------------------------------------------- identity

def _sha256_file(path):
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


_plant_id = {}


def plant_identity():
    """The plant as it runs here: model name, every parameter's value, the SHA-256 of the
    ``libpyctrl_sim`` library (any change of the C plant changes it) and of the Python sources
    that make the profiles, and the pyctrl version."""
    from .. import __version__, _paths
    from ..simulate import describe

    lib = Path(_paths.libpyctrl_sim_path())
    st = lib.stat()
    memo = (str(lib.resolve()), st.st_size, st.st_mtime_ns)
    if memo not in _plant_id:
        d = describe(MODEL)
        params = {v["name"]: v.get("start") for v in d["variables"] if v.get("causality") == "parameter"}
        here = Path(__file__).resolve().parent
        sources = hashlib.sha256()
        for name in ("occupancy.py", "pv.py", "_weather.py", "scenario.py", "sizing.py"):
            sources.update(name.encode() + b"\0" + (here / name).read_bytes())
        for name in ("weather.py", "_profiles.py"):  # the weather reader; the writer of the profiles' bytes
            sources.update(name.encode() + b"\0" + (here.parent / name).read_bytes())
        _plant_id[memo] = {"model": MODEL, "parameters": params, "library_sha256": _sha256_file(lib),
                           "generators_sha256": sources.hexdigest(), "pyctrl_version": __version__}
    return _plant_id[memo]


def weather_content_id(w):
    """SHA-256 of the hourly year the profiles are made from (a :class:`._weather.HourlyWeather`):
    its arrays, site and radiation placement.  Two files with the same content (an EPW and the
    synthetic year it was written from) share it; an edited file does not."""
    h = hashlib.sha256()
    for a in (w.T_out, w.ghi, w.dni, w.dhi, w.wind):
        h.update(np.ascontiguousarray(a, dtype="<f8").tobytes())
    h.update(json.dumps([w.latitude, w.longitude, w.tz_hours,
                         float(w.notes.get("radiation_shift_s", 0.0))]).encode())
    return "sha256:" + h.hexdigest()


def identity(ctx, method="windows", windows=None, rtol=RTOL):
    """Everything the yearly use of context ``ctx`` (a :class:`.scenario.Context`) depends on."""
    from .scenario import FORMAT

    windows = windows_of(method, windows)
    return {"sizing_version": SIZING_VERSION, "seed": ctx.seed, "n_dwellings": ctx.n,
            "weather": weather_content_id(ctx.weather),
            "scenario_format": FORMAT, "plant": plant_identity(), "controller": CONTROLLER,
            "rtol": float(rtol), "method": method, "windows": [w.as_list() for w in windows]}


def key_of(ident):
    text = json.dumps(ident, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode("utf-8")).hexdigest()[:20]


def default_cache_dir():
    """``$PYCTRL_CACHE_DIR/sizing``, else ``$XDG_CACHE_HOME/pyctrl/sizing``, else ``~/.cache/pyctrl/sizing``."""
    root = os.environ.get(CACHE_ENV)
    if root:
        return Path(root) / "sizing"
    xdg = os.environ.get("XDG_CACHE_HOME")
    return (Path(xdg) if xdg else Path.home() / ".cache") / "pyctrl" / "sizing"


# --------------------------------------------------------------------------- result

@dataclass
class YearlyUse:
    """The yearly figures per dwelling (kWh) and how they were obtained."""

    hp_kwh: np.ndarray
    household_kwh: np.ndarray
    yield_kwh_per_kwp: float
    method: str
    key: str
    simulated_days: float
    wall_s: float
    check: float                 # largest relative |sum of P_hp rows - plant integral| over the runs
    cached: bool = False
    windows: list = field(default_factory=list)

    @property
    def use_kwh(self):
        return self.hp_kwh + self.household_kwh

    def describe(self):
        """What scenario.json records of the sizing."""
        return {"method": self.method, "controller": CONTROLLER, "cache_key": self.key,
                "sizing_version": SIZING_VERSION, "simulated_days": self.simulated_days,
                "hp_integral_check": self.check, "windows_s": [w.as_list() for w in self.windows]}

    def to_json(self, ident):
        return {"identity": ident, "key": self.key, "hp_kwh": [float(x) for x in self.hp_kwh],
                "household_kwh": [float(x) for x in self.household_kwh],
                "yield_kwh_per_kwp": self.yield_kwh_per_kwp, "method": self.method,
                "simulated_days": self.simulated_days, "wall_s": self.wall_s, "check": self.check}


def _read_cache(path, ident):
    try:
        d = json.loads(Path(path).read_text(encoding="utf-8"))
        if d.get("identity") != ident:
            return None
        return YearlyUse(np.array(d["hp_kwh"], float), np.array(d["household_kwh"], float),
                         float(d["yield_kwh_per_kwp"]), d["method"], d["key"], float(d["simulated_days"]),
                         float(d["wall_s"]), float(d["check"]), cached=True)
    except FileNotFoundError:
        return None
    except (OSError, ValueError, KeyError, TypeError) as e:
        log.warning("PV sizing cache %s is unreadable (%s); computing it again", path, type(e).__name__)
        return None


# --------------------------------------------------------------------------- plant runs

def _params():
    from ..simulate import describe

    return {v["name"]: v.get("start") for v in describe(MODEL)["variables"] if v.get("causality") == "parameter"}


#: Per-dwelling outputs :func:`run_window` reads ({} is the dwelling, 1..n), and the totals.
_PER_DWELLING = ("P_hp[{}]", "Q_hp[{}]", "dhw_cmd[{}]", "T_zone[{}]", "T_mass[{}]", "T_slab[{}]", "E_draw[{}]",
                 "E_tank_loss[{}]") + tuple(f"tank[{{}}].T[{i}]" for i in range(1, 11))
_TOTALS = ("tank_energy_kwh", "hp_kwh")


def _columns(n):
    return [f.format(k) for k in range(1, n + 1) for f in _PER_DWELLING] + list(_TOTALS)


def run_window(ctx, window, folder, rtol=RTOL):
    """Run the plant over one window; returns a dict of per-dwelling arrays over [start, stop):
    ``el_dhw``, ``el_fh`` (heat-pump kWh in each mode), ``q_dhw``, ``q_fh`` (its heat, kWh),
    ``fh_share`` (fraction of the minutes the floor heating ran), ``d_zone``, ``d_tank`` (change
    of the heat stored in zone and tank, kWh), ``draw``, ``tank_loss`` (kWh), ``litres`` (taps,
    l at 45 degC), and the scalar ``hp_integral`` (the plant's own neighbourhood integral)."""
    from ..simulate import simulate
    from .scenario import Scenario, column_names, write

    n = ctx.n
    data = ctx.data(window.warm_start, window.stop, np.zeros(n))
    # Only profiles.bin, the file the C plant reads: the text copy would cost about 0.5 s of CPU
    # per window for no reader.
    write(Scenario(ctx.meta("sizing", window.warm_start, window.stop), column_names(n), data), folder, csv=False)
    del data
    # Only the columns read below (about 600 of the plant's 956): the result is copied once and
    # sliced several times, and its size is what those cost.
    r = simulate(MODEL, CONTROLLER, None, period=STEP_S, start_time=window.warm_start, stop_time=window.stop,
                 rtol=rtol, params={"scenario": str(folder)}, columns=_columns(n))
    t = r.data[:, 0]
    tol = 1e-6 * STEP_S
    counted = (t >= window.start - tol) & (t < window.stop - tol)
    i0 = int(np.argmin(np.abs(t - window.start)))
    i1 = int(np.argmin(np.abs(t - window.stop)))
    index = {name: i for i, name in enumerate(r.names)}

    def block(fmt, rows=counted):
        return r.data[rows][:, [index[fmt.format(k)] for k in range(1, n + 1)]]

    def change(fmt):
        cols = [index[fmt.format(k)] for k in range(1, n + 1)]
        return r.data[i1, cols] - r.data[i0, cols]

    to_kwh = STEP_S / 3.6e6
    p_hp, q_hp = block("P_hp[{}]"), block("Q_hp[{}]")
    dhw = block("dhw_cmd[{}]") >= 0.5
    fh_on = ~dhw & (p_hp > 0)
    par = _params()
    d_zone = (par["C_air"] * change("T_zone[{}]") + par["C_mass"] * change("T_mass[{}]")
              + par["C_slab"] * change("T_slab[{}]")) / 3.6e6
    layers = [f"tank[{{}}].T[{i}]" for i in range(1, 11)]
    d_layers = sum(change(f) for f in layers)
    # The layer capacity from the plant's own stored-heat output (no constant copied here).
    sum_layers = sum(block(f, [i1])[0] - par["T_cold"] for f in layers)
    cap = r["tank_energy_kwh"][i1] / sum_layers.sum()
    rendered = ctx.occupants.render(window.start, window.stop)["dhw"].sum(axis=1)
    e = r["hp_kwh"]
    return {"el_dhw": (p_hp * dhw).sum(axis=0) * to_kwh, "el_fh": (p_hp * ~dhw).sum(axis=0) * to_kwh,
            "q_dhw": (q_hp * dhw).sum(axis=0) * to_kwh, "q_fh": (q_hp * ~dhw).sum(axis=0) * to_kwh,
            "fh_share": fh_on.mean(axis=0), "d_zone": d_zone, "d_tank": cap * d_layers,
            "draw": change("E_draw[{}]"), "tank_loss": change("E_tank_loss[{}]"), "litres": rendered,
            "hp_integral": float(e[i1] - e[i0])}


def year_estimate(parts, windows, litres_year):
    """The yearly heat-pump kWh per dwelling from the windows' figures (see the module docstring).

    Floor heating: each window's electricity, corrected for the zone's stored-heat change at
    the window's floor-heating COP (weighted by the share of minutes it ran: a zone that floats
    above its set-point owes the heat pump nothing), scaled by the window's weight.  Hot water:
    the windows' electricity, corrected for the tank's stored-heat change at their DHW COP,
    scaled by the year's tap heat plus standing losses over the windows' (the taps of the
    whole year are known exactly from the occupants; three days of them per month are not).
    """
    wt = np.array([w.weight for w in windows])[:, None]
    stack = {k: np.array([p[k] for p in parts]) for k in parts[0] if k != "hp_integral"}
    with np.errstate(divide="ignore", invalid="ignore"):
        cop_fh = np.where(stack["el_fh"] > 0, stack["q_fh"] / stack["el_fh"], 0.0)
        cop_dhw = np.where(stack["el_dhw"] > 0, stack["q_dhw"] / stack["el_dhw"], 0.0)
        fh = stack["el_fh"] - np.where(cop_fh > 0, stack["fh_share"] * stack["d_zone"] / cop_fh, 0.0)
        dhw = stack["el_dhw"] - np.where(cop_dhw > 0, stack["d_tank"] / cop_dhw, 0.0)
    fh_year = (wt * np.maximum(fh, 0.0)).sum(axis=0)
    dhw_win = (wt * np.maximum(dhw, 0.0)).sum(axis=0)
    draw_w, loss_w, litres_w = ((wt * stack[k]).sum(axis=0) for k in ("draw", "tank_loss", "litres"))
    with np.errstate(divide="ignore", invalid="ignore"):
        per_litre = np.where(litres_w > 0, draw_w / litres_w, 0.0)
        need_w = draw_w + loss_w
        scale = np.where(need_w > 0, (per_litre * np.asarray(litres_year, float) + loss_w) / need_w, 1.0)
    return fh_year + dhw_win * scale, fh_year, dhw_win * scale


def simulate_use(ctx, method="windows", windows=None, rtol=RTOL, progress=None):
    """Run the plant over the windows and scale to a year: a :class:`YearlyUse` (not cached)."""
    windows = windows_of(method, windows)
    t0 = time.perf_counter()
    parts = []
    check, days = 0.0, 0.0
    with tempfile.TemporaryDirectory(prefix="pyctrl-sizing-") as tmp:
        for i, w in enumerate(windows):
            part = run_window(ctx, w, Path(tmp), rtol)
            parts.append(part)
            days += (w.stop - w.warm_start) / DAY_S
            total = part["el_dhw"].sum() + part["el_fh"].sum()
            if part["hp_integral"] > 0:
                check = max(check, abs(total - part["hp_integral"]) / part["hp_integral"])
            if progress is not None:
                progress(i + 1, len(windows), time.perf_counter() - t0)
    if method == "year":
        # Every day once: the plain sums, no estimate.
        hp = sum(p["el_dhw"] + p["el_fh"] for p in parts)
    else:
        hp, _, _ = year_estimate(parts, windows, ctx.dhw_l45)
    return YearlyUse(hp, np.asarray(ctx.household_kwh, float), ctx.yield_kwh_per_kwp, method, "", days,
                     time.perf_counter() - t0, check, windows=list(windows))


def yearly_use(ctx, method="windows", cache_dir=None, rtol=RTOL, use_cache=True, progress=None, windows=None):
    """The yearly use of the dwellings of ``ctx`` (a :class:`.scenario.Context`), from the cache
    when it holds this key, else simulated (:func:`simulate_use`) and written to the cache.
    ``windows`` (a list of :class:`Window`) replaces the method's own (method "custom").

    A cache folder that cannot be written is no error: the result is returned all the same,
    with a warning.
    """
    if windows is not None:
        method = "custom"
    windows = windows_of(method, windows)
    ident = identity(ctx, method, windows, rtol)
    key = key_of(ident)
    folder = Path(cache_dir) if cache_dir is not None else default_cache_dir()
    path = folder / f"{key}.json"
    if use_cache:
        hit = _read_cache(path, ident)
        if hit is not None:
            hit.windows = list(windows)
            return hit
    log.info("PV sizing: running the plant over %d windows (seed %d); cached in %s", len(windows), ctx.seed, folder)
    result = simulate_use(ctx, method, windows, rtol, progress)
    result.key = key
    if use_cache:
        try:
            folder.mkdir(parents=True, exist_ok=True)
            _atomic.write_json(path, result.to_json(ident))
        except OSError as e:
            warnings.warn(f"PV sizing: cannot write the cache {path} ({e.strerror or e}); the result is not kept",
                          RuntimeWarning, stacklevel=2)
    return result
