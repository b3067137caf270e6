# SPDX-License-Identifier: BSD-3-Clause
"""Excitation: a seeded random on/off sequence for identifying the MPC's tank model.

Why.  Under the reference hysteresis a heat pump switches on *because* a draw has just
cooled its tank, so the charging power u is correlated with the draws the aggregated model
does not see, and a least-squares c is biased towards 0 (issue 19, review MEDIUM 2).  This
controller commands the heat pumps from a sequence drawn before the run and independent of
the plant, so u carries no information about the draws; only a safety guard on each tank's
top temperature overrides it.

The sequence (stated precisely, all lengths in ``slot`` = 900 s steps, the MPC's period):

- one neighbourhood sequence of alternating off and on segments, drawn with
  ``numpy.random.default_rng([SEED_TAG, seed])``: each off segment lasts a whole number of
  slots uniform in [off_min, off_max], each on segment one uniform in [on_min, on_max]
  (default off 2-8 h, on 1-2 h: a minimum dwell of 1 h, and a duty cycle of about 25 %,
  close to what the tanks' draws need, so the guard rarely acts); the first segment is
  off, of a length uniform in [0, off_max] so the phase is random too;
- dwelling k follows it delayed by ``offset_k`` slots, uniform in [0, spread] from the same
  generator, so that the 33 heat pumps do not all switch at one instant.

One sequence for all dwellings rather than 33 independent ones: the model is of the
aggregate (the mean of 33 tanks against the total power), and the sum of 33 independent
sequences is nearly constant (its relative spread is about 1/sqrt(33 duty)), which leaves
c and a collinear; a common sequence moves the total power between 0 and all heat pumps.

The guard (per tank, a hysteresis that overrides the sequence): below ``guard_low`` (45 degC,
the comfort floor of a draw) the heat pump is forced on until the top temperature is back
above ``guard_low_release``; above ``guard_high`` (62 degC) it is forced off until the top
temperature is below ``guard_high_release``.  The guard is the only feedback from the
tanks; its commands are counted in ``self.guard_steps``.
"""
import math

import numpy as np

from ..errors import SettingsError
from ._dhw import DHWController, dwellings, number, reject_unknown

#: Mixed into the seed so that the excitation's random numbers are not those of a scenario
#: generator that also seeds numpy with the bare seed.
SEED_TAG = 0x45584349  # "EXCI"


def _slots(owner, name, value):
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise SettingsError(f"{owner}: setting {name!r} must be an integer >= 0 (slots), got {value!r}")
    return int(value)


def sequence(n_slots, seed=0, on_min=4, on_max=8, off_min=8, off_max=32):
    """The neighbourhood on/off sequence: ``n_slots`` booleans (module docstring)."""
    rng = np.random.default_rng([SEED_TAG, int(seed)])
    out = np.zeros(n_slots, dtype=bool)
    i = int(rng.integers(0, off_max + 1))       # the first off segment: random phase
    on = True
    while i < n_slots:
        n = int(rng.integers(on_min, on_max + 1)) if on else int(rng.integers(off_min, off_max + 1))
        out[i:i + n] = on
        i += max(n, 1)
        on = not on
    return out, rng


class Excitation(DHWController):
    """Seeded random on/off charging with a comfort/maximum guard (module docstring).

    Settings
    --------
    seed : int, default 0
        Seed of the sequence (the identification uses the scenario's seed).
    slot : float, default 900.0
        s, the length of a slot (the MPC's period).
    on_min, on_max, off_min, off_max : int, default 4, 8, 8, 32
        Slots, the ranges of the on and off segments' lengths.
    spread : int, default 4
        Slots, the largest per-dwelling delay of the sequence.
    days : float, default 14.0
        Length of the sequence drawn at the start; beyond it the sequence repeats.
    guard_low, guard_low_release, guard_high, guard_high_release : float,
        default 45, 48, 62, 59 degC (top temperature).
    n_dwellings : int, default 33
    """

    SETTINGS = ("seed", "slot", "on_min", "on_max", "off_min", "off_max", "spread", "days",
                "guard_low", "guard_low_release", "guard_high", "guard_high_release", "n_dwellings")

    def __init__(self, seed=0, slot=900.0, on_min=4, on_max=8, off_min=8, off_max=32, spread=4,
                 days=14.0, guard_low=45.0, guard_low_release=48.0, guard_high=62.0,
                 guard_high_release=59.0, n_dwellings=33, **unknown):
        reject_unknown("Excitation", unknown, self.SETTINGS)
        if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)):
            raise SettingsError(f"Excitation: setting 'seed' must be an integer, got {seed!r}")
        self.slot = number("Excitation", "slot", slot, positive=True)
        lens = {k: _slots("Excitation", k, v) for k, v in
                dict(on_min=on_min, on_max=on_max, off_min=off_min, off_max=off_max, spread=spread).items()}
        if not (1 <= lens["on_min"] <= lens["on_max"] and 1 <= lens["off_min"] <= lens["off_max"]):
            raise SettingsError(f"Excitation: need 1 <= on_min <= on_max and 1 <= off_min <= off_max, got {lens}")
        days = number("Excitation", "days", days, positive=True)
        g = [number("Excitation", k, v) for k, v in (("guard_low", guard_low), ("guard_low_release", guard_low_release),
                                                    ("guard_high_release", guard_high_release), ("guard_high", guard_high))]
        if not g[0] <= g[1] < g[2] <= g[3]:
            raise SettingsError("Excitation: need guard_low <= guard_low_release < guard_high_release <= guard_high, "
                                f"got {g}")
        self.guard_low, self.guard_low_release, self.guard_high_release, self.guard_high = g
        self._init_interface(dwellings("Excitation", n_dwellings))
        n_slots = int(math.ceil(days * 86400.0 / self.slot)) + lens["spread"]
        common, rng = sequence(n_slots, int(seed), lens["on_min"], lens["on_max"], lens["off_min"], lens["off_max"])
        self.offsets = rng.integers(0, lens["spread"] + 1, size=self.n_dwellings)
        # plan[j, k]: dwelling k in slot j, the common sequence delayed by its offset.
        idx = np.arange(n_slots)[:, None] - self.offsets[None, :]
        self.plan = np.where(idx >= 0, common[np.clip(idx, 0, None)], False)
        self.forced_on = np.zeros(self.n_dwellings, dtype=bool)
        self.forced_off = np.zeros(self.n_dwellings, dtype=bool)
        self.guard_steps = 0      # (call, dwelling) pairs where the guard overrode the sequence
        self.calls = 0
        self._t0 = None

    def exchange(self, t, u):
        m = self._measurements(t, u)
        if self._t0 is None:
            self._t0 = float(t)
        j = int((float(t) - self._t0 + 1e-6) // self.slot) % len(self.plan)
        want = self.plan[j]
        T = m.T_top
        # Hysteresis guards, written so that a NaN temperature keeps the guard's state.
        self.forced_on = (T < self.guard_low) | (self.forced_on & ~(T > self.guard_low_release))
        self.forced_off = (T > self.guard_high) | (self.forced_off & ~(T < self.guard_high_release))
        y = np.where(self.forced_on, True, np.where(self.forced_off, False, want))
        self.guard_steps += int(np.sum(y != want))
        self.calls += 1
        return y.astype(float)


__all__ = ["Excitation", "sequence"]
