# SPDX-License-Identifier: BSD-3-Clause
"""Weather for the building models: EPW and Modelica TMY3 ``.mos`` readers, a seeded
synthetic year, and a ``.mos`` writer that ``pyctrl-sim``'s C reader reads.

The conventions are those of ``csrc/models/weather.h`` (tests check that both agree):

- Row ``k`` of a table is at ``t_k = t_0 + k*step`` seconds from January 1, 00:00 local
  standard time.  EPW hour ``h`` (1..24) of day ``n`` is at ``(n-1)*86400 + h*3600``;
  ``.mos`` rows carry their time in column 1.
- Temperature is a value at ``t_k``; radiation is the mean over the step ending at ``t_k``
  and so is placed at ``t_k - step/2``.
- Linear interpolation between rows; the table repeats with period ``n*step`` (a year for
  EPW and TMY3 files).

These are the documented conventions of both formats: EPW and TMY3 radiation is the energy
"received during the 60-minute period ending at the timestamp" (TMY3 User's Manual, NREL/TP-581-43156;
EnergyPlus Auxiliary Programs, "Weather Converter"), and Buildings' ``ReaderTMY3`` reads the
radiation of a ``.mos`` table 30 minutes shifted for the same reason, with the ``.mos`` rows
carrying the EPW time stamps (its converter duplicates hour 1 at t = 0 and drops hour 8760).

Time check: a file's radiation can still be off its own clock (a converter's or a data set's
slip).  :func:`radiation_timing` measures the median, over the file's clear days, of the time
centroid of the global horizontal radiation minus solar noon at the file's location;
:func:`read` warns (:class:`RadiationTimingWarning`) when it is more than 15 minutes.  A caller
that knows better may place the radiation later by ``radiation_shift`` seconds
(:meth:`Weather.shifted`); the readers never do that by themselves, and the C reader has no such
shift (it reads every file by the convention above).

Missing data: EPW writes a missing value as a marker made of nines (99.9 for a
temperature, 9999 for radiation, 999 for wind speed).  Both readers, this one and the C one,
refuse a file whose dry bulb or radiation holds such a marker, a NaN or any value out of its
physical range, naming the file, line and field (this one also checks the wind speed, which
only Python reads): a gap has to be filled before the file is used, as a silent 99.9 degC
would be simulated as weather.  Both also refuse what no station records between
neighbouring hours (:data:`SPIKE_K`: a dry bulb more than 15 K away from both neighbours, in the
same direction) and hourly irradiance at or above the extraterrestrial value
(:data:`IRRADIANCE_LIMIT`, 1408 W/m2), with the same thresholds (csrc/models/weather.h,
checked by tests/test_weather_c_spikes.py) and the same message.
"""
from __future__ import annotations

import math
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from . import _pvlib
from .errors import SettingsError

__all__ = ["Weather", "RadiationTiming", "RadiationTimingWarning", "BUNDLED", "bundled", "radiation_timing", "read",
           "read_epw", "read_mos", "resolve", "solar_noon", "synthetic", "write_mos"]

#: Real weather shipped with pyctrl (python/pyctrl/data/weather/README.md says where it comes
#: from and under which licence): a name -> the file.  "uccle" is the TMYx 2007-2021 year of
#: Uccle (Brussels), the site of the paper's case study, as EPW; "uccle-mos" the same year as a
#: Modelica .mos table (what pyctrl-sim's ``--param weather=`` and the Modelica models read).
_DATA = Path(__file__).resolve().parent / "data" / "weather"
BUNDLED = {
    "uccle": _DATA / "BEL_VLG_Uccle.064470_TMYx.2007-2021.epw",
    "uccle-mos": _DATA / "BEL_VLG_Uccle.064470_TMYx.2007-2021.mos",
}


def bundled(name):
    """The path of the shipped weather file ``name`` (a key of :data:`BUNDLED`)."""
    try:
        return BUNDLED[name]
    except KeyError:
        raise SettingsError(f"no shipped weather named {name!r}; known: {', '.join(BUNDLED)}") from None


def resolve(weather):
    """What a ``--weather`` argument names: None and "synthetic" as they are, a name of
    :data:`BUNDLED` as its file (a string), anything else as given (a path)."""
    if weather is None:
        return None
    text = os.fspath(weather)
    return str(BUNDLED[text]) if text in BUNDLED else text

SECONDS_PER_DAY = 86400.0
SECONDS_PER_YEAR = 365 * SECONDS_PER_DAY
_DAYS_BEFORE_MONTH = (0, 31, 59, 90, 120, 151, 181, 212, 243, 273, 304, 334)
# 1-based columns of a TMY3 .mos table (Modelica Buildings' ReaderTMY3).
_MOS_TIME, _MOS_T, _MOS_GHI, _MOS_DNI, _MOS_DHI, _MOS_WIND = 1, 2, 9, 10, 11, 17
# 1-based EPW field of the wind speed (m/s); the others are named where they are read.
_EPW_WIND = 22
# The C reader reads at most this many numbers of a .mos row; the rest of a row is ignored by both.
_MOS_MAX_FIELDS = 32
# EPW's missing-value markers (EnergyPlus Auxiliary Programs, "Weather Converter"): 99.9
# (temperatures), 999 (wind speed, humidity), 9999 (radiation), 99999 and more nines elsewhere.
_MARKERS = (99.9, 999.0, 999.9, 9999.0, 99999.0, 999999.0, 9999999.0, 99999999.0, 999999999.0)
#: |clear-day radiation centroid - solar noon| above which read() warns, s.
TIMING_LIMIT_S = 900.0
#: A clear day: daily global horizontal over the extraterrestrial horizontal of at least this.
CLEAR_DAY_KT = 0.6
SOLAR_CONSTANT = 1361.0


@dataclass(frozen=True)
class Weather:
    """A regular weather table (see the module docstring for the time conventions).

    Attributes
    ----------
    time : numpy.ndarray
        Row times in s from January 1, 00:00 local standard time.
    T_dry : numpy.ndarray
        Dry-bulb temperature in degC at ``time``.
    ghi, dni, dhi : numpy.ndarray
        Global horizontal, direct normal and diffuse horizontal irradiance in W/m2, means
        over the step ending at ``time``.
    latitude, longitude : float
        Site in degrees north and east.
    time_zone : float
        Hours east of UTC of the local standard time.
    wind : numpy.ndarray or None
        Wind speed in m/s at ``time`` (EPW field 22, ``.mos`` column 17), None when the file
        has no such column (a ``.mos`` table of 11 columns) or for :func:`synthetic`.
    radiation_shift : float
        Seconds by which the radiation rows are placed later than the convention (0 as read;
        1800 places each row's mean at its own time stamp).  See :meth:`shifted`.
    """

    time: np.ndarray
    T_dry: np.ndarray
    ghi: np.ndarray
    dni: np.ndarray
    dhi: np.ndarray
    latitude: float
    longitude: float
    time_zone: float
    wind: np.ndarray | None = None
    radiation_shift: float = 0.0

    def shifted(self, seconds) -> "Weather":
        """The same table with its radiation placed ``seconds`` later (e.g. 1800 for a file
        whose hourly means are centred on their time stamps rather than ending there)."""
        import dataclasses

        return dataclasses.replace(self, radiation_shift=float(seconds))

    @property
    def step(self) -> float:
        """Spacing of the rows in s (whole seconds when within 1 ms of one, as in C)."""
        n = len(self.time)
        dt = (float(self.time[-1]) - float(self.time[0])) / (n - 1)
        return float(round(dt)) if abs(dt - round(dt)) < 1e-3 else dt

    def _interp(self, column: np.ndarray, t: np.ndarray) -> np.ndarray:
        n, dt = len(self.time), self.step
        s = np.mod(np.asarray(t, dtype=float) - float(self.time[0]), n * dt)
        pos = s / dt
        k = np.minimum(np.floor(pos).astype(np.int64), n - 1)
        frac = pos - k
        k1 = np.where(k + 1 < n, k + 1, 0)
        return column[k] + frac * (column[k1] - column[k])

    def at(self, t) -> dict:
        """Weather at time(s) ``t`` (s): a dict of arrays ``T_dry``, ``ghi``, ``dni``, ``dhi``,
        and ``wind`` when the table has it (a value at ``time``, like the temperature)."""
        t = np.asarray(t, dtype=float)
        t_rad = t + 0.5 * self.step - self.radiation_shift
        out = {
            "T_dry": self._interp(self.T_dry, t),
            "ghi": self._interp(self.ghi, t_rad),
            "dni": self._interp(self.dni, t_rad),
            "dhi": self._interp(self.dhi, t_rad),
        }
        if self.wind is not None:
            out["wind"] = self._interp(self.wind, t)
        return out


def _check_location(fields, path, line_no):
    if len(fields) < 9:
        raise SettingsError(f"weather file {path} line {line_no}: LOCATION has {len(fields)} fields, expected at least 9")
    values = []
    for i, what in enumerate(("latitude", "longitude", "time zone")):
        try:
            values.append(float(fields[6 + i]))
        except ValueError:
            raise SettingsError(f"weather file {path} line {line_no}: LOCATION field {7 + i} ({what}) is not a "
                                f"number: {fields[6 + i]!r}") from None
    lat, lon, tz = values
    if abs(lat) > 90 or abs(lon) > 180 or abs(tz) > 14:
        raise SettingsError(f"weather file {path} line {line_no}: LOCATION latitude {lat}, longitude {lon} or "
                            f"time zone {tz} out of range")
    return lat, lon, tz


def _is_marker(v):
    return any(abs(v - m) <= 1e-9 * m for m in _MARKERS)


def _check_range(values, lines, lo, hi, what, field, path):
    bad = np.flatnonzero(~((values >= lo) & (values <= hi)))
    if bad.size:
        i = bad[0]
        v = float(values[i])
        where = f"weather file {path} line {lines[i]}"
        if not math.isfinite(v):
            raise SettingsError(f"{where}, field {field} ({what}): {_not_finite(v)} is not a value")
        if _is_marker(v):
            raise SettingsError(f"{where}: field {field} ({what}) = {v:g} is a missing-value marker, not data "
                                f"(valid range [{lo:g}, {hi:g}]); fill the gap or use a complete file")
        raise SettingsError(f"{where}: field {field} ({what}) = {v:g} is outside [{lo:g}, {hi:g}]")


def _not_finite(v):
    return "NaN" if v != v else ("infinity" if v > 0 else "-infinity")


def _check_spacing(times, lines, path):
    n = len(times)
    if n < 2:
        raise SettingsError(f"weather file {path}: {n} data rows, need at least 2")
    dt = (times[-1] - times[0]) / (n - 1)
    if not dt > 0:
        raise SettingsError(f"weather file {path}: times do not increase (first {times[0]:g} s, last {times[-1]:g} s)")
    off = np.abs(times - (times[0] + np.arange(n) * dt))
    bad = np.flatnonzero(off > 0.01 * dt)
    if bad.size:
        i = bad[0]
        raise SettingsError(f"weather file {path} line {lines[i]}: time {times[i]:.10g} s breaks the regular step "
                            f"of {dt:g} s")


#: Plausibility between neighbouring rows (an hour apart in EPW and TMY3 files).  A dry bulb that
#: jumps more than this away from both the row before and the row after, in the same direction
#: (up then back down, or down then back up), is a spike, not weather: fronts, thunderstorm
#: outflows and foehn onsets change the air by up to ~10 K within an hour, but the new air mass
#: then stays for hours; even the rare chinook "yo-yo" swings at the foot of the Rockies are
#: slower than out and back within two hours by this much.  The real files the project uses have
#: at most 7.7 K between hours and 2.4 K out and back (Uccle TMYx 2007-2021); the synthetic
#: years stay below 3 K.  A single jump of any size (a front) is not refused.
SPIKE_K = 15.0
#: The extraterrestrial irradiance at perihelion, SOLAR_CONSTANT / 0.983**2 = 1408 W/m2: no
#: hourly mean of global horizontal or direct normal irradiance at the ground reaches it (the
#: clear atmosphere takes a tenth or more even at high altitude; cloud enhancement above it lasts
#: seconds to minutes, not an hour).  Applied to tables of an hour or coarser; the range checks
#: keep 1500 W/m2 for finer ones, whose minute values can be enhanced that far.
IRRADIANCE_LIMIT = SOLAR_CONSTANT / 0.983 ** 2


def _check_spikes(T, lines, field, path):
    """Refuse a one-row dry-bulb spike (see :data:`SPIKE_K`); the wrap from the last row to the
    first is not looked at, as a typical year joins different years there."""
    if len(T) < 3:
        return
    before = T[1:-1] - T[:-2]
    after = T[1:-1] - T[2:]
    spike = ((before > SPIKE_K) & (after > SPIKE_K)) | ((before < -SPIKE_K) & (after < -SPIKE_K))
    bad = np.flatnonzero(spike)
    if bad.size:
        i = bad[0] + 1
        way = "above" if before[i - 1] > 0 else "below"
        raise SettingsError(
            f"weather file {path} line {lines[i]}: field {field} (dry bulb temperature) = {T[i]:g} degC is a "
            f"one-hour spike, {abs(before[i - 1]):.1f} K {way} the row before ({T[i - 1]:g} degC, line "
            f"{lines[i - 1]}) and {abs(after[i - 1]):.1f} K {way} the row after ({T[i + 1]:g} degC, line "
            f"{lines[i + 1]}); no station records more than {SPIKE_K:g} K out and back between neighbouring "
            f"hours: fix the row")


def _check_irradiance(values, lines, field, what, path, step):
    """Refuse an hourly mean irradiance at or above :data:`IRRADIANCE_LIMIT`."""
    if step < 3600.0 - 1e-6:
        return
    bad = np.flatnonzero(values >= IRRADIANCE_LIMIT)
    if bad.size:
        i = bad[0]
        raise SettingsError(
            f"weather file {path} line {lines[i]}: field {field} ({what}) = {values[i]:g} W/m2 is not below "
            f"{IRRADIANCE_LIMIT:.0f} W/m2, the irradiance above the atmosphere at perihelion (solar constant "
            f"{SOLAR_CONSTANT:g} W/m2 / 0.983^2), which no hourly mean at the ground reaches")


def _check_plausible(times, T, ghi, dni, lines, fields, path):
    """The checks between and beyond single values that the range checks cannot make."""
    n = len(times)
    step = (times[-1] - times[0]) / (n - 1)
    _check_spikes(T, lines, fields[0], path)
    _check_irradiance(ghi, lines, fields[1], "global horizontal radiation", path, step)
    _check_irradiance(dni, lines, fields[2], "direct normal radiation", path, step)


def _open(path):
    # latin-1 decodes any byte, so a stray accent in a city name is no error; a file that
    # cannot be opened is a user error, said in one line like every other.
    try:
        return open(path, encoding="latin-1")
    except OSError as e:
        raise SettingsError(f"weather file {path}: cannot open: {e.strerror or e}") from None


def _number(fields, field, what, path, line_no, finite=True):
    """Field ``field`` (1-based) of an EPW row as a float.

    ``finite=False`` lets NaN through to the range check, which names it with the range.
    """
    try:
        v = float(fields[field - 1])
    except ValueError:
        raise SettingsError(f"weather file {path} line {line_no}: field {field} ({what}) is not a number: "
                            f"{fields[field - 1][:20]!r}") from None
    if finite and not math.isfinite(v):
        raise SettingsError(f"weather file {path} line {line_no}, field {field} ({what}): {_not_finite(v)} is not "
                            f"a value")
    return v


def _optional_number(fields, field, what, path, line_no):
    """Field ``field`` (1-based) as a float, or None when the row is shorter."""
    if len(fields) < field:
        return None
    return _number(fields, field, what, path, line_no, finite=False)


def _wind_column(values, lines, field, path):
    """The wind speed column, checked, or None unless every row has one."""
    if not values or any(v is None for v in values):
        return None
    a = np.array(values, dtype=float)
    _check_range(a, lines, 0, 40, "wind speed", field, path)
    return a


def read_epw(path) -> Weather:
    """Read an hourly EnergyPlus EPW file.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.epw`` file.

    Returns
    -------
    Weather
        8760 rows for a typical year; location from the LOCATION line.

    Raises
    ------
    SettingsError
        Naming the file, line and field of anything malformed or missing.
    """
    path = os.fspath(path)
    times, T, ghi, dni, dhi, wind, lines = [], [], [], [], [], [], []
    location = None
    with _open(path) as f:
        for line_no, line in enumerate(f, start=1):
            line = line.rstrip("\r\n")
            if line_no <= 8:
                if line_no == 1:
                    if not line.startswith("LOCATION,"):
                        raise SettingsError(f"weather file {path} line 1: an EPW file starts with LOCATION, got "
                                            f"{line[:40]!r}")
                    location = _check_location(line.split(","), path, 1)
                continue
            if not line:
                continue
            fields = line.split(",")
            if len(fields) < 16:
                raise SettingsError(f"weather file {path} line {line_no}: {len(fields)} fields, an EPW data row has "
                                    f"at least 16")
            month, day, hour, minute = (int(_number(fields, i, what, path, line_no))
                                        for i, what in ((2, "month"), (3, "day"), (4, "hour"), (5, "minute")))
            values = [_number(fields, i, what, path, line_no, finite=False)
                      for i, what in ((7, "dry bulb temperature"), (14, "global horizontal radiation"),
                                      (15, "direct normal radiation"), (16, "diffuse horizontal radiation"))]
            if not (1 <= month <= 12 and 1 <= day <= 31 and 1 <= hour <= 24 and 0 <= minute <= 60):
                raise SettingsError(f"weather file {path} line {line_no}: date {month}/{day} hour {hour} minute "
                                    f"{minute} is not valid")
            if month == 2 and day == 29:
                raise SettingsError(f"weather file {path} line {line_no}: February 29 found; a typical year has "
                                    f"365 days (drop the leap day)")
            doy = _DAYS_BEFORE_MONTH[month - 1] + day
            times.append((doy - 1) * SECONDS_PER_DAY + (hour - 1) * 3600.0
                         + (3600.0 if minute in (0, 60) else minute * 60.0))
            T.append(values[0]); ghi.append(values[1]); dni.append(values[2]); dhi.append(values[3])
            wind.append(_optional_number(fields, _EPW_WIND, "wind speed", path, line_no))
            lines.append(line_no)
    if location is None:
        raise SettingsError(f"weather file {path}: no LOCATION line")
    arrays = [np.array(a, dtype=float) for a in (times, T, ghi, dni, dhi)]
    _check_range(arrays[1], lines, -70, 70, "dry bulb temperature", 7, path)
    _check_range(arrays[2], lines, 0, 1500, "global horizontal radiation", 14, path)
    _check_range(arrays[3], lines, 0, 1500, "direct normal radiation", 15, path)
    _check_range(arrays[4], lines, 0, 1000, "diffuse horizontal radiation", 16, path)
    _check_spacing(arrays[0], lines, path)
    _check_plausible(arrays[0], arrays[1], arrays[2], arrays[3], lines, (7, 14, 15), path)
    w = Weather(*arrays, *location, wind=_wind_column(wind, lines, _EPW_WIND, path))
    if w.step != 3600.0:
        raise SettingsError(f"weather file {path}: EPW rows {w.step:g} s apart; only hourly EPW files are supported")
    return w


def read_mos(path) -> Weather:
    """Read a Modelica Buildings / IDEAS TMY3 ``.mos`` weather table.

    Parameters
    ----------
    path : str or os.PathLike
        The ``.mos`` file (``#1``, ``double tab1(rows,cols)``, ``#LOCATION,...`` header).

    Returns
    -------
    Weather

    Raises
    ------
    SettingsError
        Naming the file, line and field of anything malformed or missing.
    """
    path = os.fspath(path)
    rows = cols = None
    location = None
    data, wind, lines = [], [], []
    with _open(path) as f:
        for line_no, line in enumerate(f, start=1):
            text = line.strip()
            if not text:
                continue
            if text.startswith("#"):
                if text.startswith("#LOCATION,"):
                    location = _check_location(text[1:].split(","), path, line_no)
                continue
            if rows is None:
                try:
                    inside = text[text.index("(") + 1:text.index(")")]
                    rows, cols = (int(v) for v in inside.split(","))
                    if not text.startswith("double") or rows < 2 or cols < 11:
                        raise ValueError
                except ValueError:
                    raise SettingsError(f"weather file {path} line {line_no}: expected a table declaration like "
                                        f"\"double tab1(8760,30)\" with at least 11 columns, got {text[:40]!r}") from None
                continue
            parts = text.replace(",", " ").split()[:_MOS_MAX_FIELDS]
            if len(parts) < 11:
                raise SettingsError(f"weather file {path} line {line_no}: {len(parts)} fields, a TMY3 row needs at "
                                    f"least 11 (declared {cols})")
            row = []
            for c, field in enumerate(parts, start=1):
                try:
                    v = float(field)
                except ValueError:
                    raise SettingsError(f"weather file {path} line {line_no}: field {c} is not a number: "
                                        f"{field[:20]!r}") from None
                if not math.isfinite(v):
                    # Said here, for every field, as C does: a NaN is not a gap that the range checks
                    # below could call "missing".
                    raise SettingsError(f"weather file {path} line {line_no}, field {c}: {_not_finite(v)} is not "
                                        f"a value")
                row.append(v)
            data.append([row[c - 1] for c in (_MOS_TIME, _MOS_T, _MOS_GHI, _MOS_DNI, _MOS_DHI)])
            wind.append(row[_MOS_WIND - 1] if len(row) >= _MOS_WIND else None)
            lines.append(line_no)
    if rows is None:
        raise SettingsError(f"weather file {path}: no table declaration (\"double tab1(rows,cols)\")")
    if len(data) != rows:
        raise SettingsError(f"weather file {path}: {len(data)} data rows, the declaration says {rows}")
    if location is None:
        raise SettingsError(f"weather file {path}: no \"#LOCATION,...\" header line (latitude, longitude, time zone)")
    a = np.array(data, dtype=float)
    _check_range(a[:, 1], lines, -70, 70, "dry bulb temperature", _MOS_T, path)
    for col, c, what in ((2, _MOS_GHI, "global horizontal radiation"), (3, _MOS_DNI, "direct normal radiation"),
                         (4, _MOS_DHI, "diffuse horizontal radiation")):
        _check_range(a[:, col], lines, 0, 1500, what, c, path)
    _check_spacing(a[:, 0], lines, path)
    _check_plausible(a[:, 0], a[:, 1], a[:, 2], a[:, 3], lines, (_MOS_T, _MOS_GHI, _MOS_DNI), path)
    return Weather(a[:, 0].copy(), a[:, 1].copy(), a[:, 2].copy(), a[:, 3].copy(), a[:, 4].copy(), *location,
                   wind=_wind_column(wind, lines, _MOS_WIND, path))


def read(path, check_timing=True) -> Weather:
    """Read ``path`` as EPW or TMY3 ``.mos``: by its extension, else by its first line, as C does.

    With ``check_timing`` (the default), warn (:class:`RadiationTimingWarning`) when the
    file's clear-day radiation centroid is more than 15 minutes from solar noon
    (:func:`radiation_timing`).

    Raises
    ------
    SettingsError
        If the file cannot be opened, is neither format, or is malformed (see the readers).
    """
    path = os.fspath(path)
    suffix = Path(path).suffix.lower()
    if suffix == ".epw":
        w = read_epw(path)
    elif suffix == ".mos":
        w = read_mos(path)
    else:
        with _open(path) as f:
            head = f.read(16)
        if head.startswith("LOCATION,"):
            w = read_epw(path)
        elif head.startswith("#1"):
            w = read_mos(path)
        else:
            raise SettingsError(f"weather file {path}: neither EPW (.epw, starts with LOCATION) nor TMY3 .mos "
                                f"(starts with #1)")
    if check_timing:
        timing = radiation_timing(w)
        if timing.off:
            import warnings

            warnings.warn(f"weather file {path}: {timing.describe()}", RadiationTimingWarning, stacklevel=2)
    return w


class RadiationTimingWarning(UserWarning):
    """A weather file whose radiation does not match the sun of its own location and clock."""


@dataclass(frozen=True)
class RadiationTiming:
    """What :func:`radiation_timing` found.

    ``offset_s``: median over the clear days of (radiation centroid - solar noon), s (negative:
    the radiation comes early); NaN without clear days.  ``clear_days``: how many days it
    used.  ``limit_s``: the tolerance, s.
    """

    offset_s: float
    clear_days: int
    limit_s: float = TIMING_LIMIT_S

    @property
    def off(self) -> bool:
        return bool(np.isfinite(self.offset_s) and abs(self.offset_s) > self.limit_s)

    def describe(self) -> str:
        if not np.isfinite(self.offset_s):
            return "no clear day to check the radiation's timing against the sun"
        when = "before" if self.offset_s < 0 else "after"
        return (f"the clear-day radiation centroid is {abs(self.offset_s) / 60:.0f} min {when} solar noon (median of "
                f"{self.clear_days} clear days, limit {self.limit_s / 60:.0f} min): the radiation does not follow the "
                f"file's time stamps as EPW/TMY3 define them (means over the hour ending at the stamp)")


def _spencer(doy):
    """Declination (rad) and equation of time (min) of day ``doy`` (1..365), Spencer (1971)."""
    b = 2 * math.pi * (np.asarray(doy, float) - 1) / 365.0
    decl = (0.006918 - 0.399912 * np.cos(b) + 0.070257 * np.sin(b) - 0.006758 * np.cos(2 * b)
            + 0.000907 * np.sin(2 * b) - 0.002697 * np.cos(3 * b) + 0.00148 * np.sin(3 * b))
    eot = 229.18 * (0.000075 + 0.001868 * np.cos(b) - 0.032077 * np.sin(b) - 0.014615 * np.cos(2 * b)
                    - 0.040849 * np.sin(2 * b))
    return decl, eot


def solar_noon(doy, longitude, time_zone):
    """Solar noon of day ``doy`` (1..365) in s after that day's 00:00 local standard time."""
    _, eot = _spencer(doy)
    return (12.0 - (longitude - 15.0 * time_zone) / 15.0 - eot / 60.0) * 3600.0


def radiation_timing(w: Weather, limit_s: float = TIMING_LIMIT_S) -> RadiationTiming:
    """Median over the clear days of (time centroid of the global horizontal radiation - solar noon).

    Each row's radiation is placed where :meth:`Weather.at` places it (the middle of the step
    ending at the row, plus ``radiation_shift``).  A clear day: its global horizontal total is at
    least :data:`CLEAR_DAY_KT` of the extraterrestrial horizontal total at the file's location
    (Spencer's declination and equation of time; a clear day's radiation is symmetric about
    solar noon, so its centroid sits there).  Only whole days of the table count.
    """
    t_mid = np.asarray(w.time, float) - 0.5 * w.step + w.radiation_shift
    day = np.floor(t_mid / SECONDS_PER_DAY).astype(np.int64)
    doy = np.mod(day, 365) + 1
    decl, eot = _spencer(doy)
    solar_time = np.mod(t_mid, SECONDS_PER_DAY) / 3600.0 + (w.longitude - 15.0 * w.time_zone) / 15.0 + eot / 60.0
    omega = np.radians(15.0 * (solar_time - 12.0))
    lat = math.radians(w.latitude)
    cosz = math.sin(lat) * np.sin(decl) + math.cos(lat) * np.cos(decl) * np.cos(omega)
    g0 = SOLAR_CONSTANT * (1 + 0.033 * np.cos(2 * math.pi * doy / 365.0)) * np.maximum(cosz, 0.0)
    ghi = np.asarray(w.ghi, float)
    offsets = []
    rows_per_day = SECONDS_PER_DAY / w.step
    for d in np.unique(day):
        sel = day == d
        if sel.sum() < rows_per_day - 0.5:
            continue  # a partial day at either end of the table
        g, e = ghi[sel].sum(), g0[sel].sum()
        if e <= 0 or g < CLEAR_DAY_KT * e:
            continue
        centroid = float(np.sum(ghi[sel] * np.mod(t_mid[sel], SECONDS_PER_DAY)) / g)
        offsets.append(centroid - float(solar_noon(int(np.mod(d, 365)) + 1, w.longitude, w.time_zone)))
    if not offsets:
        return RadiationTiming(float("nan"), 0, limit_s)
    return RadiationTiming(float(np.median(offsets)), len(offsets), limit_s)


def synthetic(start_day: int = 1, days: int = 365, seed: int = 0, latitude: float = 50.8, longitude: float = 4.36,
              time_zone: float = 1.0, T_mean: float = 10.5, T_year_amp: float = 7.0, T_day_amp: float = 4.0,
              cloud_mean: float = 0.68, cloud_persistence: float = 0.9, T_noise: float = 1.5,
              T_persistence: float = 0.97) -> Weather:
    """A seeded synthetic hourly weather table: clear sky with pvlib plus clouds and noise.

    Irradiance: pvlib's Ineichen clear-sky GHI (Linke turbidity from pvlib's monthly
    climatology), scaled by an hourly clear-sky index ``k`` that follows a Gaussian AR(1)
    (lag-1 correlation ``cloud_persistence``, mean ``cloud_mean``, clipped to 0.05..1), then
    split into DNI and DHI with the Erbs decomposition (pvlib).  Temperature: a seasonal
    cosine (coldest January 15) plus a daily cosine (warmest 15:00) whose amplitude grows
    with sunshine, plus AR(1) noise (stationary standard deviation ``T_noise``).

    Parameters
    ----------
    start_day : int
        Day of the year of the first row (1 = January 1).
    days : int
        Number of days (rows = 24*days).  365 gives a full periodic year.
    seed : int
        Seed of the cloud and temperature noise; the same seed gives the same table.
    latitude, longitude, time_zone : float
        Site (degrees north, east; hours east of UTC).  Defaults: Uccle.
    T_mean, T_year_amp, T_day_amp : float
        Yearly mean (degC), seasonal and daily amplitudes (K).
    cloud_mean, cloud_persistence : float
        Mean clear-sky index and its hour-to-hour correlation.
    T_noise, T_persistence : float
        Temperature noise standard deviation (K) and hour-to-hour correlation.

    Returns
    -------
    Weather
    """
    import pandas as pd
    import pvlib

    if not (1 <= int(start_day) <= 365) or int(days) < 1 or int(start_day) - 1 + int(days) > 365:
        raise SettingsError(f"pyctrl.weather.synthetic: start_day={start_day}, days={days} must lie within one "
                            f"365-day year")
    for name, v, lo, hi in (("cloud_mean", cloud_mean, 0.05, 1.0), ("cloud_persistence", cloud_persistence, 0.0, 0.999),
                            ("T_persistence", T_persistence, 0.0, 0.999), ("T_noise", T_noise, 0.0, 20.0)):
        if not lo <= v <= hi:
            raise SettingsError(f"pyctrl.weather.synthetic: {name}={v} must be in [{lo}, {hi}]")
    n = 24 * int(days)
    t = (int(start_day) - 1) * SECONDS_PER_DAY + 3600.0 * np.arange(1, n + 1)
    # Radiation is the mean over the hour ending at t: evaluate at mid-hour.
    tz = f"Etc/GMT{-int(time_zone):+d}" if float(time_zone).is_integer() else None
    if tz is None:
        raise SettingsError(f"pyctrl.weather.synthetic: time_zone must be a whole number of hours, got {time_zone}")
    stamps = pd.Timestamp("2019-01-01", tz=tz) + pd.to_timedelta(t - 1800.0, unit="s")  # 2019: not a leap year
    loc = pvlib.location.Location(latitude, longitude, tz=tz)
    clear = _pvlib.clearsky_ineichen(loc, stamps)
    zenith = loc.get_solarposition(stamps)["apparent_zenith"]

    rng = np.random.default_rng(seed)
    z = np.empty(n)
    z[0] = rng.standard_normal()
    innovations = rng.standard_normal(n)
    for i in range(1, n):
        z[i] = cloud_persistence * z[i - 1] + math.sqrt(1 - cloud_persistence ** 2) * innovations[i]
    k = np.clip(cloud_mean + 0.3 * z, 0.05, 1.0)
    ghi = np.maximum(k * clear["ghi"].to_numpy(), 0.0)
    split = pvlib.irradiance.erbs(ghi, zenith.to_numpy(), stamps.day_of_year.to_numpy())
    dni = np.nan_to_num(np.asarray(split["dni"], dtype=float)).clip(0.0, 1500.0)
    dhi = np.nan_to_num(np.asarray(split["dhi"], dtype=float)).clip(0.0, 1000.0)

    e = np.empty(n)
    e[0] = T_noise * rng.standard_normal()
    noise = rng.standard_normal(n)
    for i in range(1, n):
        e[i] = T_persistence * e[i - 1] + T_noise * math.sqrt(1 - T_persistence ** 2) * noise[i]
    daily = T_day_amp * (0.5 + k) / 1.1
    T = (T_mean - T_year_amp * np.cos(2 * np.pi * (t - 14.5 * SECONDS_PER_DAY) / SECONDS_PER_YEAR)
         + daily * np.cos(2 * np.pi * (t - 15 * 3600.0) / SECONDS_PER_DAY) + e)
    return Weather(t, T, ghi, dni, dhi, float(latitude), float(longitude), float(time_zone))


def write_mos(path, data: Weather, city: str = "synthetic") -> None:
    """Write ``data`` as a Modelica Buildings TMY3 ``.mos`` table (30 columns).

    Columns 1 (time), 2 (dry bulb), 9-11 (global, direct normal, diffuse horizontal) carry
    the data; the others hold fixed placeholder values (humidity, pressure, wind, sky cover)
    so that the Buildings reader also accepts the file.

    Parameters
    ----------
    path : str or os.PathLike
        File to write.
    data : Weather
        The table, e.g. from :func:`synthetic` or :func:`read_epw`.
    city : str
        Name in the ``#LOCATION`` line.
    """
    n = len(data.time)
    placeholder = [0.0] * 30
    placeholder[3:8] = [80.0, 101325.0, 0.0, 0.0, 300.0]           # C4 RH, C5 p, C6-7 extraterrestrial, C8 IR
    placeholder[11:30] = [0, 0, 0, 0, 0, 3.0, 5, 5, 777.7, 77777, 9, 999999999, 10, 0.1, 0, 88, 0.2, 0, 0]
    from ._atomic import replacing

    with replacing(path, "w", encoding="ascii") as f:
        f.write("#1\n")
        f.write(f"double tab1({n},30)\n")
        f.write(f"#LOCATION,{city},,,pyctrl,000000,{data.latitude:.5f},{data.longitude:.5f},{data.time_zone:.1f},0.0\n")
        f.write("#C1 Time in seconds. Beginning of a year is 0s.\n#C2 Dry bulb temperature in Celsius at indicated time\n"
                "#C9 Global horizontal radiation in Wh/m2\n#C10 Direct normal radiation in Wh/m2\n"
                "#C11 Diffuse horizontal radiation in Wh/m2\n#Other columns: fixed placeholder values\n")
        for i in range(n):
            row = list(placeholder)
            row[0], row[1] = float(data.time[i]), float(data.T_dry[i])
            row[2] = row[1] - 3.0  # C3 dew point: a placeholder a few kelvin below
            row[8], row[9], row[10] = float(data.ghi[i]), float(data.dni[i]), float(data.dhi[i])
            f.write("\t".join(repr(float(v)) if j < 11 else f"{v:g}" for j, v in enumerate(row)) + "\n")
