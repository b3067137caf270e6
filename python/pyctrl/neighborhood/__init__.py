# SPDX-License-Identifier: BSD-3-Clause
"""The neighbourhood case study: 33 dwellings with heat pumps, DHW tanks and PV on the IEEE 34-node LV feeder."""


def __getattr__(name):
    # feeder_voltages loads the C feeder through cffi: only when asked for,
    # since controllers import this package inside a running simulation.
    if name in ("feeder_voltages", "feeder_solution"):
        from . import feeder
        return getattr(feeder, name)
    raise AttributeError(f"module 'pyctrl.neighborhood' has no attribute {name!r}")
