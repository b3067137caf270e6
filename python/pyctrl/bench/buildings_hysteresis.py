# SPDX-License-Identifier: BSD-3-Clause
"""The benchmark's 20/21 degC hysteresis for the Buildings library's Python coupling (method omc_buildings).

``Buildings.Utilities.IO.Python_3_12.Functions.exchange`` imports a module
by name and calls one of its functions at every sample.  It keeps no Python
object alive between calls by itself; with ``passPythonObject = true`` it
passes what the previous call returned as the last argument (``None`` at the
first call) and expects it back as the last element of the returned list.
So the controller's state (one on/off flag per input) travels through that
argument:

- one input:  ``hysteresis(u, state) -> [y, state]`` with ``u`` and ``y`` floats;
- n inputs:   ``hysteresis([u1, ..., un], state) -> [[y1, ..., yn], state]``.

Buildings calls it with an isolated interpreter (``PyConfig.isolated``) whose
``sys.path`` gets only ``PYTHONPATH`` and Buildings' own Python sources, so this
file imports nothing, not even pyctrl or numpy: the benchmark puts this folder
on ``PYTHONPATH`` and names the module ``buildings_hysteresis``.  The law is the
one of :class:`pyctrl.controllers.Hysteresis` and ``PyCtrl.Blocks.SampledHysteresis``:
on below ``LOW``, off above ``HIGH``, unchanged in between (and for NaN), off
before the first sample.
"""

#: The benchmark's band (pyctrl.bench.methods.SETTINGS; a test checks they agree).
LOW = 20.0
HIGH = 21.0


def _step(on, x):
    if x < LOW:
        return True
    if x > HIGH:
        return False
    return on


def hysteresis(u, state):
    """One sample: ``u`` a float or a list of floats, ``state`` None or the list of flags returned last time."""
    scalar = isinstance(u, float)
    xs = [u] if scalar else u
    if state is None:
        state = [False] * len(xs)
    # The same list is updated and handed back at every call: Buildings
    # releases a reference to the object it passes in that it never took
    # (and keeps the list it got back without one), so an object returned
    # anew at each call would be freed while Buildings still points to it.
    for i, x in enumerate(xs):
        state[i] = _step(state[i], x)
    y = [1.0 if on else 0.0 for on in state]
    return [y[0] if scalar else y, state]
