# SPDX-License-Identifier: BSD-3-Clause
"""The scenario directory: the profiles the neighbourhood plant reads and the controllers predict from.

``write_scenario(DIR, period, seed, weather)`` writes, once:

DIR/scenario.json
    {"format": 1, "period", "start", "stop", "step": 60, "n_dwellings", "seed", "weather",
    "latitude", "longitude", "pv_kwp", "occupant_type", "persons", "annual_household_kwh",
    ...} plus the sizing figures (``pv_sizing``: the method, factor and cache key;
    ``annual_hp_kwh``, ``annual_use_kwh``, ``pv_yield_kwh_per_kwp``, ``pv_use_ratio`` per
    dwelling; ``annual_dhw_l45``) and the column list.
    ``made_by`` (the SHA-256 of the profile generators' sources and of the plant library that
    sized the PV: :func:`made_by`) and ``files`` (the size and SHA-256 of each profiles file,
    written last): what a reader checks before it trusts the folder (:func:`check_folder`).
DIR/profiles.bin and DIR/profiles.csv
    the table with columns
    ``time,T_out,I_sol_s,P_pv_avail[1..N],P_load[1..N],dhw[1..N],T_set[1..N],Q_int[1..N]``,
    one row per 60 s from start to stop - 60, values held over [time, time + 60):
    profiles.bin as doubles (what the C plant reads, a block at a time), profiles.csv as
    text with 17 significant digits (what the Modelica model's tables read; C's strtod and
    Python's float read the same doubles).  The CSV is written for periods of up to
    :data:`CSV_MAX_DAYS` days unless asked otherwise (a year of it is 1 GB);
    :func:`ensure_csv` writes it later from the binary file.  See :mod:`pyctrl._profiles`.

The occupants are simulated for the whole year (so the yearly use that sizes each PV system
and the written window come from one realisation); weather is hourly (EPW convention, see
``_weather``) and is interpolated to the middle of each minute.  A period longer than
:data:`CHUNK_DAYS` is rendered in chunks of that many days from its start (the same chunks
in memory and on disk, so both give the same doubles), which keeps the memory of a year's
scenario at that of a month.

Sizing (the paper's rule, "sized to cover, on a yearly basis, the total electricity
consumption"): kWp = factor x yearly use / yearly yield per kWp, both simulated.  The yearly
use is the household's (the occupants' year, which the plant passes through unchanged) plus
the heat pump's, taken from the plant itself under the reference controller
(:mod:`pyctrl.neighborhood.sizing`, cached); the yield is the year of the AC profile per kWp
that the plant is given as ``P_pv_avail``.  ``factor`` (``pv_factor``, default 1.0) scales
the rule, for the sensitivity of curtailment to oversizing.
"""
import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from .. import _atomic, _profiles
from ..errors import SettingsError
from . import pv
from ._weather import HOURS, load_weather
from .interface import N_DWELLINGS
from .occupancy import Occupants, TYPES, slot_times
from .periods import parse_period

FORMAT = 1
STEP_S = 60
PER_DWELLING = ("P_pv_avail", "P_load", "dhw", "T_set", "Q_int")
GLOBAL_COLUMNS = ("time", "T_out", "I_sol_s")

#: The paper's rule: PV covers the yearly use once.
DEFAULT_PV_FACTOR = 1.0
#: The largest PV sizing factor accepted (the range is (0, PV_FACTOR_MAX]).
PV_FACTOR_MAX = 10.0
#: Longer periods are rendered (and written) in chunks of this many days.
CHUNK_DAYS = 31
#: profiles.csv is written by default for periods up to this long.
CSV_MAX_DAYS = 31


def column_names(n=N_DWELLINGS):
    """The columns of profiles.csv, in order."""
    names = list(GLOBAL_COLUMNS)
    for q in PER_DWELLING:
        names += [f"{q}[{k}]" for k in range(1, n + 1)]
    return names


@dataclass
class Scenario:
    """A generated scenario: ``meta`` (scenario.json's content), ``names`` and ``data`` (rows x columns)."""

    meta: dict
    names: list
    data: np.ndarray

    def __getitem__(self, name):
        return self.data[:, self.names.index(name)]

    def block(self, quantity):
        """The (rows, n) block of a per-dwelling quantity, e.g. "P_load"."""
        n = self.meta["n_dwellings"]
        first = self.names.index(f"{quantity}[1]")
        return self.data[:, first:first + n]


class Context:
    """What every window of one (seed, weather) year shares: the hourly weather, the PV
    profile per kWp and the occupants' year.  Building it is the expensive part of a
    scenario (the occupants' year, pvlib); :mod:`.sizing` renders many windows from one."""

    def __init__(self, seed=0, weather=None, n_dwellings=N_DWELLINGS, radiation_shift="auto"):
        self.seed = int(seed)
        self.n = int(n_dwellings)
        self.weather_arg = weather
        self.weather = w = load_weather(weather, radiation_shift)
        self.hourly = pv.hourly(w)
        ghi_slot = pv.hourly_to_steps(w.ghi, slot_times() - 30.0)
        self.occupants = Occupants(self.seed, self.n, ghi_slot)
        self.household_kwh = self.occupants.annual_household_kwh()
        self.dhw_l45 = self.occupants.annual_dhw_litres()
        # The yield the plant sees: the year of P_pv_avail per kWp at its 60 s steps.
        year = np.arange(0.0, HOURS * 3600.0, STEP_S)
        self.yield_kwh_per_kwp = float(pv.hourly_to_steps(self.hourly["ac_per_kwp"], year).sum()
                                       * STEP_S / 3.6e6)

    def data(self, start, stop, kwp):
        """The profiles table of [start, stop) s for PV sizes ``kwp`` (n,): (rows, columns)."""
        return np.concatenate(list(self.chunks(start, stop, kwp)), axis=0)

    def chunks(self, start, stop, kwp):
        """The table of [start, stop) as consecutive row blocks of at most :data:`CHUNK_DAYS`
        days from ``start`` (one block for a shorter period)."""
        span = CHUNK_DAYS * 86400.0
        if stop - start <= span:
            yield self._render(start, stop, kwp)
            return
        t = float(start)
        while t < stop:
            yield self._render(t, min(t + span, stop), kwp)
            t += span

    def _render(self, start, stop, kwp):
        w = self.weather
        t = np.arange(start, stop, STEP_S, dtype=float)
        mid = t + STEP_S / 2.0
        profiles = self.occupants.render(start, stop)
        ac = pv.hourly_to_steps(self.hourly["ac_per_kwp"], t)
        columns = [t, w.temperature_at(mid), pv.hourly_to_steps(self.hourly["south_vertical"], t)]
        blocks = {
            "P_pv_avail": ac[:, None] * np.asarray(kwp, float)[None, :],
            "P_load": profiles["P_load"].T,
            "dhw": profiles["dhw"].T,
            "T_set": profiles["T_set"].T,
            "Q_int": profiles["Q_int"].T,
        }
        return np.column_stack(columns + [blocks[q] for q in PER_DWELLING])

    def meta(self, name, start, stop):
        """The part of scenario.json that does not depend on the PV sizes."""
        w = self.weather
        h = self.occupants.households
        return {
            "format": FORMAT,
            "period": name,
            "start": float(start),
            "stop": float(stop),
            "step": STEP_S,
            "n_dwellings": self.n,
            "seed": self.seed,
            "weather": "synthetic" if w.source == "synthetic" else str(Path(w.source).resolve()),
            "latitude": w.latitude,
            "longitude": w.longitude,
            "time_zone_hours": w.tz_hours,
            "weather_radiation_shift_s": float(w.notes.get("radiation_shift_s", 0.0)),
            "weather_radiation_centroid_min": _minutes(w.notes.get("radiation_centroid_s")),
            "weather_radiation_centroid_as_read_min": _minutes(w.notes.get("radiation_centroid_as_read_s")),
            "occupant_type": [int(x) for x in h.occupant_type],
            "occupant_type_names": {str(o.number): o.name for o in TYPES},
            "persons": [int(x) for x in h.persons],
            "annual_household_kwh": [float(x) for x in self.household_kwh],
            "annual_dhw_l45": [float(x) for x in self.dhw_l45],
            "columns": column_names(self.n),
        }


def _minutes(seconds):
    """Seconds -> minutes for scenario.json (None when unknown: the synthetic year, no clear day)."""
    return None if seconds is None or not np.isfinite(seconds) else float(seconds) / 60.0


def pv_factor_ok(f):
    """Whether ``f`` (a float) is a PV sizing factor this package accepts: (0, PV_FACTOR_MAX]."""
    return bool(np.isfinite(f) and 0.0 < f <= PV_FACTOR_MAX)


def _check_factor(pv_factor):
    try:
        f = float(pv_factor)
    except (TypeError, ValueError):
        raise SettingsError(f"PV sizing factor {pv_factor!r} is not a number") from None
    if not pv_factor_ok(f):
        raise SettingsError(f"PV sizing factor {pv_factor!r} is outside (0, {PV_FACTOR_MAX:g}]; 1.0 is the paper's rule "
                            "(PV covers the yearly use)")
    return f


def _sized(period, seed, weather, n_dwellings, pv_factor, cache_dir, context):
    """(context, period, kwp, meta) of a scenario: everything but its profiles."""
    from . import sizing

    per = parse_period(period)
    factor = _check_factor(pv_factor)
    ctx = Context(seed, weather, n_dwellings) if context is None else context
    use = sizing.yearly_use(ctx, cache_dir=cache_dir)
    kwp = pv.size_kwp(factor * use.use_kwh, use.yield_kwh_per_kwp)
    meta = ctx.meta(per.name, per.start, per.stop)
    produced = kwp * use.yield_kwh_per_kwp
    meta.update({
        "pv_kwp": [float(x) for x in kwp],
        "pv_tilt_deg": pv.TILT_DEG,
        "pv_azimuth_deg": pv.AZIMUTH_DEG,
        "pv_inverter_efficiency": pv.INVERTER_EFFICIENCY,
        "pv_yield_kwh_per_kwp": use.yield_kwh_per_kwp,
        "pv_sizing": {"factor": factor, **use.describe()},
        "annual_hp_kwh": [float(x) for x in use.hp_kwh],
        "annual_use_kwh": [float(x) for x in use.use_kwh],
        "annual_pv_kwh": [float(x) for x in produced],
        "pv_use_ratio": [float(x) for x in produced / use.use_kwh],
        "pv_use_ratio_total": float(produced.sum() / use.use_kwh.sum()),
    })
    meta["made_by"] = made_by()
    # The household figures are the ones the sizing used (the same occupants' year).
    return ctx, per, kwp, meta


def generate(period="winter", seed=0, weather=None, n_dwellings=N_DWELLINGS, pv_factor=DEFAULT_PV_FACTOR,
             cache_dir=None, context=None):
    """Build the scenario of ``period`` ("winter", "summer" or "START:END") in memory.

    weather: None or "synthetic" for the synthetic year, else an EPW or .mos file.
    pv_factor: kWp = pv_factor x yearly use / yearly yield per kWp (1.0: the paper's rule).
    cache_dir: where the plant's yearly use is cached (default :func:`.sizing.default_cache_dir`).
    context: a :class:`Context` of this (seed, weather, n_dwellings) to reuse (it is built otherwise).
    A long period's table is large (a year: 0.7 GB); :func:`write_scenario` writes one without
    holding it.
    """
    ctx, per, kwp, meta = _sized(period, seed, weather, n_dwellings, pv_factor, cache_dir, context)
    return Scenario(meta, column_names(n_dwellings), ctx.data(per.start, per.stop, kwp))


def made_by():
    """What made a scenario's profiles, as recorded in scenario.json: the SHA-256 of the
    generators' sources and of the plant library whose yearly use sized the PV
    (:func:`.sizing.plant_identity`).  A folder made by other ones is not this code's scenario."""
    from .sizing import plant_identity

    plant = plant_identity()
    return {"generators_sha256": plant["generators_sha256"], "plant_library_sha256": plant["library_sha256"]}


def made_by_change(meta):
    """"" when ``meta`` (scenario.json) was made by this code (:func:`made_by`), else what differs."""
    have, want = meta.get("made_by"), made_by()
    if not isinstance(have, dict):
        return "scenario.json does not record what made it (written by an older pyctrl)"
    what = {"generators_sha256": "profile generators", "plant_library_sha256": "plant library"}
    diff = [f"{what[k]} {str(have.get(k))[:8]} -> {want[k][:8]}" for k in want if have.get(k) != want[k]]
    return ("it was made by other " + ", ".join(diff)) if diff else ""


def check_folder(directory, meta=None):
    """Why the scenario folder cannot be trusted ("" when it can): its profiles files must be
    the ones scenario.json records (size and SHA-256; a damaged, edited or foreign file fails)."""
    d = Path(directory)
    if meta is None:
        try:
            meta = json.loads((d / "scenario.json").read_text(encoding="utf-8"))
        except (OSError, ValueError) as e:
            return f"scenario.json is unreadable ({e})"
    return _profiles.verify(d, meta.get("files") if isinstance(meta, dict) else None)


def content_id(meta):
    """The identity of what a run reads from a scenario: profiles.bin's SHA-256 (the C plant's
    input; profiles.csv is written from it), else profiles.csv's."""
    files = meta.get("files") or {}
    rec = files.get(_profiles.BIN) or files.get(_profiles.CSV) or {}
    return rec.get("sha256")


def _csv_wanted(meta, csv):
    return (meta["stop"] - meta["start"]) <= CSV_MAX_DAYS * 86400.0 if csv is None else bool(csv)


def _write_meta(out, meta):
    # The digests last, from the files as they are on disk: what every later reader checks.
    meta["files"] = {name: _profiles.file_record(out, name) for name in (_profiles.BIN, _profiles.CSV)
                     if (out / name).is_file()}
    _atomic.write_json(out / "scenario.json", meta, indent=1)


def _drop(out, name):
    try:
        os.unlink(out / name)
    except FileNotFoundError:
        pass


def write(scenario, out_dir, csv=None):
    """Write ``scenario`` into out_dir (created if needed); returns the folder as a Path.
    csv: also write profiles.csv (None: for periods up to :data:`CSV_MAX_DAYS` days)."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    want_csv = _csv_wanted(scenario.meta, csv)
    _drop(out, "scenario.json")
    with _profiles.ProfilesWriter(out, scenario.names, csv=want_csv) as w:
        w.append(scenario.data)
    if not want_csv:
        _drop(out, _profiles.CSV)  # a CSV of an earlier scenario must not sit beside this one
    _write_meta(out, scenario.meta)
    return out


def write_scenario(out_dir, period="winter", seed=0, weather=None, n_dwellings=N_DWELLINGS,
                   pv_factor=DEFAULT_PV_FACTOR, cache_dir=None, csv=None, context=None):
    """Generate the scenario (see :func:`generate`) into out_dir, a chunk at a time, so that a
    year needs the memory of a month; returns the :class:`Scenario` as written (its ``data``
    a read-only memory map of profiles.bin)."""
    ctx, per, kwp, meta = _sized(period, seed, weather, n_dwellings, pv_factor, cache_dir, context)
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    want_csv = _csv_wanted(meta, csv)
    # scenario.json last: a folder with it is complete (a reader checks the rows against it).
    _drop(out, "scenario.json")
    with _profiles.ProfilesWriter(out, column_names(n_dwellings), csv=want_csv) as w:
        for block in ctx.chunks(per.start, per.stop, kwp):
            w.append(block)
    if not want_csv:
        _drop(out, _profiles.CSV)
    _write_meta(out, meta)
    return read_scenario(out)


def ensure_csv(directory):
    """Write the folder's profiles.csv from its profiles.bin if it has none (the Modelica
    model's tables read text), and record its digest in scenario.json; returns its path."""
    d = Path(directory)
    had = (d / _profiles.CSV).is_file()
    path = _profiles.ensure_csv(d)
    if not had:
        meta = json.loads((d / "scenario.json").read_text(encoding="utf-8"))
        _write_meta(d, meta)
    return path


def read_scenario(directory):
    """Read a scenario folder back: a :class:`Scenario` (meta from scenario.json, the profiles
    from profiles.bin as a read-only memory map, else from profiles.csv)."""
    d = Path(directory)
    try:
        meta = json.loads((d / "scenario.json").read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise FileNotFoundError(f"{d} is not a scenario folder: no scenario.json "
                                "(make one with `pyctrl neighborhood scenario`)") from None
    if meta.get("format") != FORMAT:
        raise ValueError(f"{d / 'scenario.json'}: format {meta.get('format')!r}, this pyctrl reads {FORMAT}")
    names, data = _profiles.read(d, mmap=True)
    return Scenario(meta, names, data)
