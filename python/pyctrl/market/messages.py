# SPDX-License-Identifier: BSD-3-Clause
"""The messages of one market round, one type per step of the paper's Figure 2.

1. :class:`Bid`          device agent -> business agent: its bidding curve
2. :class:`Equilibrium`  business agent: the aggregated curve and the cleared priority
3. :class:`Broadcast`    business agent -> every device agent: the priority
4. :class:`SetPoint`     device agent: its curve evaluated at the priority
5. :class:`Consumption`  device agent -> its heat pump: the command for a period

They are plain frozen dataclasses so a run can keep and inspect them
(``MarketMPC(log_market=True)`` keeps every :class:`MarketRound`).
"""
from dataclasses import dataclass
from typing import Optional, Tuple


@dataclass(frozen=True)
class Bid:
    """Step 1: the bidding curve of one device.

    The curve is ``P(y) = P_nom`` for ``y < breakpoint`` and ``0`` for
    ``y > breakpoint``, for the priority y in [0, 100].  At ``y ==
    breakpoint`` the device is indifferent (the paper's equation (1) leaves
    it open); the broadcast's tie cut-off decides.  A breakpoint above 100
    means the device must run (inflexible, on), at or below 0 that it
    refuses (inflexible, off).
    """

    agent: int            #: the device agent's id (0-based dwelling index)
    breakpoint: float     #: priority of the step, 100 (T_M - T_s) / (T_M - T_m), unclipped
    p_nom: float          #: W drawn while on
    T_s: float            #: the state temperature the bid was made from, degC

    def power(self, priority, tie_cutoff=None):
        """The curve at ``priority``; at the breakpoint itself, on iff ``agent < tie_cutoff``."""
        return self.p_nom if runs(self.breakpoint, self.agent, priority, tie_cutoff) else 0.0


@dataclass(frozen=True)
class Equilibrium:
    """Step 2: what the business agent found."""

    target: float         #: W the business agent was asked to clear (the MPC's u_0)
    P_m: float            #: W, P_a(100): the must-run devices
    P_M: float            #: W, P_a(0): every device that may run
    cleared: float        #: W, P_a at the cleared priority
    priority: float       #: the equilibrium priority in [0, 100]
    tie_cutoff: Optional[int]  #: devices tied at the priority with a smaller id run; None: none


@dataclass(frozen=True)
class Broadcast:
    """Step 3: the equilibrium priority sent to every device agent."""

    priority: float
    tie_cutoff: Optional[int]


@dataclass(frozen=True)
class SetPoint:
    """Step 4: one device's curve evaluated at the broadcast priority."""

    agent: int
    power: float          #: W


@dataclass(frozen=True)
class Consumption:
    """Step 5: the command a device agent applies to its heat pump for a period."""

    agent: int
    command: float        #: 1.0: the heat pump charges the tank, 0.0: it does not
    start: float          #: s, simulation time the period starts
    duration: float       #: s


@dataclass(frozen=True)
class MarketRound:
    """All messages of one round, in the order of Figure 2."""

    time: float
    bids: Tuple[Bid, ...]
    equilibrium: Equilibrium
    broadcast: Broadcast
    setpoints: Tuple[SetPoint, ...]
    consumption: Tuple[Consumption, ...]


def runs(breakpoint, agent, priority, tie_cutoff):
    """The one rule of the lexicographic priority (priority, tie_cutoff): on iff the
    breakpoint is above the priority, or equal to it with an id below the cut-off."""
    if breakpoint > priority:
        return True
    return breakpoint == priority and tie_cutoff is not None and agent < tie_cutoff
