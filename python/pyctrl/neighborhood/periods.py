# SPDX-License-Identifier: BSD-3-Clause
"""Study periods of the neighbourhood case study, mapped onto simulation time by day of year.

Simulation time is seconds since 00:00 on 1 January of a typical (non-leap, 365-day) year.
A typical weather year has no calendar year of its own, so a date is placed by its day of
year in 2011, the year of the paper's study periods (also a non-leap year, so every date
maps to the same day number a typical year file uses).
"""
import datetime as _dt
from dataclasses import dataclass

from ..errors import SettingsError

DAY_S = 86400
YEAR_DAYS = 365
#: The calendar that fixes weekdays and day numbers: 2011 (1 January 2011 was a Saturday).
CALENDAR_YEAR = 2011

#: The paper's two study periods, END exclusive (three days each).
PERIODS = {
    "winter": ("2011-03-18", "2011-03-21"),
    "summer": ("2011-07-22", "2011-07-25"),
}


@dataclass(frozen=True)
class Period:
    """A simulated interval: ``name``, ``start`` and ``stop`` in s since 1 January 00:00."""

    name: str
    start: float
    stop: float

    @property
    def days(self):
        return (self.stop - self.start) / DAY_S


def day_of_year(date):
    """Day number 1..365 of ``date`` (a ``datetime.date`` or "YYYY-MM-DD"), placed in 2011.

    29 February has no place in a typical year and is refused.
    """
    if isinstance(date, str):
        try:
            date = _dt.date.fromisoformat(date.strip())
        except ValueError:
            raise SettingsError(f"period: {date!r} is not a valid date written YYYY-MM-DD "
                                "(29 February has no day in a 365-day typical year)") from None
    if date.month == 2 and date.day == 29:
        raise SettingsError("period: 29 February has no day in a 365-day typical year")
    return _dt.date(CALENDAR_YEAR, date.month, date.day).timetuple().tm_yday


def seconds_of(date):
    """Start of ``date`` (00:00) in s since 1 January 00:00 of the typical year."""
    return (day_of_year(date) - 1) * DAY_S


def weekday_of_day(day_index):
    """Weekday (0 Monday .. 6 Sunday) of 0-based day ``day_index`` of the calendar year."""
    return (_dt.date(CALENDAR_YEAR, 1, 1) + _dt.timedelta(days=int(day_index))).weekday()


def parse_period(text):
    """"winter", "summer" or "START:END" (ISO dates, END exclusive) -> :class:`Period`.

    END may be "YYYY-12-31"'s next day written as the first of January of the next year, i.e.
    a period may end exactly at the end of the typical year but not run past it.
    """
    if not isinstance(text, str) or not text.strip():
        raise SettingsError(f"period must be 'winter', 'summer' or 'START:END', got {text!r}")
    text = text.strip()
    if text in PERIODS:
        start, end = PERIODS[text]
        return Period(text, float(seconds_of(start)), float(seconds_of(end)))
    first, sep, last = text.partition(":")
    if not sep:
        raise SettingsError(f"period {text!r} is neither {' nor '.join(map(repr, PERIODS))} "
                            "nor START:END (e.g. 2011-03-18:2011-03-21)")
    start = seconds_of(first)
    try:
        end_date = _dt.date.fromisoformat(last.strip())
    except ValueError:
        raise SettingsError(f"period {text!r}: END {last!r} is not a date written YYYY-MM-DD") from None
    start_date = _dt.date.fromisoformat(first.strip())
    if end_date.month == 1 and end_date.day == 1 and end_date.year > start_date.year:
        stop = YEAR_DAYS * DAY_S  # up to the end of the typical year
    else:
        stop = seconds_of(end_date)
    if stop <= start:
        raise SettingsError(f"period {text!r}: END must come after START within one year "
                            "(END is exclusive)")
    return Period(text, float(start), float(stop))
