# SPDX-License-Identifier: BSD-3-Clause
"""Identification of the MPC's aggregated model on the plant itself.

:func:`identify_plant` runs the plant (same seed and weather) over a training window that
ends where the evaluation period starts (default the 7 days before it) under one of two
controllers, and fits on it by Levenberg-Marquardt (``scipy.optimize.least_squares(method=
"lm")``, :func:`pyctrl.mpc.identify`):

- ``method="excitation"`` (default, issue 19): the seeded random on/off sequence of
  :class:`pyctrl.controllers.excitation.Excitation` (off 2-8 h, on 1-2 h, common to the
  dwellings with per-dwelling delays of up to 1 h, overridden only by a 45/62 degC guard on
  each top temperature).  u then carries no information about the draws; under the
  reference hysteresis it does (a heat pump starts because a draw has cooled its tank), which
  biased c towards 0 (c 0.6-1.3e-5 K/W; R^2 of the increments 0.03-0.10);
- ``method="reference"``: the reference hysteresis (native:dhw_reference), the paper's and
  the code's earlier choice, kept selectable for comparison.

The criterion is ``kind="horizon"`` by default: the error of open-loop predictions over 24 h
(96 steps) from a start every hour, each from the measured theta, with the measured u and
theta_out: the MPC uses the model for 24-h plans, and a one-step fit of the top sensor
(which answers charging with a delay: the coil is in layers 6-10) under-predicts the heating
over hours.  theta stays the mean of the top sensors: it is what the MPC measures (the
controller interface has no tank mean) and what its comfort bounds constrain; a fit on the
tank mean would give the energy-balance c but predict a quantity the MPC never sees.

The last ``holdout_days`` (2) of the training run are held out of the fit; the record gives
the open-loop RMSE at 1, 4, 12 and 24 h on them against persistence ("theta stays put") and
the mean drift (predicted - measured), plus the energy-balance c (COP_dhw 900 s / (n C_tank))
and, for the excitation, the largest correlation of u with the draws' heat at lags 0-2 h.

- a and c of equation (2), theta the mean of the 33 top sensors (3) at each 900 s
  boundary, theta_out the mean outdoor temperature and u the mean electric power of the
  heat pumps in DHW mode over each step; with ``draws=True`` (the labelled variant, not in
  the paper) also e, the effect of the predicted heat of the DHW draws;
- the power map p_dhw = [b0, b1, b2, b3] (linear least squares): a heat pump's mean
  electric power over a whole 900 s period in DHW mode against T_out, T_bottom and T_top
  at the period's start, what :class:`~pyctrl.controllers.market_mpc.MarketMPC` bids.

``kind="one_step"`` (the earlier default) minimises the one-step error theta[i+1] -
model(theta[i]), whose mean is the MPC's per-plan bias: a one-step fit centres it by
construction, so that bias says nothing about the plans' drift.  ``r2`` is that of the
fitted criterion, ``r2_one_step`` that of the one-step increments whatever the kind.  The first ``burn_in_days`` of the training run are left out: the run
starts from the plant's artificial initial state (every layer at 55 degC).

The result is cached as JSON under ``cache_dir`` (keyed on everything that determines it),
so a sweep fits once per period, seed and weather.
"""
import hashlib
import json
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from .. import _atomic
from ..errors import SettingsError
from ..mpc import identify
from ..mpc.predictions import Predictions
from .periods import CALENDAR_YEAR, DAY_S, parse_period

#: s, the MPC step the model is identified at.
STEP_S = 900.0
#: Days of the training run, and of its start left out of the fit.
TRAIN_DAYS = 7
BURN_IN_DAYS = 1.0
#: Days at the end of the training run held out of the fit, for the open-loop check.
HOLDOUT_DAYS = 2.0
#: h, the horizons of the open-loop check.
HORIZONS_H = (1, 4, 12, 24)
METHODS = ("excitation", "reference")
METHOD = "excitation"
KIND = "horizon"
#: Part of the cache key: a change of what the fit does must not reuse older fits.
VERSION = "identify_plant/2"
#: J/K, one tank (0.3 m3 of water), for the energy-balance c.
C_TANK = 0.3 * 1000.0 * 4180.0


@dataclass
class PlantFit:
    """What :func:`identify_plant` found."""

    a: float
    c: float
    e: float                  #: 0 unless draws=True
    draws: bool
    r2: float                 #: of the one-step increments (see the module docstring)
    rmse: float               #: K per step
    resid_mean: float         #: K per step, one-step residual (measured - predicted)
    resid_std: float
    n: int                    #: 900 s steps fitted
    p_dhw: list               #: [b0, b1, b2, b3], W and W/K
    p_r2: float               #: R^2 of the power map on the training periods
    p_mean: float             #: W, mean DHW power per heat pump in the training run
    training: str             #: the training window, "START:END"
    fit: dict = field(default_factory=dict)   #: :meth:`pyctrl.mpc.Fit.as_dict`
    method: str = "reference"  #: the training run's controller, METHODS
    kind: str = "one_step"    #: the criterion, pyctrl.mpc.identify's kind
    r2_one_step: float = float("nan")   #: R^2 of the one-step increments (training)
    #: {"1h": {"rmse", "rmse_persistence", "ratio", "drift", "n"}, ...} on the held-out days
    heldout: dict = field(default_factory=dict)
    c_energy_balance: float = float("nan")   #: K/W per step, COP_dhw 900 / (n C_tank)
    excitation: dict = field(default_factory=dict)   #: correlation with the draws, guard share

    def settings(self):
        """The MarketMPC settings this fit gives: a, c, p_dhw (and draws, e)."""
        s = {"a": self.a, "c": self.c, "p_dhw": list(self.p_dhw)}
        if self.draws:
            s.update(draws=True, e=self.e)
        return s

    def record(self):
        """JSON-ready dict for run.json."""
        return {"a": self.a, "c": self.c, "e": self.e, "draws": self.draws, "r2": self.r2,
                "rmse": self.rmse, "resid_mean": self.resid_mean, "resid_std": self.resid_std,
                "n": self.n, "p_dhw": list(self.p_dhw), "p_r2": self.p_r2, "p_mean": self.p_mean,
                "training": self.training, "fit": dict(self.fit), "method": self.method, "kind": self.kind,
                "r2_one_step": self.r2_one_step, "heldout": dict(self.heldout),
                "c_energy_balance": self.c_energy_balance, "excitation": dict(self.excitation)}


def training_window(period, days=TRAIN_DAYS):
    """"START:END" of the ``days`` days before ``period`` (END = the period's first day)."""
    import datetime as dt

    p = parse_period(period)
    first = int(p.start // DAY_S)
    if first < days:
        raise SettingsError(f"identification: period {period!r} starts on day {first + 1} of the year; "
                            f"a {days}-day training window before it does not fit in the year")
    d0 = dt.date(CALENDAR_YEAR, 1, 1) + dt.timedelta(days=first - days)
    d1 = dt.date(CALENDAR_YEAR, 1, 1) + dt.timedelta(days=first)
    return f"{d0.isoformat()}:{d1.isoformat()}"


#: The per-dwelling measurements the fit reads (:func:`_blocks`), and the outdoor temperature.
FIT_QUANTITIES = ("T_top", "T_bottom", "P_hp", "dhw_cmd")
#: Read when present: the heat pumps' heat, for the energy-balance c.
OPTIONAL_QUANTITIES = ("Q_hp",)


def training_columns(n):
    """The result columns :func:`fit_result` needs from a training run of ``n`` dwellings."""
    return [f"{q}[{k}]" for q in FIT_QUANTITIES + OPTIONAL_QUANTITIES for k in range(1, n + 1)] + ["T_out"]


def _blocks(result, n):
    """Per-dwelling arrays (rows, n) of the measurement columns the fit needs."""
    def block(name):
        try:
            return np.column_stack([result[f"{name}[{k}]"] for k in range(1, n + 1)])
        except KeyError:
            raise SettingsError(f"identification: the training run has no column {name}[k]; "
                                "the plant must report it") from None
    out = {q: block(q) for q in FIT_QUANTITIES}
    for q in OPTIONAL_QUANTITIES:
        if f"{q}[1]" in result:
            out[q] = block(q)
    return out


def aggregate(result, n, step=STEP_S, skip_s=0.0):
    """(t, theta, theta_out, u, rows per step) of a 60 s result, on 900 s steps.

    A measurement at time t describes the 60 s interval that ends at t (the plant holds its
    operating point over an interval), so u over step [t_i, t_i+1) is the mean of the
    samples at t_i + 60 ... t_i+1, and theta_i is the mean top temperature at t_i.
    """
    t = result.time
    b = _blocks(result, n)
    per = int(round(step / float(t[1] - t[0])))
    i0 = int(np.searchsorted(t, t[0] + skip_s - 1e-6))
    idx = np.arange(i0, len(t), per)
    theta = b["T_top"].mean(axis=1)[idx]
    P = np.sum(np.where(b["dhw_cmd"] > 0.5, b["P_hp"], 0.0), axis=1)
    T_out = result["T_out"]
    u = np.array([P[i + 1:i + per + 1].mean() for i in idx[:-1]])
    # The outdoor temperature a prediction of step i would see: the rows of [t_i, t_i+1).
    theta_out = np.array([T_out[i:i + per].mean() for i in idx[:-1]])
    return t[idx], theta, theta_out, u, per, idx


def fit_power_map(result, n, step=STEP_S, skip_s=0.0):
    """([b0, b1, b2, b3], R^2, mean W): a heat pump's mean DHW power over a full period in DHW
    mode, regressed on T_out, T_bottom and T_top at the period's start."""
    b = _blocks(result, n)
    t = result.time
    per = int(round(step / float(t[1] - t[0])))
    T_out = result["T_out"]
    X, y = [], []
    i0 = int(np.searchsorted(t, t[0] + skip_s - 1e-6))
    for i in range(i0, len(t) - per - 1, per):
        on = np.all(b["dhw_cmd"][i + 1:i + per + 1] > 0.5, axis=0)
        for k in np.flatnonzero(on):
            X.append((1.0, T_out[i], b["T_bottom"][i, k], b["T_top"][i, k]))
            y.append(b["P_hp"][i + 1:i + per + 1, k].mean())
    if len(y) < 8:
        raise SettingsError(f"identification: only {len(y)} full periods in DHW mode in the training "
                            "run; too few to fit the power map (a longer window?)")
    X, y = np.array(X), np.array(y)
    coef, *_ = np.linalg.lstsq(X, y, rcond=None)
    r = y - X @ coef
    return [float(v) for v in coef], float(1.0 - r.var() / y.var()) if y.var() > 0 else float("nan"), \
        float(y.mean())


def quality(model, theta, theta_out, u, d=None, step=STEP_S, horizons_h=HORIZONS_H):
    """Open-loop check of ``model`` on data it was not fitted on: per horizon ("1h", ...) the
    RMSE of predictions from every step (each from the measured theta, with the measured u and
    theta_out), that of persistence (theta[s + h] = theta[s]), their ratio, the mean drift
    (predicted - measured, K) and the number of starts."""
    from ..mpc.identify import open_loop

    theta = np.asarray(theta, float)
    out = {}
    for hh in horizons_h:
        h = int(round(hh * 3600.0 / step))
        if h < 1 or h > len(u):
            continue
        pred, meas = open_loop(model, theta, theta_out, u, h, d)
        e, p = pred - meas, theta[:len(meas)] - meas
        rmse, pers = float(np.sqrt(np.mean(e ** 2))), float(np.sqrt(np.mean(p ** 2)))
        out[f"{hh:g}h"] = {"rmse": rmse, "rmse_persistence": pers, "ratio": rmse / pers if pers > 0 else None,
                           "drift": float(e.mean()), "n": int(len(e))}
    return out


def _draw_heat(scenario_dir, t):
    pred = Predictions(scenario_dir, STEP_S, 1)
    if not pred.has_draws:
        return None
    return np.array([pred.draws(ti, 1)[0] for ti in t])


def excitation_check(result, scenario_dir, n, u, t, settings=None):
    """How exciting the training run was: the largest |correlation| of the total power u with
    the draws' heat at lags 0..8 steps (u after the draw: the hysteresis' signature), and the
    share of (dwelling, 60 s) commands where the guard overrode the sequence."""
    from ..controllers.excitation import Excitation

    out = {}
    d = _draw_heat(scenario_dir, t)
    if d is not None and np.std(u) > 0 and np.std(d) > 0:
        out["corr_u_draws_max"] = float(max(abs(np.corrcoef(u[k:], d[:len(d) - k])[0, 1]) for k in range(9)))
    if settings is not None:
        b = _blocks(result, n)
        ex = Excitation(n_dwellings=n, **settings)
        tt = result.time
        j = (((tt - tt[0] + 1e-6) // ex.slot).astype(int)) % len(ex.plan)
        out["guard_share"] = float(np.mean((b["dhw_cmd"] > 0.5) != ex.plan[j]))
        out["settings"] = dict(settings)
    return out


def fit_result(result, scenario_dir, n, *, draws=False, kind="one_step", step=STEP_S,
               burn_in_s=BURN_IN_DAYS * DAY_S, training="", holdout_s=0.0, method="reference",
               excitation=None):
    """Fit a PlantFit on a finished training run (``result``) of the scenario in ``scenario_dir``;
    the last ``holdout_s`` of it are left out of the fit and checked open loop (:func:`quality`)."""
    t, theta, theta_out, u, per, idx = aggregate(result, n, step, burn_in_s)
    n_hold = int(round(holdout_s / step))
    if len(u) - n_hold < 3:
        raise SettingsError(f"identification: holding out {holdout_s / DAY_S:g} days leaves {len(u) - n_hold} steps")
    d = None
    if draws:
        d = _draw_heat(scenario_dir, t[:-1])
        if d is None:
            raise SettingsError(f"identification: scenario {scenario_dir} has no dhw columns for draws=True")
    m = len(u) - n_hold
    fit = identify(theta[:m + 1], theta_out[:m], u[:m], kind=kind, d=None if d is None else d[:m])
    held = {}
    if n_hold:
        held = quality(fit.model, theta[m:], theta_out[m:], u[m:], None if d is None else d[m:], step)
        held["days"] = n_hold * step / DAY_S
    p_dhw, p_r2, p_mean = fit_power_map(result, n, step, burn_in_s)
    c_eb = float("nan")
    b = _blocks(result, n)
    if "Q_hp" in b:
        on = b["dhw_cmd"] > 0.5
        P, Q = np.sum(np.where(on, b["P_hp"], 0.0)), np.sum(np.where(on, b["Q_hp"], 0.0))
        if P > 0:
            c_eb = float(Q / P * step / (n * C_TANK))
    exc = excitation_check(result, scenario_dir, n, u, t[:-1], excitation) if method == "excitation" else \
        excitation_check(result, scenario_dir, n, u, t[:-1])
    return PlantFit(fit.a, fit.c, fit.e, bool(draws), fit.r2, fit.rmse, fit.resid_mean, fit.resid_std,
                    fit.n, p_dhw, p_r2, p_mean, training, fit.as_dict(), method, kind, fit.r2_one_step,
                    held, c_eb, exc)


def _cache_key(window, seed, weather, draws, kind, burn_in_s, pv_factor, method=METHOD, holdout_s=0.0,
               excitation=None):
    from .. import __version__
    from .run import weather_id

    ident = {"window": window, "seed": int(seed), "weather": weather_id(weather), "draws": bool(draws),
             "kind": kind, "burn_in_s": float(burn_in_s), "pv_factor": pv_factor, "version": __version__,
             "what": VERSION, "method": method,
             "holdout_s": float(holdout_s), "excitation": excitation}
    return hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()[:12]


def identify_plant(period, seed=0, weather=None, *, days=TRAIN_DAYS, draws=False, kind=KIND,
                   scenario_root=None, cache_dir=None, burn_in_days=BURN_IN_DAYS, rtol=1e-6,
                   method=METHOD, holdout_days=HOLDOUT_DAYS, excitation=None):
    """Fit the MPC's model and power map on a reference run before ``period``; returns a PlantFit.

    Parameters
    ----------
    period : str
        The evaluation period ("winter", "summer" or "START:END"); the training window is the
        ``days`` days before its first day (:func:`training_window`).
    seed, weather
        As for the evaluation run: the same plant, occupants and weather.
    draws : bool
        Also fit e, the draw variant's second disturbance.
    kind : {"horizon", "one_step", "simulation"}
        The residual :func:`pyctrl.mpc.identify` minimises (default the 24-h open-loop error).
    method : {"excitation", "reference"}
        The training run's controller (module docstring).
    holdout_days : float
        Days at the end of the training run left out of the fit and checked open loop.
    excitation : dict, optional
        Settings of the Excitation controller over its defaults (``seed`` defaults to ``seed``).
    scenario_root : path, optional
        Folder where the training scenario is made or reused (default: ``cache_dir``, else a
        temporary folder).
    cache_dir : path, optional
        Folder for the cached fit (identification_<key>.json); reused when present.

    The call the run layer makes before an MPC run:
    ``fit = identify_plant(period, seed, weather, cache_dir=ROOT)``, then the run's settings
    ``{**fit.settings(), ...}`` and ``run.json["identification"] = fit.record()``.
    """
    import tempfile

    from ..simulate import simulate
    from .run import ensure_scenario
    from .scenario import read_scenario

    if method not in METHODS:
        raise SettingsError(f"identification: method must be one of {', '.join(METHODS)}, got {method!r}")
    window = training_window(period, days)
    burn_in_s = float(burn_in_days) * DAY_S
    holdout_s = float(holdout_days) * DAY_S
    if burn_in_s + holdout_s >= days * DAY_S - 2 * STEP_S:
        raise SettingsError(f"identification: burn_in_days={burn_in_days} and holdout_days={holdout_days} "
                            f"leave nothing of a {days}-day window")
    exc = None
    if method == "excitation":
        exc = {"seed": int(seed), **(excitation or {})}
    cache = None
    if cache_dir is not None:
        key = _cache_key(window, seed, weather, draws, kind, burn_in_s, None, method, holdout_s, exc)
        cache = Path(cache_dir) / f"identification_{key}.json"
        if cache.is_file():
            try:
                rec = json.loads(cache.read_text())
                return PlantFit(**{k: rec[k] for k in PlantFit.__dataclass_fields__})
            except (ValueError, KeyError, TypeError):
                pass  # a damaged cache is fitted again
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(scenario_root or cache_dir or tmp)
        scen = ensure_scenario(window, seed, root, weather)
        meta = read_scenario(scen).meta
        n = int(meta["n_dwellings"])
        if method == "excitation":
            target, settings = "pyctrl.controllers.excitation:Excitation", {"n_dwellings": n, **exc}
        else:
            target, settings = "native:dhw_reference", None
        # Only the columns the fit reads (166 of the plant's 956): the result is copied whole.
        result = simulate("neighborhood", target, settings, period=60.0,
                          start_time=meta["start"], stop_time=meta["stop"], rtol=rtol,
                          params={"scenario": str(Path(scen).resolve())}, columns=training_columns(n))
        fit = fit_result(result, scen, n, draws=draws, kind=kind, burn_in_s=burn_in_s, training=window,
                         holdout_s=holdout_s, method=method, excitation=exc)
    if cache is not None:
        cache.parent.mkdir(parents=True, exist_ok=True)
        rec = fit.record()
        rec["fit"] = fit.fit
        _atomic.write_json(cache, rec)
    return fit


__all__ = ["PlantFit", "identify_plant", "training_window", "fit_result", "aggregate", "fit_power_map",
           "quality", "excitation_check"]
