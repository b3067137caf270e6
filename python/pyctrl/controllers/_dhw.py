# SPDX-License-Identifier: BSD-3-Clause
"""What the DHW controllers of the neighbourhood share: settings checks, the
interface names, and the per-tank set-point hysteresis of the reference rule.

Every one of them is a pyctrl target with nu = n_measurements(n) inputs and
ny = n_commands(n) outputs of :mod:`pyctrl.neighborhood.interface`.
"""
import math

import numpy as np

from ..errors import SettingsError
from ..neighborhood import interface


def number(owner, name, value, *, positive=False, nonnegative=False):
    """``value`` as a finite float, or a SettingsError naming ``owner`` and the setting."""
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise SettingsError(f"{owner}: setting {name!r} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise SettingsError(f"{owner}: setting {name!r} must be finite, got {value!r}")
    if positive and not value > 0:
        raise SettingsError(f"{owner}: setting {name!r} must be > 0, got {value!r}")
    if nonnegative and value < 0:
        raise SettingsError(f"{owner}: setting {name!r} must be >= 0, got {value!r}")
    return value


def dwellings(owner, n):
    if isinstance(n, bool) or not isinstance(n, (int, np.integer)) or n < 1:
        raise SettingsError(f"{owner}: setting 'n_dwellings' must be a positive integer, got {n!r}")
    return int(n)


def reject_unknown(owner, unknown, known):
    if unknown:
        raise SettingsError(f"{owner}: unknown setting(s) {', '.join(sorted(map(repr, unknown)))}; "
                            f"known: {', '.join(known)}")


class TankHysteresis:
    """On below ``low + shift``, off above ``high + shift``, else unchanged, per tank.

    The rule of the reference strategy (and of C's native:dhw_reference):
    initial state off, a NaN temperature keeps the state.  ``shift`` (K, a
    scalar or one value per tank) raises the set temperature.
    """

    __slots__ = ("low", "high", "on")

    def __init__(self, n, low, high):
        self.low = low
        self.high = high
        self.on = np.zeros(n, dtype=bool)

    def update(self, T, shift=0.0):
        if isinstance(shift, float) and shift == 0.0:
            lo, hi = self.low, self.high
        else:
            lo, hi = self.low + shift, self.high + shift
        # Written so that NaN (neither below nor above) keeps the state.
        self.on = (T < lo) | (self.on & ~(T > hi))
        return self.on


class DHWController:
    """Base of the neighbourhood DHW controllers: interface names and sizes."""

    def _init_interface(self, n):
        self.n_dwellings = n
        self.inputs = tuple(interface.measurement_names(n))
        self.outputs = tuple(interface.command_names(n))
        self._nu = interface.n_measurements(n)

    def _measurements(self, t, u):
        if len(u) != self._nu:
            raise ValueError(f"{type(self).__name__} at t={t:g} s: got {len(u)} measurements, "
                             f"expected {self._nu} for {self.n_dwellings} dwellings")
        return interface.Measurements(u, self.n_dwellings)

    def close(self):
        pass
