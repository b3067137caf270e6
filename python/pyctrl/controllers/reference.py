# SPDX-License-Identifier: BSD-3-Clause
"""Reference: the 53-55 degC hysteresis on every DHW tank's top temperature.

The baseline of the paper's loss-benefit space, and the same rule as C's
native:dhw_reference: per tank, on below ``low``, off above ``high``,
otherwise unchanged; initially off; a NaN temperature keeps the state.
"""
from ..errors import SettingsError
from ._dhw import DHWController, TankHysteresis, dwellings, number, reject_unknown


class Reference(DHWController):
    """Hysteresis on each tank's top temperature (short name ``reference``).

    Settings
    --------
    low : float, default 53.0
        degC; a tank whose top temperature T_top is below it is charged (command 1).
    high : float, default 55.0
        degC; above it charging stops (command 0).  Between the two the
        command is kept.
    n_dwellings : int, default 33
        Number of dwellings; fixes nu = 2 + 8 n and ny = n.

    Inputs are the neighbourhood measurements, outputs ``dhw_cmd[1..n]``.
    """

    SETTINGS = ("low", "high", "n_dwellings")

    def __init__(self, low=53.0, high=55.0, n_dwellings=33, **unknown):
        reject_unknown("Reference", unknown, self.SETTINGS)
        low = number("Reference", "low", low)
        high = number("Reference", "high", high)
        if not low < high:
            raise SettingsError(f"Reference: low must be < high, got low={low!r} and high={high!r}")
        self._init_interface(dwellings("Reference", n_dwellings))
        self.rule = TankHysteresis(self.n_dwellings, low, high)

    def exchange(self, t, u):
        m = self._measurements(t, u)
        return self.rule.update(m.T_top).astype(float)

