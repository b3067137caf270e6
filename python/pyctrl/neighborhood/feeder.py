# SPDX-License-Identifier: BSD-3-Clause
"""The neighbourhood's LV feeder as a function: the same C backward-forward
sweep the ``neighborhood`` plant solves (csrc/models/neighborhood/feeder.c),
called through cffi on libpyctrl_sim (``pyctrl_feeder_solve`` in
csrc/include/pyctrl_feeder.h).

The feeder is the IEEE 34-node LV feeder in IDEAS' single-phase
representation: node 1 is the feeder head at the 230 V source, dwellings sit
at nodes 2..34, each branch has the loop impedance 2(R + jX)L/3 of its
cable, and injections are active power at unity power factor.

Useful for hosting-capacity studies and for controllers that predict
voltages::

    from pyctrl.neighborhood.feeder import feeder_voltages
    v = feeder_voltages(p)        # p: 34 net injections in W, export positive
"""
import math
from dataclasses import dataclass

import numpy as np

from .._clib import load_sim

#: Nodes of the feeder; index i of every array is node i + 1.
N_NODES = 34
#: Source voltage of the plant and of :func:`feeder_voltages`, V.
V_SOURCE = 230.0

# Kept identical to csrc/include/pyctrl_feeder.h (ABI mode trusts it).
_CDEF = """
int pyctrl_feeder_voltages(const double *p_injection_w, int n_nodes, double *v_out);
int pyctrl_feeder_solve(const double *p_injection_w, int n_nodes, double v_source, double *v_out,
                        double *i_out, double *loss_w);
const char *pyctrl_sim_last_error(void);
"""

def _load():
    return load_sim(_CDEF, "pyctrl.neighborhood.feeder")


@dataclass(frozen=True)
class FeederSolution:
    """Steady state of the feeder for one set of injections.

    Attributes
    ----------
    voltages : numpy.ndarray
        34 voltage magnitudes in V, node 1 first.
    currents : numpy.ndarray
        34 current magnitudes in A: ``currents[i]`` flows into node i + 1
        from its parent (``currents[0]``: from the source into the head).
    loss_w : float
        Ohmic losses of all branches, sum of |I|^2 R_loop, in W.
    """

    voltages: np.ndarray
    currents: np.ndarray
    loss_w: float


def _injections(p_injection_w):
    p = np.ascontiguousarray(p_injection_w, dtype=np.float64)
    if p.shape != (N_NODES,):
        raise ValueError(f"feeder: expected {N_NODES} injections (nodes 1..{N_NODES}, W), got shape {p.shape}")
    if not np.all(np.isfinite(p)):
        bad = int(np.flatnonzero(~np.isfinite(p))[0]) + 1
        raise ValueError(f"feeder: injection at node {bad} is not finite ({p[bad - 1]!r} W)")
    return p


def feeder_solution(p_injection_w, v_source=V_SOURCE):
    """Solve the feeder for net active-power injections.

    Parameters
    ----------
    p_injection_w : array_like
        34 values in W for nodes 1..34, positive for export (PV surplus),
        negative for consumption; node 1 is the feeder head.
    v_source : float
        Source voltage in V (230 V in the case study).

    Returns
    -------
    FeederSolution

    Raises
    ------
    ValueError
        Wrong length or non-finite values.
    RuntimeError
        The sweep did not converge or the voltage collapsed (the
        injections are more than the feeder can carry); the message says
        where.
    """
    p = _injections(p_injection_w)
    v_source = float(v_source)
    if not (v_source > 0.0 and math.isfinite(v_source)):
        raise ValueError(f"feeder: v_source must be a positive number of volts, got {v_source!r}")
    ffi, lib = _load()
    v = np.empty(N_NODES)
    i = np.empty(N_NODES)
    loss = ffi.new("double *")
    rc = lib.pyctrl_feeder_solve(ffi.cast("const double *", ffi.from_buffer(p)), N_NODES, v_source,
                                 ffi.cast("double *", ffi.from_buffer(v)), ffi.cast("double *", ffi.from_buffer(i)),
                                 loss)
    if rc != 0:
        raise RuntimeError(ffi.string(lib.pyctrl_sim_last_error()).decode("utf-8", "replace"))
    return FeederSolution(voltages=v, currents=i, loss_w=float(loss[0]))


def feeder_voltages(p_injection_w):
    """The 34 node voltage magnitudes (V) at steady state for net injections.

    Parameters
    ----------
    p_injection_w : array_like
        34 values in W for nodes 1..34 (positive = export), node 1 the head.

    Returns
    -------
    numpy.ndarray
        34 voltages in V with a 230 V source.
    """
    return feeder_solution(p_injection_w).voltages
