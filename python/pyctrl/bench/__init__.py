# SPDX-License-Identifier: BSD-3-Clause
"""Benchmarks of pyctrl against the other ways of coupling Python control to a simulation (issue #4).

- :mod:`pyctrl.bench.coupling`: ``pyctrl bench coupling``, the paper's Figures 1, 3 and 4 for the
  "building" and "hydronic" models and five coupling methods (see :mod:`pyctrl.bench.methods`).
- :mod:`pyctrl.bench.micro`: ``pyctrl bench micro``, the cost of one exchange per coupling mechanism.
- :mod:`pyctrl.bench.onecall`: the one-call-per-process script of method 3.
- :mod:`pyctrl.bench.omc`: the OpenModelica methods (omc_native, omc_pyctrl, omc_buildings) and
  ``pyctrl bench calls``, the cost per call at 10^4..10^6 calls in omc.
- :mod:`pyctrl.bench.buildings_hysteresis`: the hysteresis as a function for the Buildings library.

Kept import-light: the command line imports this package to build its parser.
"""

#: The paper's communication steps (s), models and every method, in plot order.
DEFAULT_STEPS = (60.0, 120.0, 900.0, 1800.0, 3600.0)
DEFAULT_MODELS = ("building", "hydronic")
DEFAULT_METHODS = ("native", "pyctrl", "pyctrl_inprocess", "spawn", "fmu", "restart", "omc_native", "omc_pyctrl",
                   "omc_buildings")
