# SPDX-License-Identifier: BSD-3-Clause
"""How far two runs of the same case are apart: their metrics, and the instants at which the
DHW commands switch.  Used to check that a change of integrator (or tolerance) leaves the
results where they were (``bench/integrator_agreement.py`` and its test).

A switching is a change of ``dhw_cmd[k]`` (read as the plant reads it, >= 0.5 charges the
tank) between two consecutive rows; it is *matched* in another run when that run has a
switching of the same dwelling in the same direction at most ``within`` rows away.
"""
import numpy as np

#: Metrics never compared: the run's own wall time, and the energy account's residual (a
#: rounding-level number, about 1e-10 kWh, whose relative change means nothing).
NOT_COMPARED = frozenset({"wall_s", "energy_account_residual_kwh"})


def switchings(result):
    """The set of (dwelling, row index, direction) of every switching in a Result."""
    out = set()
    k = 1
    while f"dhw_cmd[{k}]" in result:
        on = np.asarray(result[f"dhw_cmd[{k}]"]) >= 0.5
        for i in np.flatnonzero(on[1:] != on[:-1]):
            out.add((k, int(i), bool(on[i + 1])))
        k += 1
    return out


def matched(a, b, within=1):
    """How many switchings of ``a`` have one in ``b`` of the same dwelling and direction at most
    ``within`` rows away."""
    return sum(1 for (k, i, up) in a if any((k, i + d, up) in b for d in range(-within, within + 1)))


#: Below these magnitudes a metric is compared to the floor rather than to itself, by the end
#: of its name: an energy or a degree-hour sum near zero (a day without a cold zone, a window
#: whose stored heat barely changed) would otherwise make 1e-5 kWh look like 0.1 %.  Counts
#: (draws, trips), powers, voltages and shares have none.
FLOORS = {"_kwh": 1.0, "_kh": 1.0}


def relative_differences(a, b):
    """{metric: |a - b| / max(|b|, floor)} over the numeric metrics both dicts have (0.0 when
    equal; inf when b and the floor are 0 and a is not), leaving out :data:`NOT_COMPARED`;
    the floor is :data:`FLOORS` by the end of the metric's name, else 0."""
    out = {}
    for key, vb in b.items():
        va = a.get(key)
        if key in NOT_COMPARED or not _number(va) or not _number(vb):
            continue
        scale = max(abs(vb), next((f for end, f in FLOORS.items() if key.endswith(end)), 0.0))
        out[key] = 0.0 if va == vb else (abs(va - vb) / scale if scale > 0 else float("inf"))
    return out


def _number(v):
    return isinstance(v, (int, float)) and not isinstance(v, bool) and np.isfinite(v)
