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

If OSQP does not report "solved" (the iteration limit, which at max_iter
20000 was not reached in any run of the case study; infeasibility no longer
occurs: a theta_0 below T_min relaxes the bounds to the reachable trajectory,
see pyctrl.mpc.qp), or theta_0 is not finite, a warning
is logged on the ``pyctrl.mpc`` logger and the period is run by the
reference hysteresis (53-55 degC on each top temperature, the rule of
:class:`~pyctrl.controllers.reference.Reference`), which runs in the
background at every call so that its state is current.  The next period
plans again.

The model's a and c (and e) come from the settings, normally fitted on a
training run of the same plant by
:func:`pyctrl.neighborhood.identification.identify_plant`; without them the
computed defaults of :mod:`pyctrl.mpc.model` are used, with a warning.

Power.  The paper bids a fixed P_nom per heat pump.  The plant's draw in DHW
mode depends on the condensing temperature (the tank's coil layers) and the
outdoor temperature, so with ``p_dhw`` (coefficients fitted on the same
training run) each device agent bids its own expected power over the next
period, p_k = b0 + b1 T_out + b2 T_bottom,k + b3 T_top,k, from the
measurements the interface has; the bound (7) is then the sum of the p_k.

Diagnostics (:meth:`MarketMPC.diagnostics`, written as JSON to the setting
``report`` at :meth:`close`), over the plans at or after ``report_from``:
the model's bias (theta_0 of each plan minus theta_1 predicted by the plan
before), cleared against delivered power, OSQP iterations and fallbacks,
how often the upper bound T_max binds in a plan, and a hash of the command
sequence, by which two runs can be shown identical.
"""
import hashlib
import logging
import math
from pathlib import Path

import numpy as np

from .. import _atomic
from ..errors import SettingsError
from ..market import BusinessAgent, DeviceAgent, MarketRound
from ..mpc import AggregatedModel, CentralQP, Predictions
from ..mpc.model import DEFAULT_A, DEFAULT_C
from ..mpc.qp import save_hardest
from ._dhw import DHWController, TankHysteresis, dwellings, number, reject_unknown

log = logging.getLogger("pyctrl.mpc")

#: K: a plan's predicted temperature this close to T_max counts as the bound binding.
BIND_TOL = 0.01
#: W: the per-dwelling power estimate is kept within these (a guard against a bad fit).
P_EST_RANGE = (100.0, 5000.0)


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
    W : float, default 1.6e5
        W, the weight of the consumption in the objective (9); the plan
        charges the tanks beyond what comfort needs only where the predicted
        PV surplus exceeds about W / 2, and otherwise puts the charging that
        comfort needs where the surplus is largest.  The paper gives no
        value.  1.6e5 is set by a rule, not by the outcome
        (bench/mpc_weight_scan.py): scaled by R_eq / V^2 the quadratic term
        is the feeder's ohmic loss and W R_eq / V^2 the price of a watt of
        charging in watts of loss; a watt moved into a surplus costs only the
        part f = 0.10 that storing the heat ~5 K hotter adds (COP, standby),
        so W = f V^2 / R_eq = 0.10 x 230^2 / 0.034 ohm.
    period : float, default 900.0
        s, the MPC step; a multiple of the scenario's 60 s step.
    a, c : float, default None
        Parameters of the aggregated model (2): a per step, c in K per W and
        step, fitted by pyctrl.neighborhood.identification.identify_plant.
        Without them the computed defaults of pyctrl.mpc.model are used and
        a warning says so (diagnostics: model_source "default").
    draws : bool, default False
        Beyond the paper, a labelled variant: the predicted heat of the DHW
        draws (scenario profiles) is a second disturbance of the model,
        theta[i+1] = ... + e d[i]; needs ``e``.
    e : float, default None
        K per W of draw heat and step (negative), with ``draws``.
    p_dhw : list of 4 floats, default None
        [b0 W, b1 W/K, b2 W/K, b3 W/K]: each heat pump's expected electric
        power over the next period in DHW mode, b0 + b1 T_out + b2 T_bottom
        + b3 T_top (fitted with a and c).  Without it every heat pump bids
        ``p_nom``, the paper's approximation, with a warning.
    p_nom : float, default 1200.0
        W, the heat pump's power in the bidding curves and the bound (7) n p_nom
        when ``p_dhw`` is not given.
    n_dwellings : int, default from scenario.json
        Number of dwellings; fixes nu = 2 + 8 n and ny = n.
    log_market : bool, default False
        Keep every market round (the messages of Figure 2) in ``self.rounds``.
    osqp : dict, default {}
        OSQP settings over pyctrl.mpc.qp.DEFAULT_SETTINGS.
    report : str, default None
        File the diagnostics are written to (JSON, atomically) when the run closes.
    report_from : float, default None
        s, simulation time from which plans count in the diagnostics (the
        start of the evaluation window after a warm-up); None: all.
    keep_hardest : int, default 0
        With ``report``, also write the QPs of this many solves with the most
        OSQP iterations next to it (REPORT_STEM_qp_<rank>.npz).
    """

    SETTINGS = ("scenario", "N", "T_min", "T_max", "W", "period", "a", "c", "e", "draws", "p_dhw",
                "p_nom", "n_dwellings", "log_market", "osqp", "report", "report_from", "keep_hardest")

    def __init__(self, scenario=None, N=96, T_min=52.0, T_max=60.0, W=1.6e5, period=900.0,
                 a=None, c=None, e=None, draws=False, p_dhw=None, p_nom=1200.0, n_dwellings=None,
                 log_market=False, osqp=None, report=None, report_from=None, keep_hardest=0,
                 **unknown):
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
        if not isinstance(draws, bool):
            raise SettingsError(f"MarketMPC: setting 'draws' must be true or false, got {draws!r}")
        if (a is None) != (c is None):
            raise SettingsError("MarketMPC: settings 'a' and 'c' go together (both fitted on one "
                                f"training run), got a={a!r}, c={c!r}")
        if a is None:
            self.model_source = "default"
            log.warning("MarketMPC: no identified a and c given; using the computed defaults "
                        "a=%.4g, c=%.4g K/W (pyctrl.mpc.model), which are not fitted to this plant",
                        DEFAULT_A, DEFAULT_C)
            a, c = DEFAULT_A, DEFAULT_C
        else:
            self.model_source = "given"
        if draws and e is None:
            raise SettingsError("MarketMPC: setting 'draws' true needs 'e' (K per W of draw heat and step, "
                                "fitted with a and c by identify_plant(..., draws=True))")
        e = 0.0 if not draws else number("MarketMPC", "e", e)
        self.draws = draws
        model = AggregatedModel(number("MarketMPC", "a", a), number("MarketMPC", "c", c), e)
        if p_dhw is None:
            self.p_coef = None
            log.warning("MarketMPC: no 'p_dhw' power map given; every heat pump bids p_nom=%g W, which "
                        "need not be what the plant draws", self.p_nom)
        else:
            if (not isinstance(p_dhw, (list, tuple)) or len(p_dhw) != 4):
                raise SettingsError(f"MarketMPC: setting 'p_dhw' must be a list of 4 numbers "
                                    f"[b0, b_T_out, b_T_bottom, b_T_top], got {p_dhw!r}")
            self.p_coef = np.array([number("MarketMPC", f"p_dhw[{i}]", v) for i, v in enumerate(p_dhw)])
        if report is not None and (not isinstance(report, str) or not report):
            raise SettingsError(f"MarketMPC: setting 'report' must be a file path, got {report!r}")
        self.report = report
        self.report_from = -math.inf if report_from is None else number("MarketMPC", "report_from", report_from)
        if isinstance(keep_hardest, bool) or not isinstance(keep_hardest, int) or keep_hardest < 0:
            raise SettingsError(f"MarketMPC: setting 'keep_hardest' must be an integer >= 0, got {keep_hardest!r}")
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
            self.qp = CentralQP(self.N, model, self.T_min, self.T_max, self.W, n * self.p_nom, osqp,
                                keep_hardest=keep_hardest if report else 0)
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
        # Diagnostics over the window (t >= report_from).
        self._d = {"plans": 0, "fallbacks": 0, "iterations": [], "bias": [], "bias_model": [],
                   "cleared_wh": 0.0, "delivered_wh": 0.0, "p_assumed": [], "p_measured": [],
                   "upper_binds": 0, "lower_binds": 0, "theta_pred_max": -math.inf,
                   "T_top_max": -math.inf, "ratio": [], "relaxed": 0}
        self._hash = hashlib.sha256()
        self._open = None   # the period being delivered: plan time, duration, cleared W, theta etc.

    def _p_est(self, m):
        if self.p_coef is None:
            return np.full(self.n_dwellings, self.p_nom)
        b = self.p_coef
        p = b[0] + b[1] * m.T_out + b[2] * m.T_bottom + b[3] * m.T_top
        # NaN (a missing sensor) bids p_nom rather than poisoning the clearing.
        p = np.where(np.isfinite(p), p, self.p_nom)
        return np.clip(p, *P_EST_RANGE)

    def exchange(self, t, u):
        m = self._measurements(t, u)
        T = m.T_top
        ref = self.reference.update(T)
        self._account(t, m)
        if t >= self._next - 1e-6:
            self._close_period(t, T)
            self._replan(t, T, ref, m)
        elif self.fallback:
            self._y[:] = ref
        else:
            y = self._y
            for k, agent in enumerate(self.agents):
                y[k] = agent.react(T[k])
        # Every call, warm-up included: the plant is deterministic, so two runs of one plant and
        # scenario whose command sequences hash alike are the same run.
        self._hash.update(np.float64(t).tobytes())
        self._hash.update(np.ascontiguousarray(self._y, dtype=np.float64).tobytes())
        return self._y

    def _account(self, t, m):
        """Add the measurement at t (the interval just ended) to the period being delivered."""
        o = self._open
        if o is None or t <= o["t"] + 1e-6:
            return
        on = m.dhw_cmd > 0.5
        o["P_sum"] += float(np.sum(np.where(on, m.P_hp, 0.0)))
        o["samples"] += 1
        if np.any(on):
            self._d["p_measured"].append(float(np.mean(m.P_hp[on])))

    def _close_period(self, t, T):
        o, self._open = self._open, None
        if o is None or o["samples"] == 0:
            return
        d = self._d
        delivered = o["P_sum"] / o["samples"]
        d["cleared_wh"] += o["cleared"] * o["duration"] / 3600.0
        d["delivered_wh"] += delivered * o["duration"] / 3600.0
        if o["cleared"] > 0:
            d["ratio"].append(delivered / o["cleared"])
        if abs(t - o["t"] - self.period) < 1e-6:
            theta0 = float(np.mean(T))
            d["bias"].append(theta0 - o["theta1"])
            d["bias_model"].append(theta0 - self.qp.model.step(o["theta0"], o["T_out"], delivered, o["draw"]))

    def _replan(self, t, T, ref, m=None):
        # Plan times stay on the grid start + k period whatever the first call.
        if math.isinf(self._next):
            self._next = t
        while self._next <= t + 1e-6:
            self._next += self.period
        self.stats["plans"] += 1
        window = t >= self.report_from
        p_est = self._p_est(m) if m is not None else np.full(self.n_dwellings, self.p_nom)
        bids = tuple(a.bid(x, p) for a, x, p in zip(self.agents, T, p_est))       # step 1
        P_m, P_M = self.business.bounds(bids)
        theta0 = float(np.mean(T))
        T_out, P_occ, P_pv = self.predictions.horizon(t, self.N)
        draw = self.predictions.draws(t, self.N) if self.draws else None
        u_max = float(np.sum(p_est))
        plan = (self.qp.solve(theta0, T_out, P_occ, P_pv, P_m, P_M, draw, u_max)
                if math.isfinite(theta0) else None)
        self.plan = plan
        d = self._d
        if window:
            d["plans"] += 1
            d["T_top_max"] = max(d["T_top_max"], float(np.nanmax(T)))
            if plan is not None:
                d["iterations"].append(plan.iterations)
                d["relaxed"] += plan.relaxed
        if plan is None or not plan.ok:
            self.stats["fallbacks"] += 1
            if window:
                d["fallbacks"] += 1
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
        if window:
            top = float(np.max(plan.theta[1:]))
            d["theta_pred_max"] = max(d["theta_pred_max"], top)
            d["upper_binds"] += top >= self.T_max - BIND_TOL
            d["lower_binds"] += float(np.min(plan.theta[1:])) <= self.T_min + BIND_TOL
            self._open = {"t": float(t), "duration": self._next - t, "cleared": eq.cleared,
                          "theta0": theta0, "theta1": float(plan.theta[1]), "T_out": float(T_out[0]),
                          "draw": 0.0 if draw is None else float(draw[0]), "P_sum": 0.0, "samples": 0}
            on = [b for b in bids if b.power(eq.priority, eq.tie_cutoff) > 0.0]
            if on:
                d["p_assumed"].append(float(np.mean([b.p_nom for b in on])))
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

    def diagnostics(self):
        """What the run layer records in metrics.json, over the plans at or after ``report_from``.

        Keys: plans, fallbacks; qp_iterations_median/p95/max/mean, qp_retries
        (cold restarts, whole run), qp_exact_solves (solves OSQP left unsolved and
        the condensed SLSQP solved, whole run), relaxed_plans (plans whose comfort bounds
        were relaxed to the reachable trajectory, pyctrl.mpc.qp); bias_mean_k,
        bias_std_k, bias_n (theta_0 of a plan minus theta_1 of the plan before,
        K per 900 s step); bias_model_mean_k/_std_k (the same with the power
        actually delivered in the model: the model's own error, without the
        clearing's); cleared_kwh, delivered_kwh, delivered_over_cleared (the
        electric energy the plans cleared and the DHW-mode energy the plant
        drew in the same periods); p_assumed_w, p_measured_w (the mean power
        per running heat pump the clearing assumed and the plant drew);
        upper_bound_plans, lower_bound_plans (plans whose predicted theta
        reaches T_max / T_min within BIND_TOL); theta_pred_max_c, T_top_max_c;
        commands_sha256 (of every call's time and command vector, warm-up
        included: two runs of one plant, scenario and start state with the same
        hash are the same run, whatever their settings);
        model (a, c, e, source, draws), power_source, T_min, T_max, W, N.
        """
        d = self._d
        it = np.array(d["iterations"], float)
        bias, bm = np.array(d["bias"]), np.array(d["bias_model"])

        def stat(x, f):
            return float(f(x)) if len(x) else None

        m = self.qp.model
        return {
            "plans": d["plans"], "fallbacks": d["fallbacks"],
            "qp_iterations_median": stat(it, np.median), "qp_iterations_p95": stat(it, lambda x: np.percentile(x, 95)),
            "qp_iterations_max": stat(it, np.max), "qp_iterations_mean": stat(it, np.mean),
            "qp_retries": self.qp.stats["retries"], "qp_exact_solves": self.qp.stats["exact"],
            "relaxed_plans": int(d["relaxed"]),
            "bias_mean_k": stat(bias, np.mean), "bias_std_k": stat(bias, np.std), "bias_n": int(len(bias)),
            "bias_model_mean_k": stat(bm, np.mean), "bias_model_std_k": stat(bm, np.std),
            "cleared_kwh": d["cleared_wh"] / 1000.0, "delivered_kwh": d["delivered_wh"] / 1000.0,
            "delivered_over_cleared": (d["delivered_wh"] / d["cleared_wh"]) if d["cleared_wh"] > 0 else None,
            "p_assumed_w": stat(np.array(d["p_assumed"]), np.mean),
            "p_measured_w": stat(np.array(d["p_measured"]), np.mean),
            "upper_bound_plans": int(d["upper_binds"]), "lower_bound_plans": int(d["lower_binds"]),
            "theta_pred_max_c": d["theta_pred_max"] if math.isfinite(d["theta_pred_max"]) else None,
            "T_top_max_c": d["T_top_max"] if math.isfinite(d["T_top_max"]) else None,
            "commands_sha256": self._hash.hexdigest(),
            "model": {"a": m.a, "c": m.c, "e": m.e, "source": self.model_source, "draws": self.draws},
            "power_source": "p_nom" if self.p_coef is None else "p_dhw",
            "T_min": self.T_min, "T_max": self.T_max, "W": self.W, "N": self.N,
        }

    def close(self):
        if not self.report:
            return
        path = Path(self.report)
        path.parent.mkdir(parents=True, exist_ok=True)
        _atomic.write_json(path, self.diagnostics())
        if self.qp.hardest:
            save_hardest(self.qp, path.parent, path.stem + "_qp")


__all__ = ["MarketMPC"]
