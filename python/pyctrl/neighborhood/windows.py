# SPDX-License-Identifier: BSD-3-Clause
"""Study windows chosen from the weather: ``peak-spring`` and ``peak-summer``.

The paper chose its two 3-day periods because they over-produced in 2011.  Mapped by day of
year onto a typical year (``winter``, ``summer`` in :mod:`.periods`) they lose that property:
on the Uccle TMYx year 22-24 July has one clear day.  These windows keep the paper's
criterion instead of its dates.

The rule (:func:`choose`), stated once here and printed by ``pyctrl neighborhood windows``:

    In each season, the window is the 3 consecutive whole days (midnight to midnight, all
    three inside the season) with the largest PV yield per kWp, the sum over their 72 hours
    of the AC power per kWp of the plant's own PV model
    (:func:`pyctrl.neighborhood.pv.hourly` on the weather as the scenario generator reads
    it, :func:`pyctrl.neighborhood._weather.load_weather`), in kWh/kWp.  A tie goes to the
    earlier window.

    Seasons (inclusive): ``peak-spring`` 1 February - 31 May (it holds the paper's March
    period), ``peak-summer`` 1 June - 31 August (it holds the paper's July period).

Why this rule: over-production is what the paper selects on, and with every dwelling's array
the same (orientation, tilt, losses) the neighbourhood's PV on a day is that day's yield per
kWp times the installed kWp.  It depends on the weather and on fixed plant facts only, not on
the occupants: every seed gets the same days, so runs pair over seeds on the same window.  It
needs no simulation (about a second of pvlib for a year) and is deterministic.  It does not
look at the load or the feeder, so it does not guarantee a trip; bench/peak_windows.py checks
how often the reference curtails in the chosen windows.
"""
import datetime as _dt
import warnings
from dataclasses import dataclass

from ..errors import SettingsError
from .periods import CALENDAR_YEAR, LABEL_SEP, WINDOW_NAMES, YEAR_DAYS, parse_period, split_label

#: Length of every chosen window, whole days (the paper's periods are 3 days).
WINDOW_DAYS = 3
#: The season each window is chosen in: (first day, last day), month and day, both inclusive.
SEASONS = {
    "peak-spring": ((2, 1), (5, 31)),
    "peak-summer": ((6, 1), (8, 31)),
}
assert tuple(SEASONS) == WINDOW_NAMES
#: How many of the best candidate windows ``pyctrl neighborhood windows`` lists per season.
TOP_CANDIDATES = 5

RULE = (f"each window is the {WINDOW_DAYS} consecutive whole days (midnight to midnight, all inside its season) "
        "with the largest PV yield per kWp: the sum over their hours of the AC power per kWp of "
        "pyctrl.neighborhood.pv.hourly on the weather, in kWh/kWp; a tie goes to the earlier window. "
        "Seasons: peak-spring 1 February-31 May, peak-summer 1 June-31 August")


def _day_index(month, day):
    """0-based day of the typical year of (month, day)."""
    return (_dt.date(CALENDAR_YEAR, month, day) - _dt.date(CALENDAR_YEAR, 1, 1)).days


def _date(day_index):
    return _dt.date(CALENDAR_YEAR, 1, 1) + _dt.timedelta(days=int(day_index))


def season_days(name):
    """(first, last) 0-based day index of ``name``'s season, both inclusive."""
    (m0, d0), (m1, d1) = SEASONS[name]
    return _day_index(m0, d0), _day_index(m1, d1)


@dataclass(frozen=True)
class Window:
    """A chosen window: ``name``, its first day (0-based ``start_day``), ``days`` long, and
    ``value``, the criterion (PV kWh per kWp over the window)."""

    name: str
    start_day: int
    days: int
    value: float

    @property
    def dates(self):
        """"START:END" (END exclusive), what :func:`.periods.parse_period` reads."""
        return f"{_date(self.start_day).isoformat()}:{_date(self.start_day + self.days).isoformat()}"

    @property
    def period(self):
        """The labelled period "NAME@START:END" the commands pass on."""
        return f"{self.name}{LABEL_SEP}{self.dates}"

    def describe(self):
        first, last = _date(self.start_day), _date(self.start_day + self.days - 1)
        return (f"{self.name} = {self.dates} ({first:%d %b}-{last:%d %b}, days of year {self.start_day + 1}-"
                f"{self.start_day + self.days}): PV {self.value:.2f} kWh/kWp over {self.days} days")


def daily_yield(weather=None):
    """PV yield per kWp of each day of the typical year (365 values, kWh/kWp), from the
    plant's PV model on ``weather`` (None/"synthetic" or a file)."""
    import numpy as np

    from . import pv
    from ._weather import HOURS, load_weather

    with warnings.catch_warnings():
        # The radiation-timing notice: the scenario of every run says it (and records the
        # shift); the window is chosen on the same placement of the radiation.
        from ..weather import RadiationTimingWarning

        warnings.simplefilter("ignore", RadiationTimingWarning)
        w = load_weather(weather)
    ac = np.asarray(pv.hourly(w)["ac_per_kwp"], dtype=float)  # W/kWp, hour means, hour h of the year
    assert ac.shape == (HOURS,)
    return ac.reshape(YEAR_DAYS, 24).sum(axis=1) / 1000.0


def candidates(name, daily):
    """[(value, start_day)] of every window of ``name``'s season, best first (ties: earlier first)."""
    first, last = season_days(name)
    values = [(float(sum(daily[s:s + WINDOW_DAYS])), s) for s in range(first, last - WINDOW_DAYS + 2)]
    return sorted(values, key=lambda vs: (-vs[0], vs[1]))


def choose(weather=None, daily=None):
    """{name: :class:`Window`} for both windows on ``weather`` (``daily``: its
    :func:`daily_yield`, when already computed)."""
    if daily is None:
        daily = daily_yield(weather)
    out = {}
    for name in WINDOW_NAMES:
        value, start = candidates(name, daily)[0]
        out[name] = Window(name, start, WINDOW_DAYS, value)
    return out


def resolve_periods(texts, weather=None):
    """The periods ``texts`` with every window name resolved for ``weather``.

    Returns (periods, windows): ``periods`` the texts to pass on, a bare window name replaced by
    its labelled period "NAME@START:END" and every other text unchanged; ``windows`` the
    :class:`Window` of each name that was resolved (in order, once each).  A labelled period
    given as such must be the one this weather gives, so that a label never names other days.

    Raises
    ------
    SettingsError
        For a labelled period whose dates are not its window's on this weather, or any text
        :func:`.periods.parse_period` refuses.
    """
    texts = [str(t).strip() for t in texts]
    chosen = None
    periods, used = [], {}
    for text in texts:
        name, dates = split_label(text)
        if text in WINDOW_NAMES or name is not None:
            if chosen is None:  # one PV year per call, whatever the number of windows
                chosen = choose(weather)
            w = chosen[name or text]
            if name is not None and dates.strip() != w.dates:
                parse_period(text)  # a malformed text says what is wrong with it first
                raise SettingsError(f"period {text!r}: on this weather {w.name} is {w.dates}, not {dates.strip()}; "
                                    f"give {w.name} and it is resolved")
            used.setdefault(w.name, w)
            periods.append(w.period)
        else:
            parse_period(text)
            periods.append(text)
    return periods, list(used.values())


def resolve_period(text, weather=None):
    """One period: (the text to pass on, its :class:`Window` or None); see :func:`resolve_periods`."""
    periods, used = resolve_periods([text], weather)
    return periods[0], (used[0] if used else None)


def report(weather=None, top=TOP_CANDIDATES):
    """The lines ``pyctrl neighborhood windows`` prints: the rule, each window, and the ``top``
    candidates of each season."""
    daily = daily_yield(weather)
    lines = [f"weather: {'synthetic' if weather in (None, 'synthetic') else weather}", f"rule: {RULE}"]
    for name, w in choose(weather, daily).items():
        first, last = season_days(name)
        lines.append(w.describe() + f"; season {_date(first):%d %b}-{_date(last):%d %b}")
        for value, start in candidates(name, daily)[:top]:
            days = ", ".join(f"{daily[d]:.2f}" for d in range(start, start + WINDOW_DAYS))
            lines.append(f"    {_date(start).isoformat()}:{_date(start + WINDOW_DAYS).isoformat()}  "
                         f"{value:6.2f} kWh/kWp  (days: {days})")
    return lines
