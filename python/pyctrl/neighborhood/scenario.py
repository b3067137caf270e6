# SPDX-License-Identifier: BSD-3-Clause
"""The scenario directory: the profiles the neighbourhood plant reads and the controllers predict from.

``write_scenario(DIR, period, seed, weather)`` writes, once:

DIR/scenario.json
    {"format": 1, "period", "start", "stop", "step": 60, "n_dwellings", "seed", "weather",
    "latitude", "longitude", "pv_kwp", "occupant_type", "persons", "annual_household_kwh",
    ...} plus the sizing figures (``pv_yield_kwh_per_kwp``, ``annual_hp_kwh_estimate``,
    ``annual_dhw_l45``) and the column list.
DIR/profiles.csv
    header ``time,T_out,I_sol_s,P_pv_avail[1..N],P_load[1..N],dhw[1..N],T_set[1..N],Q_int[1..N]``,
    one row per 60 s from start to stop - 60, values held over [time, time + 60), written
    with 17 significant digits so C's strtod and Python's float read the same doubles.

The occupants are simulated for the whole year (so the yearly use that sizes each PV system
and the written window come from one realisation); weather is hourly (EPW convention, see
``_weather``) and is interpolated to the middle of each minute.

Sizing (kWp = yearly use / yearly yield per kWp) needs each dwelling's yearly heat-pump use
before the plant has run, so it is estimated here (a choice, written down):

* hot water: the year's tap volume heated from 10 to 45 degC, plus standing losses of the tank
  (1.6 W/K x 35 K, the reference's UA at 55 degC in a 20 degC room), at COP 2.3 (the map's
  value for 50 degC water near 2 degC outdoors);
* space heating: a low-energy dwelling's heat loss coefficient of 100 W/K times the year's
  degree-hours below 15 degC outdoors (gains cover the last 5 K to 20 degC), at a seasonal
  COP of 3.5 for 35 degC floor-heating water.
"""
import json
import os
import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import pv
from ._weather import HOURS, load_weather
from .interface import N_DWELLINGS
from .occupancy import T_COLD, T_TAP, Occupants, TYPES, slot_times
from .periods import parse_period

FORMAT = 1
STEP_S = 60
PER_DWELLING = ("P_pv_avail", "P_load", "dhw", "T_set", "Q_int")
GLOBAL_COLUMNS = ("time", "T_out", "I_sol_s")

WATER_KWH_PER_L_K = 4186.0 / 3.6e6   # 1 litre of water, 1 K
TANK_LOSS_W = 1.6 * 35.0
COP_DHW = 2.3
UA_DWELLING_W_K = 100.0
T_BASE_HEATING = 15.0
SCOP_SPACE = 3.5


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


def estimate_hp_kwh(annual_dhw_l45, weather):
    """Yearly heat-pump electricity per dwelling (kWh) for the PV sizing (see the module docstring)."""
    dhw_heat = np.asarray(annual_dhw_l45) * WATER_KWH_PER_L_K * (T_TAP - T_COLD) + TANK_LOSS_W * HOURS / 1000.0
    degree_hours = np.sum(np.maximum(T_BASE_HEATING - weather.T_out, 0.0))
    space_heat = UA_DWELLING_W_K * degree_hours / 1000.0
    return dhw_heat / COP_DHW + space_heat / SCOP_SPACE


def generate(period="winter", seed=0, weather=None, n_dwellings=N_DWELLINGS):
    """Build the scenario of ``period`` ("winter", "summer" or "START:END") in memory.

    weather: None or "synthetic" for the synthetic year, else an EPW or .mos file.
    """
    per = parse_period(period)
    w = load_weather(weather)
    hourly = pv.hourly(w)
    yield_kwp = pv.annual_yield_kwh_per_kwp(hourly["ac_per_kwp"])
    ghi_slot = pv.hourly_to_steps(w.ghi, slot_times() - 30.0)
    occ = Occupants(seed, n_dwellings, ghi_slot)
    household = occ.annual_household_kwh()
    dhw_l = occ.annual_dhw_litres()
    hp = estimate_hp_kwh(dhw_l, w)
    kwp = pv.size_kwp(household + hp, yield_kwp)

    t = np.arange(per.start, per.stop, STEP_S, dtype=float)
    mid = t + STEP_S / 2.0
    profiles = occ.render(per.start, per.stop)
    ac = pv.hourly_to_steps(hourly["ac_per_kwp"], t)
    columns = [t, w.temperature_at(mid), pv.hourly_to_steps(hourly["south_vertical"], t)]
    blocks = {
        "P_pv_avail": ac[:, None] * kwp[None, :],
        "P_load": profiles["P_load"].T,
        "dhw": profiles["dhw"].T,
        "T_set": profiles["T_set"].T,
        "Q_int": profiles["Q_int"].T,
    }
    data = np.column_stack(columns + [blocks[q] for q in PER_DWELLING])
    h = occ.households
    meta = {
        "format": FORMAT,
        "period": per.name,
        "start": per.start,
        "stop": per.stop,
        "step": STEP_S,
        "n_dwellings": n_dwellings,
        "seed": int(seed),
        "weather": "synthetic" if w.source == "synthetic" else str(Path(w.source).resolve()),
        "latitude": w.latitude,
        "longitude": w.longitude,
        "time_zone_hours": w.tz_hours,
        "pv_kwp": [float(x) for x in kwp],
        "pv_tilt_deg": pv.TILT_DEG,
        "pv_azimuth_deg": pv.AZIMUTH_DEG,
        "pv_inverter_efficiency": pv.INVERTER_EFFICIENCY,
        "pv_yield_kwh_per_kwp": yield_kwp,
        "occupant_type": [int(x) for x in h.occupant_type],
        "occupant_type_names": {str(o.number): o.name for o in TYPES},
        "persons": [int(x) for x in h.persons],
        "annual_household_kwh": [float(x) for x in household],
        "annual_hp_kwh_estimate": [float(x) for x in hp],
        "annual_dhw_l45": [float(x) for x in dhw_l],
        "columns": column_names(n_dwellings),
    }
    return Scenario(meta, column_names(n_dwellings), data)


def _replace(path, write):
    """Write through a temporary file in the same folder, then rename: a reader never sees half a file."""
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=path.name + ".", suffix=".tmp")
    try:
        with os.fdopen(fd, "w", encoding="utf-8", newline="") as fh:
            write(fh)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


def write(scenario, out_dir):
    """Write ``scenario`` into out_dir (created if needed); returns the folder as a Path."""
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)

    def profiles(fh):
        fh.write(",".join(scenario.names) + "\n")
        np.savetxt(fh, scenario.data, fmt="%.17g", delimiter=",")

    _replace(out / "profiles.csv", profiles)
    _replace(out / "scenario.json", lambda fh: fh.write(json.dumps(scenario.meta, indent=1) + "\n"))
    return out


def write_scenario(out_dir, period="winter", seed=0, weather=None, n_dwellings=N_DWELLINGS):
    """Generate the scenario and write it into out_dir; returns the :class:`Scenario`."""
    scenario = generate(period, seed, weather, n_dwellings)
    write(scenario, out_dir)
    return scenario


def read_scenario(directory):
    """Read a scenario folder back: a :class:`Scenario` (meta from scenario.json, profiles.csv)."""
    d = Path(directory)
    try:
        meta = json.loads((d / "scenario.json").read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise FileNotFoundError(f"{d} is not a scenario folder: no scenario.json "
                                "(make one with `pyctrl neighborhood scenario`)") from None
    with open(d / "profiles.csv", encoding="utf-8") as fh:
        names = fh.readline().strip().split(",")
        data = np.loadtxt(fh, delimiter=",", ndmin=2)
    if meta.get("format") != FORMAT:
        raise ValueError(f"{d / 'scenario.json'}: format {meta.get('format')!r}, this pyctrl reads {FORMAT}")
    return Scenario(meta, names, data)
