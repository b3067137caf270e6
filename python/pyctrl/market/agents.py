# SPDX-License-Identifier: BSD-3-Clause
"""Device agents (one per DHW tank) and the business agent that clears the market.

Bidding-curve orientation
-------------------------
The paper's equation (1), as printed, puts the breakpoint of the step curve at
``100 (T_s - T_m) / (T_M - T_m)`` with ``P = P_nom`` below it.  A cold tank
(T_s near T_m) would then bid P_nom only for priorities near 0, i.e. refuse
power, and a full tank would insist on running.  The text around it says the
opposite: priority 100 means "obliged to consume", tanks below the comfort
band impose the minimum consumption ``P_m = P_a(100)`` and tanks above it
consume nothing, ``P_M = P_a(0)``.  Only the breakpoint

    b = 100 (T_M - T_s) / (T_M - T_m)

satisfies that, so it is the one used here (see also
../shared/reference/neighborhood.md): the colder the tank, the higher the
priority up to which it wants P_nom.  b > 100 (T_s < T_m) makes the device
must-run, b <= 0 (T_s >= T_M) makes it refuse; both are inflexible.

Clearing with ties
------------------
Aggregated step curves are flat between breakpoints, so a target power in
general falls on a jump of P_a; when several tanks have the same breakpoint
the jump is several P_nom high.  The priority is therefore made
lexicographic: the broadcast is ``(priority, tie_cutoff)`` and a device runs
iff ``b > priority``, or ``b == priority`` and its id is below
``tie_cutoff`` (exactly at its breakpoint equation (1) leaves the device
undecided).  This orders all devices totally (colder first, then lower id),
so the business agent can switch on any number n of them between the
must-run count and the count of all that may run, and picks the n whose
power is nearest the target.  With equal P_nom the cleared power is within
P_nom / 2 of any target in [P_m, P_M], and at the nearer bound otherwise.
"""
import math

import numpy as np

from ..errors import SettingsError
from .messages import Bid, Broadcast, Consumption, Equilibrium, MarketRound, SetPoint, runs

#: Table 2 of the paper, converted to degC: T_M = 333 K, T_m = 325 K.
T_MAX_PAPER = 333.0 - 273.15
T_MIN_PAPER = 325.0 - 273.15
P_NOM = 1200.0


def breakpoint(T_s, T_m, T_M):
    """The priority of a tank's step, ``100 (T_M - T_s) / (T_M - T_m)`` (not clipped)."""
    return 100.0 * (T_M - T_s) / (T_M - T_m)


class DeviceAgent:
    """The agent of one DHW tank and its heat pump.

    Parameters
    ----------
    agent : int
        Id of the agent (the 0-based dwelling index); breaks ties at equal breakpoints.
    T_m, T_M : float
        Comfort band of the tank top temperature, degC (T_m < T_M).
    p_nom : float
        Electric power of the heat pump while it charges the tank, W.
    """

    __slots__ = ("agent", "T_m", "T_M", "p_nom", "command")

    def __init__(self, agent, T_m=T_MIN_PAPER, T_M=T_MAX_PAPER, p_nom=P_NOM):
        if not T_m < T_M:
            raise SettingsError(f"DeviceAgent {agent}: T_m must be < T_M, got {T_m!r} and {T_M!r}")
        if not p_nom > 0:
            raise SettingsError(f"DeviceAgent {agent}: p_nom must be > 0 W, got {p_nom!r}")
        self.agent = int(agent)
        self.T_m = float(T_m)
        self.T_M = float(T_M)
        self.p_nom = float(p_nom)
        self.command = 0.0

    def bid(self, T_s, p=None):
        """Step 1: the bidding curve for the measured top temperature ``T_s`` (degC).

        ``p`` (W), when given, is the power the heat pump is expected to draw
        if it charges over the next period (an estimate from measurements,
        see :class:`~pyctrl.controllers.market_mpc.MarketMPC`), else ``p_nom``.
        The paper bids the fixed P_nom and calls it an approximation.
        """
        T_s = float(T_s)
        return Bid(self.agent, breakpoint(T_s, self.T_m, self.T_M), self.p_nom if p is None else float(p), T_s)

    def evaluate(self, bid, broadcast):
        """Step 4: this agent's curve at the broadcast priority."""
        return SetPoint(self.agent, bid.power(broadcast.priority, broadcast.tie_cutoff))

    def consume(self, setpoint, start, duration):
        """Step 5: apply the set point as the heat pump's command for ``duration`` s."""
        self.command = 1.0 if setpoint.power > 0.0 else 0.0
        return Consumption(self.agent, self.command, float(start), float(duration))

    def react(self, T_s):
        """Between market rounds: keep the command unless the tank has left the comfort band.

        Below T_m the curve says must-run, at or above T_M it says refuse, so
        the agent follows its own curve there without waiting for the next
        round.  NaN keeps the command.
        """
        if T_s < self.T_m:
            self.command = 1.0
        elif T_s >= self.T_M:
            self.command = 0.0
        return self.command


class BusinessAgent:
    """Aggregates bids into P_a(p) and finds the equilibrium priority for a target power."""

    @staticmethod
    def aggregate(bids, priority):
        """P_a(priority): the power of all devices whose breakpoint lies above ``priority``, W."""
        return float(sum(b.p_nom for b in bids if b.breakpoint > priority))

    @staticmethod
    def bounds(bids):
        """(P_m, P_M) = (P_a(100), P_a(0)) of equation (6), W."""
        return BusinessAgent.aggregate(bids, 100.0), BusinessAgent.aggregate(bids, 0.0)

    def clear(self, bids, target):
        """Step 2: the equilibrium for ``target`` W.

        Returns an :class:`Equilibrium` whose cleared power is the reachable
        power nearest the target (the smaller one when two are equally near).
        With no bids everything is 0.
        """
        target = float(target)
        n_all = len(bids)
        if n_all == 0:
            return Equilibrium(target, 0.0, 0.0, 0.0, 0.0, None)
        b = np.fromiter((x.breakpoint for x in bids), float, n_all)
        ids = np.fromiter((x.agent for x in bids), np.int64, n_all)
        p = np.fromiter((x.p_nom for x in bids), float, n_all)
        # NaN breakpoints (a NaN temperature) are neither must-run nor flexible:
        # they sort last and are never switched on.
        key = np.where(np.isnan(b), -np.inf, b)
        order = np.lexsort((ids, -key))  # colder (higher b) first, then lower id
        n_must = int(np.count_nonzero(b > 100.0))
        n_max = int(np.count_nonzero(b > 0.0))
        cum = np.concatenate(([0.0], np.cumsum(p[order])))
        reachable = cum[n_must:n_max + 1]
        if math.isfinite(target):
            n = n_must + int(np.argmin(np.abs(reachable - target)))
        else:  # +inf asks for all, -inf and NaN for the minimum
            n = n_max if target > 0 else n_must
        if n < n_all and b[order[n]] > 0.0:
            first_off = order[n]
            priority, cutoff = float(b[first_off]), int(ids[first_off])
        else:
            # Every device that may run runs: priority 0 excludes those at b <= 0.
            priority, cutoff = 0.0, None
        return Equilibrium(target, float(cum[n_must]), float(cum[n_max]), float(cum[n]), priority, cutoff)

    @staticmethod
    def broadcast(equilibrium):
        """Step 3: the message every device agent receives."""
        return Broadcast(equilibrium.priority, equilibrium.tie_cutoff)


def run_round(agents, T_s, target, start, duration, business=None):
    """One market round over ``agents`` with tank temperatures ``T_s`` (degC, one per agent).

    Returns the :class:`MarketRound` of its five steps; each agent's
    ``command`` is set as a side effect.
    """
    business = business or BusinessAgent()
    bids = tuple(a.bid(T) for a, T in zip(agents, T_s))                 # 1
    eq = business.clear(bids, target)                                    # 2
    msg = business.broadcast(eq)                                         # 3
    sps = tuple(a.evaluate(b, msg) for a, b in zip(agents, bids))        # 4
    cons = tuple(a.consume(s, start, duration) for a, s in zip(agents, sps))  # 5
    return MarketRound(float(start), bids, eq, msg, sps, cons)


__all__ = ["DeviceAgent", "BusinessAgent", "breakpoint", "run_round", "runs",
           "T_MAX_PAPER", "T_MIN_PAPER", "P_NOM"]
