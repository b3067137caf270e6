# SPDX-License-Identifier: BSD-3-Clause
"""Identification of the aggregated model's a and c by Levenberg-Marquardt.

The paper fits equation (2) by least squares with Levenberg-Marquardt; this
does it with ``scipy.optimize.least_squares(method="lm")``, on one of two
residuals:

``"simulation"`` (default)  theta_sim[i] - theta[i], theta_sim run from theta[0]
                            with the measured theta_out and u: the error the MPC
                            makes over a horizon, nonlinear in a;
``"one_step"``              theta[i+1] - model(theta[i]): linear, a good start;
``"horizon"``               theta_sim[s+h] - theta[s+h] for h = 1..``horizon``
                            from every ``stride``-th start s, each run from the
                            measured theta[s] (multiple shooting): the error
                            of the MPC's plans over its horizon (24 h), without
                            the single long simulation's accumulation of the
                            unmodelled draws over days.

The one-step fit starts the simulation fit.  :class:`Fit` reports the fit's
quality: RMSE, R^2 of what was fitted (the one-step increments theta[i+1] -
theta[i], or the simulated trajectory), standard errors of the parameters
from the Jacobian at the optimum, and the mean and standard deviation of the
one-step residuals (measured minus predicted, the sign of the MPC's per-plan
bias).  With the heat of the DHW draws ``d`` (the draw variant, not in the
paper) a third parameter e is fitted.
"""
from dataclasses import dataclass

import numpy as np

from ..errors import PyctrlError
from .model import AggregatedModel


@dataclass(frozen=True)
class Fit:
    """Result of :func:`identify`."""

    model: AggregatedModel   #: the identified a and c (and e with draws)
    rmse: float              #: K, root mean square of the residuals
    r2: float                #: 1 - SSE / variance of the fitted target about its mean
    stderr_a: float          #: standard error of a (from (J^T J)^-1 s^2)
    stderr_c: float          #: standard error of c
    n: int                   #: number of residuals
    kind: str                #: "simulation" or "one_step"
    status: int              #: least_squares' status (> 0: converged)
    message: str
    stderr_e: float = float("nan")  #: standard error of e (NaN without draws)
    #: K, mean and standard deviation of the one-step residuals theta[i+1] - model(theta[i])
    #: whatever ``kind``: the in-sample counterpart of the MPC's per-plan bias.
    resid_mean: float = float("nan")
    resid_std: float = float("nan")
    #: R^2 of the one-step increments whatever ``kind`` (comparable between kinds).
    r2_one_step: float = float("nan")

    @property
    def a(self):
        return self.model.a

    @property
    def c(self):
        return self.model.c

    @property
    def e(self):
        return self.model.e

    def as_dict(self):
        """The fit as JSON-ready numbers (what run.json records)."""
        return {"a": self.a, "c": self.c, "e": self.e, "r2": self.r2, "rmse": self.rmse,
                "resid_mean": self.resid_mean, "resid_std": self.resid_std,
                "stderr_a": self.stderr_a, "stderr_c": self.stderr_c, "stderr_e": self.stderr_e,
                "n": self.n, "kind": self.kind, "status": self.status, "r2_one_step": self.r2_one_step}


def _model(p):
    return AggregatedModel(p[0], p[1], p[2] if len(p) > 2 else 0.0)


def open_loop(model, theta, theta_out, u, h, d=None, starts=None):
    """(predicted, measured) theta h steps after every start s (default all s with s + h <= N),
    each prediction run open loop from the measured theta[s] with the measured theta_out and u.

    The starts are advanced together (one vector), so this costs h vector steps."""
    theta = np.asarray(theta, float)
    theta_out = np.asarray(theta_out, float)
    u = np.asarray(u, float)
    d = np.zeros(len(u)) if d is None else np.asarray(d, float)
    s = np.arange(0, len(u) - h + 1) if starts is None else np.asarray(starts, int)
    x = theta[s].copy()
    for j in range(h):
        i = s + j
        x = x + model.a * (x - theta_out[i]) + model.c * u[i] + model.e * d[i]
    return x, theta[s + h]


def _horizon_residual(p, theta, theta_out, u, d, horizon, stride):
    """theta_sim[s+h] - theta[s+h], h = 1..horizon, every stride-th start (kind "horizon")."""
    s = np.arange(0, len(u) - horizon + 1, stride)
    x = theta[s].copy()
    out = np.empty((horizon, len(s)))
    e = p[2] if len(p) > 2 else 0.0
    for j in range(horizon):
        i = s + j
        x = x + p[0] * (x - theta_out[i]) + p[1] * u[i] + (e * d[i] if d is not None else 0.0)
        out[j] = x - theta[i + 1]
    return out.ravel()


def identify(theta, theta_out, u, kind="simulation", x0=None, d=None, horizon=96, stride=4):
    """Fit a and c of equation (2) (and e, with draws ``d``) to a sampled trajectory.

    Parameters
    ----------
    theta : array of N+1 floats
        Aggregated tank temperature at each sample, degC.
    theta_out : array of N floats
        Outdoor temperature over each step, degC.
    u : array of N floats
        Total heat-pump power over each step, W.
    kind : {"simulation", "one_step", "horizon"}
        The residual to minimise (module docstring).
    horizon, stride : int
        Steps of each open-loop prediction and between their starts (kind "horizon").
    x0 : (a, c) or (a, c, e), optional
        Start of the simulation fit; default: the one-step fit.
    d : array of N floats, optional
        Heat of the DHW draws over each step, W (the draw variant; fits e too).

    Returns
    -------
    Fit
    """
    theta = np.asarray(theta, float)
    theta_out = np.asarray(theta_out, float)
    u = np.asarray(u, float)
    n = len(u)
    if len(theta) != n + 1 or len(theta_out) != n:
        raise ValueError(f"identify: theta needs {n + 1} samples and theta_out {n} for {n} inputs, "
                         f"got {len(theta)} and {len(theta_out)}")
    if d is not None:
        d = np.asarray(d, float)
        if len(d) != n:
            raise ValueError(f"identify: d needs {n} values for {n} inputs, got {len(d)}")
    if n < 3:
        raise ValueError(f"identify: needs at least 3 steps, got {n}")
    if kind not in ("simulation", "one_step", "horizon"):
        raise ValueError(f"identify: kind must be 'simulation', 'one_step' or 'horizon', got {kind!r}")
    if kind == "horizon":
        horizon = min(int(horizon), n)
        if horizon < 1 or int(stride) < 1:
            raise ValueError(f"identify: horizon and stride must be >= 1, got {horizon} and {stride}")
    if not (np.all(np.isfinite(theta)) and np.all(np.isfinite(theta_out)) and np.all(np.isfinite(u))
            and (d is None or np.all(np.isfinite(d)))):
        raise ValueError("identify: the data hold NaN or infinite values")
    # Scale c (and e) to the order of a so LM's finite differences and steps are balanced.
    scale = [1.0, 1.0 / max(np.max(np.abs(u)), 1.0)]
    cols = [theta[:-1] - theta_out, u]
    if d is not None:
        scale.append(1.0 / max(np.max(np.abs(d)), 1.0))
        cols.append(d)
    scale = np.array(scale)
    dtheta = theta[1:] - theta[:-1]
    X = np.column_stack(cols) * scale

    def one_step(q):
        return X @ q - dtheta

    # Imported here: scipy.optimize costs a process about 0.3 s of CPU, which every MPC run
    # would pay through pyctrl.mpc without ever fitting.
    from scipy.optimize import least_squares

    fit = least_squares(one_step, np.zeros(len(scale)), method="lm")
    if kind == "simulation":
        start = fit.x if x0 is None else np.asarray(x0, float) / scale
        fit = least_squares(lambda q: _model(q * scale).simulate(theta[0], theta_out, u, d)[1:] - theta[1:],
                            start, method="lm")
    elif kind == "horizon":
        start = fit.x if x0 is None else np.asarray(x0, float) / scale
        fit = least_squares(lambda q: _horizon_residual(q * scale, theta, theta_out, u, d, horizon, int(stride)),
                            start, method="lm")
    if fit.status <= 0:
        raise PyctrlError(f"identify: Levenberg-Marquardt did not converge ({fit.message})")
    p = fit.x * scale
    model = _model(p)
    r = fit.fun
    sse = float(r @ r)
    dof = max(len(r) - len(p), 1)
    try:
        cov = np.linalg.inv(fit.jac.T @ fit.jac) * (sse / dof)
        se = np.sqrt(np.abs(np.diag(cov))) * scale
    except np.linalg.LinAlgError:  # e.g. u constant zero: c is not identifiable
        se = np.full(len(p), np.inf)
    if kind == "one_step":
        target = dtheta
    elif kind == "simulation":
        target = theta[1:]
    else:  # the measured theta at every predicted point
        s0 = np.arange(0, n - horizon + 1, int(stride))
        target = np.concatenate([theta[s0 + j + 1] for j in range(horizon)])
    sst = float(np.sum((target - target.mean()) ** 2))
    r2 = 1.0 - sse / sst if sst > 0 else float("nan")
    one = X @ (p / scale) - dtheta
    sst1 = float(np.sum((dtheta - dtheta.mean()) ** 2))
    r2_one = 1.0 - float(one @ one) / sst1 if sst1 > 0 else float("nan")
    return Fit(model, float(np.sqrt(sse / len(r))), r2, float(se[0]), float(se[1]), len(r), kind,
               int(fit.status), str(fit.message), float(se[2]) if len(se) > 2 else float("nan"),
               float(-one.mean()), float(one.std()), r2_one)


def identify_from_measurements(times, rows, period=900.0, kind="simulation"):
    """Fit a and c from neighbourhood measurements logged every sample.

    ``rows`` holds one measurement vector u of the neighbourhood interface per
    time in ``times`` (for instance the measurement columns of a pyctrl-sim
    result).  theta is the mean of T_top at the period boundaries, theta_out
    and u (the sum of P_hp while dhw_cmd is 1) their means over each period.
    """
    from ..neighborhood.interface import Measurements
    times = np.asarray(times, float)
    rows = np.asarray(rows, float)
    ms = [Measurements(r) for r in rows]
    T = np.array([m.T_top.mean() for m in ms])
    To = np.array([m.T_out for m in ms])
    P = np.array([float(np.sum(m.P_hp * (m.dhw_cmd > 0.5))) for m in ms])
    edges = np.arange(times[0], times[-1] + 1e-9, period)
    idx = np.searchsorted(times, edges)
    theta = T[idx]
    theta_out = np.array([To[i:j].mean() for i, j in zip(idx[:-1], idx[1:])])
    u = np.array([P[i:j].mean() for i, j in zip(idx[:-1], idx[1:])])
    return identify(theta, theta_out, u, kind=kind)
