# SPDX-License-Identifier: BSD-3-Clause
"""Hourly weather for the scenario generator: EPW, Modelica Buildings .mos, or synthetic.

This is a local reader kept behind one function, :func:`load_weather`, so that it can be
swapped for ``pyctrl.weather`` (written by another engineer) without touching the rest of
the scenario code.

Convention (the EPW one): hour h = 1..8760 of a 365-day year.  The temperature and wind
are values at the end of the hour, t = h*3600 s; irradiances are means over the hour
[(h-1)*3600, h*3600).  A .mos file (Buildings' ConvertWeatherData layout) carries the
same data with row time t = h*3600 (plus a copy of hour 1 at t = 0 and without hour 8760).
"""
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..errors import SettingsError

HOURS = 8760
UCCLE = (50.8, 4.36)  # latitude N, longitude E (the reference's location)


@dataclass
class HourlyWeather:
    """One typical year, 8760 hourly values per quantity (see the module docstring)."""

    T_out: np.ndarray   # degC at t = h*3600
    ghi: np.ndarray     # W/m2, mean over hour h
    dni: np.ndarray
    dhi: np.ndarray
    wind: np.ndarray    # m/s at t = h*3600
    latitude: float = UCCLE[0]
    longitude: float = UCCLE[1]
    tz_hours: float = 1.0  # local standard time = UTC + tz_hours (EPW "time zone")
    source: str = "synthetic"
    notes: dict = field(default_factory=dict)

    def temperature_at(self, t):
        """Outdoor temperature at times t (s), linear between the hourly points, periodic in the year."""
        hours_t = np.arange(0, HOURS + 1) * 3600.0
        values = np.concatenate(([self.T_out[-1]], self.T_out))  # t=0 is the year's last point
        return np.interp(np.mod(t, HOURS * 3600.0), hours_t, values)


def _check(path, n, what):
    if n < HOURS:
        raise SettingsError(f"weather file {path}: found {n} hourly rows of {what}, expected {HOURS}")


def read_epw(path):
    """Read an EnergyPlus weather file into :class:`HourlyWeather`."""
    path = Path(path)
    lines = path.read_text(encoding="utf-8", errors="replace").splitlines()
    if not lines or not lines[0].startswith("LOCATION"):
        raise SettingsError(f"weather file {path}: first line is not an EPW LOCATION line")
    loc = lines[0].split(",")
    try:
        lat, lon, tz = float(loc[6]), float(loc[7]), float(loc[8])
    except (IndexError, ValueError):
        raise SettingsError(f"weather file {path}: cannot read latitude/longitude/time zone from "
                            f"{lines[0][:120]!r}") from None
    rows = []
    for number, line in enumerate(lines[8:], start=9):
        if not line.strip():
            continue
        f = line.split(",")
        try:
            # fields: 6 dry bulb, 13 GHI, 14 DNI, 15 DHI, 21 wind speed
            rows.append((float(f[6]), float(f[13]), float(f[14]), float(f[15]), float(f[21])))
        except (IndexError, ValueError):
            raise SettingsError(f"weather file {path}, line {number}: not an EPW data row") from None
    _check(path, len(rows), "data")
    a = np.array(rows[:HOURS])
    return HourlyWeather(a[:, 0], a[:, 1], a[:, 2], a[:, 3], a[:, 4], lat, lon, tz, str(path))


def read_mos(path):
    """Read a Modelica Buildings/IDEAS .mos weather table into :class:`HourlyWeather`."""
    path = Path(path)
    lat, lon, tz = UCCLE[0], UCCLE[1], 1.0
    rows = []
    with open(path, encoding="utf-8", errors="replace") as fh:
        for number, line in enumerate(fh, start=1):
            s = line.strip()
            if not s:
                continue
            if s.startswith("#LOCATION"):
                loc = s.split(",")
                try:
                    lat, lon, tz = float(loc[6]), float(loc[7]), float(loc[8])
                except (IndexError, ValueError):
                    pass
                continue
            if s[0] in "#d":  # comments and the "double tab1(8760,30)" line
                continue
            f = s.split()
            try:
                # columns: 1 time, 2 dry bulb, 9 GHI, 10 DNI, 11 DHI, 17 wind speed
                rows.append((float(f[0]), float(f[1]), float(f[8]), float(f[9]), float(f[10]), float(f[16])))
            except (IndexError, ValueError):
                raise SettingsError(f"weather file {path}, line {number}: not a .mos data row") from None
    a = np.array(rows)
    if a.ndim != 2 or len(a) < HOURS - 1:
        raise SettingsError(f"weather file {path}: found {len(a)} rows, expected about {HOURS}")
    hour = np.rint(a[:, 0] / 3600.0).astype(int)
    table = np.full((HOURS, 5), np.nan)
    keep = (hour >= 1) & (hour <= HOURS)
    table[hour[keep] - 1] = a[keep, 1:]
    if np.isnan(table[-1]).all():  # Buildings drops hour 8760: the year wraps, repeat hour 8759
        table[-1] = table[-2]
    if np.isnan(table).any():
        raise SettingsError(f"weather file {path}: hours missing (expected rows at t = 3600..{HOURS * 3600} s)")
    return HourlyWeather(table[:, 0], table[:, 1], table[:, 2], table[:, 3], table[:, 4], lat, lon, tz, str(path))


def synthetic(latitude=UCCLE[0], longitude=UCCLE[1]):
    """A deterministic stand-in year for Uccle: smooth temperatures and clear sky dimmed by clouds.

    Temperature: annual mean 10.5 degC, amplitude 7 K (coldest 20 January), daily amplitude
    3.5 K peaking at 15:00.  Irradiance: pvlib's Ineichen clear sky with its Linke turbidity
    table, scaled by a daily clear-sky index drawn once from a fixed generator (seed 2011, not
    the scenario seed: the weather does not change with the occupants), mean 0.72, which puts
    the PV yield near the one of the real Uccle year.  DNI/DHI from the Erbs split.
    """
    import pandas as pd
    import pvlib

    tz = 1.0
    hours = np.arange(HOURS)
    # Irradiance values are hour means; evaluate the sky at mid-hour.
    times = pd.Timestamp("2011-01-01") + pd.to_timedelta(hours * 3600 + 1800 - tz * 3600, unit="s")
    times = pd.DatetimeIndex(times).tz_localize("UTC")
    loc = pvlib.location.Location(latitude, longitude, tz="UTC")
    sun = loc.get_solarposition(times)
    cs = loc.get_clearsky(times, model="ineichen", solar_position=sun)
    rng = np.random.default_rng(2011)
    kc_day = np.clip(rng.beta(2.6, 1.0, 365), 0.1, 1.0)
    ghi = cs["ghi"].to_numpy() * np.repeat(kc_day, 24)
    split = pvlib.irradiance.erbs(ghi, sun["zenith"].to_numpy(), times)
    day = hours // 24
    hour_end = (hours + 1) % 24
    T = 10.5 - 7.0 * np.cos(2 * math.pi * (day - 19) / 365.0) \
        + 3.5 * np.cos(2 * math.pi * (hour_end - 15) / 24.0)
    return HourlyWeather(T, ghi, np.nan_to_num(split["dni"].to_numpy()), np.nan_to_num(split["dhi"].to_numpy()),
                         np.full(HOURS, 3.0), latitude, longitude, tz, "synthetic")


def load_weather(path=None):
    """The one entry point: None/"synthetic" -> :func:`synthetic`, else read the file by its suffix."""
    if path is None or str(path) == "synthetic":
        return synthetic()
    p = Path(path)
    if not p.is_file():
        raise SettingsError(f"weather file {p} does not exist")
    suffix = p.suffix.lower()
    if suffix == ".epw":
        return read_epw(p)
    if suffix in (".mos", ".txt"):
        return read_mos(p)
    raise SettingsError(f"weather file {p}: unknown format {suffix!r} (expected .epw or .mos)")
