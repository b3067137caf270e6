# SPDX-License-Identifier: BSD-3-Clause
"""Hysteresis (two-point, on/off) controller, element for element.

Must behave exactly like the C controller native:hysteresis of pyctrl-sim:
for each input i at each exchange,

    if u[i] < low:    on[i] = True
    elif u[i] > high: on[i] = False      (otherwise on[i] is kept)
    y[i] = 1.0 if on[i] else 0.0

so a NaN input keeps the state.  It runs 10^4 to 10^7 times per
simulation, so the settings are checked once in __init__, and the usual
case of a few inputs takes a pure-Python path (numpy's per-call overhead on
a small array is several times the work).
"""
import math

import numpy as np

from ..controller import Controller
from ..errors import SettingsError



def _number(name, value):
    # bool is an int in Python, but "low": true is a mistake, not 1.0.
    if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
        raise SettingsError(f"Hysteresis: setting {name!r} must be a number, got {value!r}")
    value = float(value)
    if not math.isfinite(value):
        raise SettingsError(f"Hysteresis: setting {name!r} must be finite, got {value!r}")
    return value


# Up to this many inputs, a loop over Python floats is faster than numpy, whose
# per-call overhead (about 1 us for each of the five array operations) is the whole
# cost at the sizes of a building model: 0.6 us against 3-4 us at 3 inputs, and
# the two meet at about 35 inputs (timeit, Python 3.11).
_LOOP_MAX = 32


class Hysteresis(Controller):
    """On below ``low``, off above ``high``, unchanged in between.

    Settings: ``low`` (default 20.0), ``high`` (default 21.0), ``initial``
    (the "on" state before the first exchange, default False).  Any number
    of inputs; output i is 1.0 or 0.0 for input i.
    """

    SETTINGS = ("low", "high", "initial")

    def __init__(self, low=20.0, high=21.0, initial=False, **unknown):
        if unknown:
            raise SettingsError(
                f"Hysteresis: unknown setting(s) {', '.join(sorted(map(repr, unknown)))}; "
                f"known: {', '.join(self.SETTINGS)}")
        super().__init__()
        low = _number("low", low)
        high = _number("high", high)
        if low >= high:
            raise SettingsError(f"Hysteresis: low must be < high, got low={low!r} and high={high!r}")
        if not isinstance(initial, (bool, np.bool_)):
            raise SettingsError(f"Hysteresis: setting 'initial' must be true or false, got {initial!r}")
        self.low = low
        self.high = high
        self.initial = bool(initial)
        self._n = None          # number of inputs, fixed by the first exchange
        self._on = None         # the states: a list of bools, or a bool array above _LOOP_MAX inputs

    @property
    def on(self):
        """The current on/off states (a copy), or None before the first exchange."""
        if self._n is None:
            return None
        return np.array(self._on, dtype=bool)

    def exchange(self, t, u):
        n = self._n
        if n is None:
            n = self._start(u)
        if n > _LOOP_MAX:
            return self._exchange_vector(u)
        # libpyctrl passes a read-only float64 ndarray; tolist() gives Python floats,
        # which compare several times faster than numpy scalars.
        if type(u) is np.ndarray and u.ndim == 1:
            x = u.tolist()
        else:
            x = self._flat(u).tolist()
        if len(x) != n:
            raise ValueError(f"Hysteresis: got {len(x)} inputs, but the first exchange had {n}")
        on = self._on
        low = self.low
        high = self.high
        # "below low: on; above high: off; else keep": a NaN is neither, so it keeps the state.
        if n == 1:
            v = x[0]
            if v < low:
                on[0] = True
            elif v > high:
                on[0] = False
            # A list of floats is libpyctrl's cheapest return value.
            return [1.0] if on[0] else [0.0]
        for i in range(n):
            v = x[i]
            if v < low:
                on[i] = True
            elif v > high:
                on[i] = False
        return [1.0 if s else 0.0 for s in on]

    @staticmethod
    def _flat(u):
        u = np.asarray(u, dtype=np.float64)
        if u.ndim != 1:
            raise ValueError(f"Hysteresis: inputs must be a flat sequence, got shape {u.shape}")
        return u

    def _start(self, u):
        # The first exchange fixes the number of inputs.  It sets up the state
        # and lets the caller go on with this same sample: calling
        # self.exchange again from here would make a subclass that overrides
        # exchange (to log or count) see the first sample twice.
        self._n = self._flat(u).shape[0]
        if self._n > _LOOP_MAX:
            self._on = np.full(self._n, self.initial, dtype=bool)
        else:
            self._on = [self.initial] * self._n
        return self._n

    def _exchange_vector(self, u):
        u = self._flat(u)
        if u.shape[0] != self._n:
            raise ValueError(f"Hysteresis: got {u.shape[0]} inputs, but the first exchange had {self._n}")
        # The same rule on arrays, written so that NaN (neither below nor above) keeps the state.
        self._on = (u < self.low) | (self._on & ~(u > self.high))
        return self._on.astype(np.float64)

    def __repr__(self):
        return f"Hysteresis(low={self.low!r}, high={self.high!r}, initial={self.initial!r})"
