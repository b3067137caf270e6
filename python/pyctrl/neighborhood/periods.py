# SPDX-License-Identifier: BSD-3-Clause
"""Study periods of the neighbourhood case study, mapped onto simulation time by day of year.

Simulation time is seconds since 00:00 on 1 January of a typical (non-leap, 365-day) year.
A typical weather year has no calendar year of its own, so a date is placed by its day of
year in 2011, the year of the paper's study periods (also a non-leap year, so every date
maps to the same day number a typical year file uses).

Besides the paper's dates, two windows are chosen from the weather by a stated rule
(:mod:`pyctrl.neighborhood.windows`): ``peak-spring`` and ``peak-summer``.  Their dates depend
on the weather, so :func:`parse_period` cannot place the bare name; the commands resolve it
first (:func:`pyctrl.neighborhood.windows.resolve_period`) into the labelled form
``NAME@START:END`` (e.g. ``peak-spring@2011-05-05:2011-05-08``), which every part of the case
study then reads as START:END.  The label is carried so that folders, summaries and plots
show which window a period is; the run's identity holds its start and stop, so two weathers
whose windows fall on other days never share a result.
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

#: Windows whose dates are chosen from the weather (:mod:`pyctrl.neighborhood.windows`).
WINDOW_NAMES = ("peak-spring", "peak-summer")
#: Between a window's name and its dates in the labelled form NAME@START:END.
LABEL_SEP = "@"


@dataclass(frozen=True)
class Period:
    """A simulated interval: ``name``, ``start`` and ``stop`` in s since 1 January 00:00."""

    name: str
    start: float
    stop: float

    @property
    def days(self):
        return (self.stop - self.start) / DAY_S


#: What --period accepts, for the error messages.
FORMS = ("'winter', 'summer' or START:END, two dates written YYYY-MM-DD, END exclusive and after START, at most "
         "one year later, within one year or ending on 1 January of the next (e.g. 2011-03-18:2011-03-21), "
         "or a window chosen from the weather: 'peak-spring' or 'peak-summer'")


def _is_leap_day(text):
    parts = text.split("-")
    return len(parts) == 3 and len(parts[0]) == 4 and parts[0].isdigit() and parts[1:] == ["02", "29"]


def parse_date(text, what="date"):
    """A "YYYY-MM-DD" date; ``what`` names it in the error (e.g. "period '...': START")."""
    text = text.strip()
    if _is_leap_day(text):
        raise SettingsError(f"{what} {text!r} is 29 February, which a 365-day typical year does not have; "
                            f"a period is {FORMS}")
    try:
        return _dt.date.fromisoformat(text)
    except ValueError:
        pass
    shape = len(text) == 10 and text[4] == text[7] == "-" and text.replace("-", "").isdigit()
    problem = "is no day of the calendar" if shape else "is not a date written YYYY-MM-DD"
    raise SettingsError(f"{what} {text!r} {problem}; a period is {FORMS}")


def day_of_year(date):
    """Day number 1..365 of ``date`` (a ``datetime.date`` or "YYYY-MM-DD"), placed in 2011.

    29 February has no place in a typical year and is refused.
    """
    if isinstance(date, str):
        date = parse_date(date)
    if date.month == 2 and date.day == 29:
        raise SettingsError(f"date {date.isoformat()} is 29 February, which a 365-day typical year does not have")
    return _dt.date(CALENDAR_YEAR, date.month, date.day).timetuple().tm_yday


def seconds_of(date):
    """Start of ``date`` (00:00) in s since 1 January 00:00 of the typical year."""
    return (day_of_year(date) - 1) * DAY_S


def weekday_of_day(day_index):
    """Weekday (0 Monday .. 6 Sunday) of 0-based day ``day_index`` of the calendar year."""
    return (_dt.date(CALENDAR_YEAR, 1, 1) + _dt.timedelta(days=int(day_index))).weekday()


def _one_year_after(date):
    """The same day one calendar year later (a 29 February is refused before this is asked)."""
    return date.replace(year=date.year + 1)


def parse_period(text):
    """"winter", "summer", "START:END" (ISO dates, END exclusive) or a resolved window
    "NAME@START:END" (NAME "peak-spring" or "peak-summer", see the module docstring) -> :class:`Period`.

    The dates are read as typed, years included: END must come after START and be at most one
    year after it.  The period is then placed by day of year in the typical year, so it must lie
    within one year: START and END in the same year, or END the first of January of the next
    year (the period ends with the typical year, e.g. ``2011-12-30:2012-01-01``; with
    ``2011-01-01:2012-01-01``, the one year apart that is allowed, it is the whole year).  A
    period across the turn of the year (``2011-12-30:2012-01-02``) is refused, as the typical
    year has no days after 31 December.

    Raises
    ------
    SettingsError
        Naming the part that is wrong and the accepted forms (:data:`FORMS`).
    """
    if not isinstance(text, str) or not text.strip():
        raise SettingsError(f"period must be {FORMS}; got {text!r}")
    text = text.strip()
    if text in PERIODS:
        start, end = PERIODS[text]
        return Period(text, float(seconds_of(start)), float(seconds_of(end)))
    if text in WINDOW_NAMES:
        # Its dates depend on the weather, which this function does not know.
        raise SettingsError(f"period {text!r} is chosen from the weather: resolve it first with "
                            f"pyctrl.neighborhood.windows.resolve_period(text, weather) (the `pyctrl neighborhood` "
                            f"commands do), which gives {text}{LABEL_SEP}START:END")
    if LABEL_SEP in text:
        name, _, dates = text.partition(LABEL_SEP)
        if name not in WINDOW_NAMES:
            raise SettingsError(f"period {text!r}: {name!r} before {LABEL_SEP!r} is no window name "
                                f"({', '.join(WINDOW_NAMES)}); a period is {FORMS}")
        if dates.strip() in PERIODS or LABEL_SEP in dates or ":" not in dates:
            raise SettingsError(f"period {text!r}: after {name}{LABEL_SEP} come its dates as START:END")
        # The label names the window, the dates place it: the Period is that of the dates,
        # its name the whole text (folders and summaries then show both).
        dated = parse_period(dates)
        return Period(text, dated.start, dated.stop)
    first, sep, last = text.partition(":")
    if not sep:
        raise SettingsError(f"period {text!r} is not one of the accepted forms: {FORMS}")
    start_date = parse_date(first, f"period {text!r}: START")
    end_date = parse_date(last, f"period {text!r}: END")
    # Compared as typed: mapping both onto the typical year first would make the years vanish
    # (2012-03-18:2011-03-21 and 2011-03-18:2012-03-21 both looked like three days).
    if end_date <= start_date:
        raise SettingsError(f"period {text!r}: END {end_date.isoformat()} is not after START "
                            f"{start_date.isoformat()} (END is exclusive); a period is {FORMS}")
    if end_date > _one_year_after(start_date):
        raise SettingsError(f"period {text!r}: END {end_date.isoformat()} is more than one year after START "
                            f"{start_date.isoformat()}; a period is at most one typical year")
    start = seconds_of(start_date)
    if end_date.year == start_date.year:
        stop = seconds_of(end_date)
    elif end_date.month == 1 and end_date.day == 1:
        stop = YEAR_DAYS * DAY_S  # up to the end of the typical year
    else:
        raise SettingsError(f"period {text!r} runs past 31 December into {end_date.year}: the typical year ends "
                            f"there, so end it at {start_date.year + 1}-01-01 or give two periods")
    return Period(text, float(start), float(stop))


def split_label(text):
    """(window name, "START:END") of a labelled period "NAME@START:END", else (None, text)."""
    name, sep, dates = str(text).strip().partition(LABEL_SEP)
    return (name, dates) if sep and name in WINDOW_NAMES else (None, str(text).strip())
