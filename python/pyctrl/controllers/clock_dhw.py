# SPDX-License-Identifier: BSD-3-Clause
"""Clock_DHW: the reference hysteresis with the set temperature raised by
delta_T between 12:00 and 16:00 (paper, Table 3), when PV output peaks."""
from ..errors import SettingsError
from ._dhw import DHWController, TankHysteresis, dwellings, number, reject_unknown

DAY = 86400.0


class ClockDHW(DHWController):
    """Time-of-day rule (short name ``clock_dhw``).

    Each tank follows the reference hysteresis (on below ``low``, off above
    ``high``, else kept; initially off).  While the time of day is in
    [``start_hour``, ``end_hour``) both thresholds are raised by
    ``delta_T``, so the tanks store more heat while the sun shines.  The
    time of day is ``t mod 86400`` (t is seconds since 1 January 00:00).

    Settings
    --------
    delta_T : float, required
        K added to the set temperature while active (the paper's figure
        labels: ``delta_T`` above 55 degC).  >= 0.
    start_hour, end_hour : float, default 12.0 and 16.0
        Hours of the day the rule is active, start inclusive, end exclusive.
    low, high : float, default 53.0 and 55.0
        degC, the reference band outside the active hours.
    n_dwellings : int, default 33
        Number of dwellings; fixes nu = 2 + 8 n and ny = n.
    """

    SETTINGS = ("delta_T", "start_hour", "end_hour", "low", "high", "n_dwellings")

    def __init__(self, delta_T=None, start_hour=12.0, end_hour=16.0, low=53.0, high=55.0,
                 n_dwellings=33, **unknown):
        reject_unknown("ClockDHW", unknown, self.SETTINGS)
        if delta_T is None:
            raise SettingsError("ClockDHW: setting 'delta_T' is required (K the set temperature "
                                "is raised between start_hour and end_hour, e.g. 5)")
        self.delta_T = number("ClockDHW", "delta_T", delta_T, nonnegative=True)
        self.start_hour = number("ClockDHW", "start_hour", start_hour)
        self.end_hour = number("ClockDHW", "end_hour", end_hour)
        if not 0.0 <= self.start_hour < self.end_hour <= 24.0:
            raise SettingsError(f"ClockDHW: need 0 <= start_hour < end_hour <= 24, got "
                                f"{self.start_hour!r} and {self.end_hour!r}")
        low = number("ClockDHW", "low", low)
        high = number("ClockDHW", "high", high)
        if not low < high:
            raise SettingsError(f"ClockDHW: low must be < high, got low={low!r} and high={high!r}")
        self._init_interface(dwellings("ClockDHW", n_dwellings))
        self.rule = TankHysteresis(self.n_dwellings, low, high)
        self._start = self.start_hour * 3600.0
        self._end = self.end_hour * 3600.0

    def active(self, t):
        """True while the set temperature is raised at time ``t`` (s)."""
        tod = t % DAY
        return self._start <= tod < self._end

    def exchange(self, t, u):
        m = self._measurements(t, u)
        shift = self.delta_T if self.active(t) else 0.0
        return self.rule.update(m.T_top, shift).astype(float)
