# SPDX-License-Identifier: BSD-3-Clause
"""The neighbourhood's view of the weather: a year of hourly values, taken from ``pyctrl.weather``.

Files are read by :mod:`pyctrl.weather` only (the one Python reader, which agrees with the C
one and refuses EPW missing-value markers); this module resamples a table onto the grid the
scenario generator and pvlib work on, and holds the neighbourhood's synthetic stand-in year.

The grid (the EPW convention): hour h = 1..8760 of a 365-day year.  Temperature and wind
are values at the end of the hour, t = h*3600 s; irradiances are means over the hour
[(h-1)*3600, h*3600).  An hourly EPW table, whose rows sit on that grid, comes through
unchanged; a Buildings ``.mos`` table (rows at t = 0..8759*3600, without EPW's hour 8760)
gives its own row at each hour h < 8760 and, for hour 8760, the value ``pyctrl.weather``
interpolates when the year wraps (its row at t = 0); other steps are interpolated.

Radiation timing (:func:`load_weather`): a file is read by its format's convention first
(hourly means over the hour ending at the time stamp).  When its clear-day radiation centroid
is then more than 15 min from solar noon (:func:`pyctrl.weather.radiation_timing`), and placing
its rows half an hour later or earlier (each mean centred on its own time stamp, the other
common convention) brings it within the limit, that placement is used, with a
:class:`pyctrl.weather.RadiationTimingWarning` saying so; the scenario records the shift.  The
Uccle TMYx 2007-2021 files are such a case: their centroid is 30 min before solar noon as
documented, 0.4 min before it with the rows at their stamps (shift +1800 s).
"""
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import _pvlib
from .. import weather as _w
from ..errors import SettingsError

HOURS = 8760
UCCLE = (50.8, 4.36)  # latitude N, longitude E (the reference's location)
#: The synthetic year's wind speed, m/s (it only enters the PV cell temperature).
SYNTHETIC_WIND = 3.0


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


def hourly(table, source):
    """Resample a :class:`pyctrl.weather.Weather` year onto the hourly grid.

    Parameters
    ----------
    table : pyctrl.weather.Weather
        A table that covers one 365-day year (its period ``n * step``) and has a wind speed.
    source : str
        What it came from (a path, or "synthetic"), kept in the scenario's metadata.

    Raises
    ------
    SettingsError
        If the table does not span a year or has no wind column.
    """
    span = len(table.time) * table.step
    if abs(span - HOURS * 3600.0) > 1.0:
        raise SettingsError(f"weather file {source}: {len(table.time)} rows {table.step:g} s apart cover "
                            f"{span / 86400.0:g} days; the neighbourhood needs one 365-day year (the PV is sized "
                            f"on the yearly yield)")
    if table.wind is None:
        raise SettingsError(f"weather file {source}: no wind speed (EPW field 22, .mos column 17), which the PV "
                            f"cell temperature needs")
    end = np.arange(1, HOURS + 1) * 3600.0
    at_end = table.at(end)
    # at(t) gives the radiation mean of the step centred on t: the hour mean is at mid-hour.
    mid = table.at(end - 1800.0)
    return HourlyWeather(at_end["T_dry"], mid["ghi"], mid["dni"], mid["dhi"], at_end["wind"], table.latitude,
                         table.longitude, table.time_zone, source)


def synthetic_table(latitude=UCCLE[0], longitude=UCCLE[1]):
    """The neighbourhood's deterministic stand-in year for Uccle, as a :class:`pyctrl.weather.Weather`.

    Temperature: annual mean 10.5 degC, amplitude 7 K (coldest 20 January), daily amplitude
    3.5 K peaking at 15:00.  Irradiance: pvlib's Ineichen clear sky with its Linke turbidity
    table, scaled by a daily clear-sky index drawn once from a fixed generator (seed 2011, not
    the scenario seed: the weather does not change with the occupants), mean 0.72, which puts
    the PV yield near the one of the real Uccle year.  DNI/DHI from the Erbs split.  Wind:
    a constant :data:`SYNTHETIC_WIND`.

    It differs from :func:`pyctrl.weather.synthetic` (hourly clouds, temperature noise) on
    purpose: the case study's figures were made with this year, and its days are smooth.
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
    cs = _pvlib.clearsky_ineichen(loc, times, solar_position=sun)
    rng = np.random.default_rng(2011)
    kc_day = np.clip(rng.beta(2.6, 1.0, 365), 0.1, 1.0)
    ghi = cs["ghi"].to_numpy() * np.repeat(kc_day, 24)
    split = pvlib.irradiance.erbs(ghi, sun["zenith"].to_numpy(), _pvlib.day_of_year(times))
    day = hours // 24
    hour_end = (hours + 1) % 24
    T = 10.5 - 7.0 * np.cos(2 * math.pi * (day - 19) / 365.0) \
        + 3.5 * np.cos(2 * math.pi * (hour_end - 15) / 24.0)
    return _w.Weather((hours + 1) * 3600.0, T, ghi, np.nan_to_num(np.asarray(split["dni"], dtype=float)),
                      np.nan_to_num(np.asarray(split["dhi"], dtype=float)), float(latitude), float(longitude), tz,
                      wind=np.full(HOURS, SYNTHETIC_WIND))


def synthetic(latitude=UCCLE[0], longitude=UCCLE[1]):
    """:func:`synthetic_table` on the hourly grid."""
    return hourly(synthetic_table(latitude, longitude), "synthetic")


#: The placements tried when a file's radiation misses the sun (s later than the convention).
CANDIDATE_SHIFTS_S = (1800.0, -1800.0)


def radiation_shift(table, source):
    """(shift in s, timing as read, timing with the shift) for a table, after the module docstring's rule."""
    import warnings

    as_read = _w.radiation_timing(table)
    if not as_read.off:
        return 0.0, as_read, as_read
    tried = [(abs(t.offset_s), s, t) for s in CANDIDATE_SHIFTS_S
             for t in [_w.radiation_timing(table.shifted(s))] if np.isfinite(t.offset_s)]
    best = min(tried, default=None)
    if best is None or best[2].off:
        warnings.warn(f"weather file {source}: {as_read.describe()}; no half-hour placement fixes it, so the file is "
                      f"used as read", _w.RadiationTimingWarning, stacklevel=3)
        return 0.0, as_read, as_read
    _, shift, fixed = best
    warnings.warn(f"weather file {source}: {as_read.describe()}; its radiation is placed {abs(shift) / 60:.0f} min "
                  f"{'later' if shift > 0 else 'earlier'} (each hourly mean centred on its own time stamp), which "
                  f"puts the centroid {abs(fixed.offset_s) / 60:.1f} min from solar noon", _w.RadiationTimingWarning,
                  stacklevel=3)
    return shift, as_read, fixed


def load_weather(path=None, shift="auto"):
    """The one entry point: None/"synthetic" -> :func:`synthetic`, else the file read by ``pyctrl.weather``.

    shift: "auto" (the module docstring's rule) or the seconds by which to place the
    file's radiation later than its format's convention (0: as documented).
    """
    if path is None or str(path) == "synthetic":
        return synthetic()
    p = Path(path)
    if not p.is_file():
        raise SettingsError(f"weather file {p} does not exist" if not p.exists() else f"weather file {p} is not a file")
    table = _w.read(p, check_timing=False)
    if shift == "auto":
        seconds, as_read, used = radiation_shift(table, str(p))
    else:
        seconds = float(shift)
        as_read = _w.radiation_timing(table)
        used = _w.radiation_timing(table.shifted(seconds))
    w = hourly(table.shifted(seconds), str(p))
    w.notes.update({"radiation_shift_s": seconds, "radiation_centroid_as_read_s": as_read.offset_s,
                    "radiation_centroid_s": used.offset_s, "radiation_clear_days": used.clear_days})
    return w
