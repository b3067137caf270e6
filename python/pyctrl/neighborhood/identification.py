# SPDX-License-Identifier: BSD-3-Clause
"""Identification of the MPC's aggregated model on the plant itself, as the paper does it.

:func:`identify_plant` runs the reference controller (native:dhw_reference) on the same
plant, seed and weather over a training window that ends where the evaluation period starts
(default the 7 days before it), and fits on it by Levenberg-Marquardt
(``scipy.optimize.least_squares(method="lm")``, :func:`pyctrl.mpc.identify`):

- a and c of equation (2), theta the mean of the 33 top sensors (3) at each 900 s
  boundary, theta_out the mean outdoor temperature and u the mean electric power of the
  heat pumps in DHW mode over each step; with ``draws=True`` (the labelled variant, not in
  the paper) also e, the effect of the predicted heat of the DHW draws;
- the power map p_dhw = [b0, b1, b2, b3] (linear least squares): a heat pump's mean
  electric power over a whole 900 s period in DHW mode against T_out, T_bottom and T_top
  at the period's start, what :class:`~pyctrl.controllers.market_mpc.MarketMPC` bids.

The residual is the one-step (equation) error theta[i+1] - model(theta[i]) by default:
the quantity whose mean the MPC's per-plan bias measures.  R^2 is that of the one-step
increments theta[i+1] - theta[i] (the draws, which the paper's model does not see, are most
of their variance).  The first ``burn_in_days`` of the training run are left out: the run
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
                "training": self.training, "fit": dict(self.fit)}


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


def training_columns(n):
    """The result columns :func:`fit_result` needs from a training run of ``n`` dwellings."""
    return [f"{q}[{k}]" for q in FIT_QUANTITIES for k in range(1, n + 1)] + ["T_out"]


def _blocks(result, n):
    """Per-dwelling arrays (rows, n) of the measurement columns the fit needs."""
    def block(name):
        try:
            return np.column_stack([result[f"{name}[{k}]"] for k in range(1, n + 1)])
        except KeyError:
            raise SettingsError(f"identification: the training run has no column {name}[k]; "
                                "the plant must report it") from None
    return {q: block(q) for q in FIT_QUANTITIES}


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


def fit_result(result, scenario_dir, n, *, draws=False, kind="one_step", step=STEP_S,
               burn_in_s=BURN_IN_DAYS * DAY_S, training=""):
    """Fit a PlantFit on a finished reference run (``result``) of the scenario in ``scenario_dir``."""
    t, theta, theta_out, u, per, idx = aggregate(result, n, step, burn_in_s)
    d = None
    if draws:
        pred = Predictions(scenario_dir, step, 1)
        if not pred.has_draws:
            raise SettingsError(f"identification: scenario {scenario_dir} has no dhw columns for draws=True")
        d = np.array([pred.draws(ti, 1)[0] for ti in t[:-1]])
    fit = identify(theta, theta_out, u, kind=kind, d=d)
    p_dhw, p_r2, p_mean = fit_power_map(result, n, step, burn_in_s)
    return PlantFit(fit.a, fit.c, fit.e, bool(draws), fit.r2, fit.rmse, fit.resid_mean, fit.resid_std,
                    fit.n, p_dhw, p_r2, p_mean, training, fit.as_dict())


def _cache_key(window, seed, weather, draws, kind, burn_in_s, pv_factor):
    from .. import __version__
    from .run import weather_id

    ident = {"window": window, "seed": int(seed), "weather": weather_id(weather), "draws": bool(draws),
             "kind": kind, "burn_in_s": float(burn_in_s), "pv_factor": pv_factor, "version": __version__,
             "what": "identify_plant/1"}
    return hashlib.sha256(json.dumps(ident, sort_keys=True).encode()).hexdigest()[:12]


def identify_plant(period, seed=0, weather=None, *, days=TRAIN_DAYS, draws=False, kind="one_step",
                   scenario_root=None, cache_dir=None, burn_in_days=BURN_IN_DAYS, rtol=1e-6):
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
    kind : {"one_step", "simulation"}
        The residual :func:`pyctrl.mpc.identify` minimises.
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

    window = training_window(period, days)
    burn_in_s = float(burn_in_days) * DAY_S
    if burn_in_s >= days * DAY_S - 2 * STEP_S:
        raise SettingsError(f"identification: burn_in_days={burn_in_days} leaves nothing of a {days}-day window")
    cache = None
    if cache_dir is not None:
        cache = Path(cache_dir) / f"identification_{_cache_key(window, seed, weather, draws, kind, burn_in_s, None)}.json"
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
        # Only the columns the fit reads (133 of the plant's 956): the result is copied whole.
        result = simulate("neighborhood", "native:dhw_reference", None, period=60.0,
                          start_time=meta["start"], stop_time=meta["stop"], rtol=rtol,
                          params={"scenario": str(Path(scen).resolve())}, columns=training_columns(n))
        fit = fit_result(result, scen, n, draws=draws, kind=kind, burn_in_s=burn_in_s, training=window)
    if cache is not None:
        cache.parent.mkdir(parents=True, exist_ok=True)
        rec = fit.record()
        rec["fit"] = fit.fit
        _atomic.write_json(cache, rec)
    return fit


__all__ = ["PlantFit", "identify_plant", "training_window", "fit_result", "aggregate", "fit_power_map"]
