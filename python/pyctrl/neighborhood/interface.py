# SPDX-License-Identifier: BSD-3-Clause
"""The controller interface of the neighbourhood: the one definition of what a
neighbourhood controller measures and commands, in which order and unit.

The C plant (csrc/models/neighborhood) declares the same lists; a test checks
that ``pyctrl-sim neighborhood --describe`` agrees with :func:`measurement_names`
and :func:`command_names`.  Controllers never index ``u`` by hand: they use
:class:`Measurements` (``m = Measurements(u); m.T_top[k]``).

Layout of u (measurements), all float64:

    [time, T_out, <quantity 1 for dwellings 1..N>, <quantity 2 for 1..N>, ...]

grouped by quantity, so each quantity is one contiguous slice of N values.
Dwelling k (0-based) sits at feeder node k + 2.  Layout of y (commands):
``dhw_cmd`` for dwellings 1..N.
"""
from dataclasses import dataclass

import numpy as np

#: Dwellings of the case study, at nodes 2..34 of the IEEE 34-node LV feeder.
N_DWELLINGS = 33
N_NODES = 34


@dataclass(frozen=True)
class Signal:
    name: str
    unit: str
    description: str


#: Measurements of the whole neighbourhood, first in u.
GLOBAL_MEASUREMENTS = (
    Signal("time", "s", "simulation time"),
    Signal("T_out", "degC", "outdoor air temperature"),
)

#: Measurements per dwelling, each a block of N values in u, in this order.
DWELLING_MEASUREMENTS = (
    Signal("T_top", "degC", "DHW tank temperature at the top sensor (layer 1 of 10)"),
    Signal("T_bottom", "degC", "DHW tank temperature at the bottom sensor (layer 8 of 10)"),
    Signal("V", "V", "voltage magnitude at the dwelling's feeder connection"),
    Signal("P_pv", "W", "PV power injected by the inverter (0 while it is tripped)"),
    Signal("pv_on", "1", "1 while the PV inverter is connected, 0 while tripped"),
    Signal("P_load", "W", "household (appliance and lighting) electric power"),
    Signal("P_hp", "W", "heat pump electric power"),
    Signal("dhw_cmd", "1", "DHW command in force (1: heat pump charges the tank)"),
)

#: Commands per dwelling, each a block of N values in y.
DWELLING_COMMANDS = (
    Signal("dhw_cmd", "1", "1: the heat pump charges the DHW tank; 0: it serves the floor heating"),
)


def measurement_names(n=N_DWELLINGS):
    """Names of u in order: "time", "T_out", then "T_top[1]" ... "dhw_cmd[n]"."""
    names = [s.name for s in GLOBAL_MEASUREMENTS]
    for s in DWELLING_MEASUREMENTS:
        names += [f"{s.name}[{k}]" for k in range(1, n + 1)]
    return names


def command_names(n=N_DWELLINGS):
    """Names of y in order: "dhw_cmd[1]" ... "dhw_cmd[n]"."""
    return [f"{s.name}[{k}]" for s in DWELLING_COMMANDS for k in range(1, n + 1)]


def n_measurements(n=N_DWELLINGS):
    return len(GLOBAL_MEASUREMENTS) + n * len(DWELLING_MEASUREMENTS)


def n_commands(n=N_DWELLINGS):
    return n * len(DWELLING_COMMANDS)


def dwellings_from_nu(nu):
    """The number of dwellings a measurement vector of length nu describes."""
    per = len(DWELLING_MEASUREMENTS)
    n, rest = divmod(nu - len(GLOBAL_MEASUREMENTS), per)
    if rest or n < 0:
        raise ValueError(f"{nu} measurements do not fit the neighbourhood interface "
                         f"({len(GLOBAL_MEASUREMENTS)} + {per} per dwelling)")
    return n


class Measurements:
    """Named, zero-copy views into one measurement vector u.

    ``m.time`` and ``m.T_out`` are floats; every per-dwelling quantity is a
    numpy view of N values (``m.T_top``, ``m.V``, ...).
    """

    __slots__ = ("u", "n") + tuple(s.name for s in GLOBAL_MEASUREMENTS) + tuple(
        s.name for s in DWELLING_MEASUREMENTS)

    def __init__(self, u, n=None):
        u = np.asarray(u, dtype=np.float64)
        n = dwellings_from_nu(len(u)) if n is None else n
        if len(u) != n_measurements(n):
            raise ValueError(f"got {len(u)} measurements, expected {n_measurements(n)} for {n} dwellings")
        self.u = u
        self.n = n
        g = len(GLOBAL_MEASUREMENTS)
        for i, s in enumerate(GLOBAL_MEASUREMENTS):
            setattr(self, s.name, float(u[i]))
        for j, s in enumerate(DWELLING_MEASUREMENTS):
            setattr(self, s.name, u[g + j * n: g + (j + 1) * n])


def pack_measurements(n=N_DWELLINGS, **values):
    """Build a u vector from named values (scalars or length-n arrays); for tests
    and synthetic measurements.  Missing quantities are zero."""
    u = np.zeros(n_measurements(n))
    g = len(GLOBAL_MEASUREMENTS)
    for i, s in enumerate(GLOBAL_MEASUREMENTS):
        u[i] = values.pop(s.name, 0.0)
    for j, s in enumerate(DWELLING_MEASUREMENTS):
        u[g + j * n: g + (j + 1) * n] = values.pop(s.name, 0.0)
    if values:
        raise KeyError(f"unknown measurement(s): {', '.join(sorted(values))}")
    return u
