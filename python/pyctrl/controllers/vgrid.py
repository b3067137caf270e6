# SPDX-License-Identifier: BSD-3-Clause
"""VGrid_var: the reference hysteresis with the set temperature raised by
delta_T in every dwelling whose connection voltage exceeds V_lim (paper,
Table 3): the tank absorbs power exactly where the feeder's voltage is high."""
from ..errors import SettingsError
from ._dhw import DHWController, TankHysteresis, dwellings, number, reject_unknown


class VGridVar(DHWController):
    """Voltage rule (short name ``vgrid_var``).

    Each tank follows the reference hysteresis (on below ``low``, off above
    ``high``, else kept; initially off).  In each sample where the measured
    voltage ``V[k]`` at dwelling k's connection is strictly above ``V_lim``,
    that tank's thresholds are raised by ``delta_T``.  The rule is
    re-evaluated every call: once the heat pump's own load pulls the voltage
    back under V_lim the reference band applies again, as in the paper.

    Settings
    --------
    delta_T : float, required
        K added to the set temperature while the voltage is high (relative
        to 55 degC in the paper's figure labels).  >= 0.
    V_lim : float, default 251.0
        V, 2 V below the inverters' 253 V trip (EN 50438) as a safety margin.
    low, high : float, default 53.0 and 55.0
        degC, the reference band.
    n_dwellings : int, default 33
        Number of dwellings; fixes nu = 2 + 8 n and ny = n.
    """

    SETTINGS = ("delta_T", "V_lim", "low", "high", "n_dwellings")

    def __init__(self, delta_T=None, V_lim=251.0, low=53.0, high=55.0, n_dwellings=33, **unknown):
        reject_unknown("VGridVar", unknown, self.SETTINGS)
        if delta_T is None:
            raise SettingsError("VGridVar: setting 'delta_T' is required (K the set temperature is "
                                "raised while the voltage exceeds V_lim, e.g. 5)")
        self.delta_T = number("VGridVar", "delta_T", delta_T, nonnegative=True)
        self.V_lim = number("VGridVar", "V_lim", V_lim, positive=True)
        low = number("VGridVar", "low", low)
        high = number("VGridVar", "high", high)
        if not low < high:
            raise SettingsError(f"VGridVar: low must be < high, got low={low!r} and high={high!r}")
        self._init_interface(dwellings("VGridVar", n_dwellings))
        self.rule = TankHysteresis(self.n_dwellings, low, high)

    def exchange(self, t, u):
        m = self._measurements(t, u)
        shift = (m.V > self.V_lim) * self.delta_T
        return self.rule.update(m.T_top, shift).astype(float)
