# SPDX-License-Identifier: BSD-3-Clause
"""MarketMPC: the paper's central MPC on top of the market-based multi-agent system.

Per MPC step (``period``, 900 s) the controller

1. lets every device agent bid for its tank's top temperature (step 1 of
   Figure 2), which gives the bounds P_m = P_a(100), P_M = P_a(0) of u_0;
2. solves the QP (9) over N steps with the perfect predictions of the
   scenario directory, theta_0 the mean of the measured top temperatures;
3. asks the business agent to clear the market at the planned u_0 (steps 2
   and 3), and every device agent evaluates its curve and commands its heat
   pump (steps 4 and 5) for the period.

The plant calls the controller every 60 s; between two plans the device
agents hold their set points and react to their own tank only where their
curve is inflexible: below T_min the tank must run, at or above T_max it
refuses (:meth:`pyctrl.market.DeviceAgent.react`).  Re-clearing the market
every 60 s was not chosen because it re-ranks the tanks as they heat and
would switch heat pumps on and off every minute.

If OSQP does not report "solved" (infeasible: theta_0 so far below T_min
that the constraint (8) cannot hold at step 1; iteration limit), a warning is
logged on the ``pyctrl.mpc`` logger and the period is run by the reference
hysteresis (53-55 degC on each top temperature, the rule of
:class:`~pyctrl.controllers.reference.Reference`), which runs in the
background at every call so that its state is current.  The next period
plans again.
"""
import logging
import math

import numpy as np

from ..errors import SettingsError
from ..market import BusinessAgent, DeviceAgent, MarketRound
from ..mpc import AggregatedModel, CentralQP, Predictions
from ..mpc.model import DEFAULT_A, DEFAULT_C
from ._dhw import DHWController, TankHysteresis, dwellings, number, reject_unknown

log = logging.getLogger("pyctrl.mpc")


class MarketMPC(DHWController):
    """Central MPC with a business agent and one device agent per dwelling (short name ``market_mpc``).

    Settings
    --------
    scenario : str, required
        The scenario directory (scenario.json, profiles.csv) the plant runs;
        its profiles are the MPC's perfect predictions of the outdoor
        temperature, the household load and the available PV power.
    N : int, default 96
        Horizon in MPC steps: 96 (24 h, the paper's MPC24) or 48 (12 h, MPC12).
    T_min : float, default 52.0
        degC, lower comfort bound: of the predicted aggregated temperature
        (8) and of each tank's bidding curve (T_m).
    T_max : float, default 60.0
        degC, upper comfort bound, 60 + k with k in {0, 2, 4, 6, 8} in the paper (T_M).
    W : float, default 3e5
        W, the weight of the consumption in the objective (9); the plan
        charges the tanks beyond what comfort needs only where the predicted
        PV surplus exceeds about W / 2, and otherwise puts the charging that
        comfort needs where the surplus is largest.  The paper gives no
        value.  3e5 was chosen from a scan of MPC24 at k = 0 and k = 8
        over W in {1e3, 3e4, 1e5, 3e5, 1e6}, both periods, seed-0 synthetic
        scenario (bench/mpc_weight_scan.py).  Up to 3e4 the term is
        negligible against (u + P_occ - P_PV)^2 and the MPC charges whenever
        it may (more use than loss avoided); 3e5 is the only value above the
        status-quo line in both periods; 1e6 lets curtailment come back
        (see README).
    period : float, default 900.0
        s, the MPC step; a multiple of the scenario's 60 s step.
    a, c : float, default computed (see pyctrl.mpc.model)
        Parameters of the aggregated model (2): a per step, c in K per W and
        step; identify them with pyctrl.mpc.identify for the plant at hand.
    p_nom : float, default 1200.0
        W, the heat pump's power in the bidding curves and the bound (7) n p_nom.
    n_dwellings : int, default from scenario.json
        Number of dwellings; fixes nu = 2 + 8 n and ny = n.
    log_market : bool, default False
        Keep every market round (the messages of Figure 2) in ``self.rounds``.
    osqp : dict, default {}
        OSQP settings over pyctrl.mpc.qp.DEFAULT_SETTINGS.
    """

    SETTINGS = ("scenario", "N", "T_min", "T_max", "W", "period", "a", "c", "p_nom", "n_dwellings",
                "log_market", "osqp")

    def __init__(self, scenario=None, N=96, T_min=52.0, T_max=60.0, W=3e5, period=900.0,
                 a=DEFAULT_A, c=DEFAULT_C, p_nom=1200.0, n_dwellings=None, log_market=False,
                 osqp=None, **unknown):
        reject_unknown("MarketMPC", unknown, self.SETTINGS)
        if not isinstance(scenario, str) or not scenario:
            raise SettingsError("MarketMPC: setting 'scenario' (the scenario directory with "
                                f"scenario.json and profiles.csv) is required, got {scenario!r}")
        if isinstance(N, bool) or not isinstance(N, int) or N < 1:
            raise SettingsError(f"MarketMPC: setting 'N' must be a positive integer (48 or 96), got {N!r}")
        self.N = int(N)
        self.T_min = number("MarketMPC", "T_min", T_min)
        self.T_max = number("MarketMPC", "T_max", T_max)
        if not self.T_min < self.T_max:
            raise SettingsError(f"MarketMPC: T_min must be < T_max, got {self.T_min!r} and {self.T_max!r}")
        self.W = number("MarketMPC", "W", W, nonnegative=True)
        self.period = number("MarketMPC", "period", period, positive=True)
        self.p_nom = number("MarketMPC", "p_nom", p_nom, positive=True)
        model = AggregatedModel(number("MarketMPC", "a", a), number("MarketMPC", "c", c))
        if not isinstance(log_market, bool):
            raise SettingsError(f"MarketMPC: setting 'log_market' must be true or false, got {log_market!r}")
        if osqp is not None and not isinstance(osqp, dict):
            raise SettingsError(f"MarketMPC: setting 'osqp' must be an object of OSQP settings, got {osqp!r}")
        self.predictions = Predictions(scenario, self.period, self.N)
        n = self.predictions.n_dwellings if n_dwellings is None else dwellings("MarketMPC", n_dwellings)
        if n != self.predictions.n_dwellings:
            raise SettingsError(f"MarketMPC: n_dwellings={n} but scenario {scenario!r} has "
                                f"{self.predictions.n_dwellings}")
        self._init_interface(n)
        self.scenario = scenario
        self.agents = [DeviceAgent(k, self.T_min, self.T_max, self.p_nom) for k in range(n)]
        self.business = BusinessAgent()
        try:
            self.qp = CentralQP(self.N, model, self.T_min, self.T_max, self.W, n * self.p_nom, osqp)
        except (TypeError, ValueError) as e:
            raise SettingsError(f"MarketMPC: OSQP rejected the settings {osqp!r}: {e}") from None
        self.reference = TankHysteresis(n, 53.0, 55.0)
        self.log_market = log_market
        self.rounds = []
        self.plan = None          # the last QPResult
        self.fallback = False     # True while the current period runs on the reference rule
        self.stats = {"plans": 0, "fallbacks": 0}
        self._next = -math.inf
        self._y = np.zeros(n)

    def exchange(self, t, u):
        m = self._measurements(t, u)
        T = m.T_top
        ref = self.reference.update(T)
        if t >= self._next - 1e-6:
            self._replan(t, T, ref)
        elif self.fallback:
            self._y[:] = ref
        else:
            y = self._y
            for k, agent in enumerate(self.agents):
                y[k] = agent.react(T[k])
        return self._y

    def _replan(self, t, T, ref):
        # Plan times stay on the grid start + k period whatever the first call.
        if math.isinf(self._next):
            self._next = t
        while self._next <= t + 1e-6:
            self._next += self.period
        self.stats["plans"] += 1
        bids = tuple(a.bid(x) for a, x in zip(self.agents, T))                    # step 1
        P_m, P_M = self.business.bounds(bids)
        theta0 = float(np.mean(T))
        T_out, P_occ, P_pv = self.predictions.horizon(t, self.N)
        plan = self.qp.solve(theta0, T_out, P_occ, P_pv, P_m, P_M) if math.isfinite(theta0) else None
        self.plan = plan
        if plan is None or not plan.ok:
            self.stats["fallbacks"] += 1
            self.fallback = True
            why = "a non-finite tank temperature" if plan is None else f"OSQP status {plan.status!r}"
            log.warning("MarketMPC at t=%g s: no plan (%s, theta_0=%.3f degC, P_m=%g W, P_M=%g W); "
                        "the reference hysteresis runs until t=%g s", t, why, theta0, P_m, P_M, self._next)
            self._y[:] = ref
            for agent, on in zip(self.agents, ref):
                agent.command = float(on)
            return
        self.fallback = False
        eq = self.business.clear(bids, plan.u[0])                                  # step 2
        msg = self.business.broadcast(eq)                                          # step 3
        duration = self._next - t
        if self.log_market:
            sps = tuple(a.evaluate(b, msg) for a, b in zip(self.agents, bids))    # step 4
            cons = tuple(a.consume(s, t, duration) for a, s in zip(self.agents, sps))  # step 5
            self.rounds.append(MarketRound(float(t), bids, eq, msg, sps, cons))
            for k, c in enumerate(cons):
                self._y[k] = c.command
        else:
            # Steps 4 and 5 without keeping the messages (the per-step cost).
            for k, (agent, bid) in enumerate(zip(self.agents, bids)):
                agent.command = 1.0 if bid.power(msg.priority, msg.tie_cutoff) > 0.0 else 0.0
                self._y[k] = agent.command


__all__ = ["MarketMPC"]
