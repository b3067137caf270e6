# SPDX-License-Identifier: BSD-3-Clause
"""The MPC's quadratic programme, the paper's equation (9), on OSQP.

Decision variables x = [u_0 .. u_{N-1}, z_1 .. z_N] with u in kW (numbers of
order 1-40, not 10^9 W^2) and z_i = s (theta_i - theta_c), theta_c the middle
of the comfort band and s = u_max / (T_M - T_m) in kW/K, so that u and z span
the same numeric range.  ADMM is sensitive to that: with theta in plain degC
OSQP needs about 1000 iterations for N = 96, with z about 200.

    min  sum_i (u_i + P_occ,i - P_PV,i)^2 + W u_i                         (9)
    s.t. theta_{i+1} = theta_i + a (theta_i - theta_out,i) + c u_i        (2)
         theta_0 = mean of the measured tank temperatures               (3)
         theta_out,i = the predicted outdoor temperature                (4)
         P_a(100) = P_m <= u_0 <= P_M = P_a(0)                          (5, 6)
         0 <= u_i <= n P_nom                      for i in 1..N-1       (7)
         T_m <= theta_i <= T_M                    for i in 1..N         (8)

(2)-(4) are the N equality rows ``z_{i+1} - (1+a) z_i - s c u_i =
s a (theta_c - theta_out,i)`` with theta_0 moved to the right side of the first; (6)-(8) are
box rows.  In OSQP's form 1/2 x'Px + q'x: P = 2 I on u, q = 2 (P_occ - P_PV)
+ W.  P and A are built once; a step changes only q, l and u
(:meth:`CentralQP.solve`), a new model only the 2N entries of A that hold a
and c (:meth:`CentralQP.set_model`), all through ``OSQP.update`` with the
solver's previous solution as warm start.

None of these QPs is infeasible while theta_0 lies in the comfort band or
can reach it in one step; they are degenerate (a linear term of order W /
1000 = 300 against a Hessian of 2), so ADMM may need thousands of
iterations to meet its tolerances.  ``max_iter`` is therefore 20000: on the
runs of the case study that removed every stop at the limit (the former
4000 left up to 24 of 289 plans of a run without a plan).  A solve that is
still not "solved" is tried once more from a cold start (zero warm start)
and, if that fails too, the condensed problem (z eliminated, N variables,
strictly convex) is solved by SLSQP (:meth:`CentralQP._exact`), checked for
feasibility; only if that fails as well is the solve reported as failed.
:attr:`CentralQP.stats` counts solves, failures, retries, exact solves and
iterations; ``keep_hardest=K`` keeps the K solves with
the most iterations (their q, l, u and warm start), which
:func:`save_hardest` writes as test fixtures and :func:`load_qp` reads.

A QP is infeasible when theta_0 lies so far below T_m (or above T_M) that no
admissible u brings theta_1 back into the band: with the identified c the
33 heat pumps raise the mean top temperature by about 0.3 K per step, so a
theta_0 of 51.4 degC cannot reach 52 degC at step 1.  The paper leaves
theta_0 unbounded for that reason but not theta_1.  Here (not in the paper)
the bounds (8) of each step are relaxed to the nearest the model can reach:
T_m,i = min(T_m, theta_i with u at its upper bounds), T_M,i = max(T_M,
theta_i with u at its lower bounds).  The plan then returns to the band as
fast as the model allows; inside the band nothing changes.  Such plans are
counted (``stats["relaxed"]``, :attr:`QPResult.relaxed`).
"""
from dataclasses import dataclass

import numpy as np
import osqp
import scipy.sparse as sp

from ..errors import SettingsError
from .model import AggregatedModel

_SOLVED = osqp.SolverStatus.OSQP_SOLVED


def _first_order(x, g, y0):
    """y[i] = g y[i-1] + x[i] with y[-1] = y0: what scipy.signal.lfilter([1], [1, -g], x,
    zi=[g y0]) computes, to the last bit (one product and one sum per step, in that order).
    Written out because importing scipy.signal costs each MPC run's process about 0.5 s of
    CPU, more than all of its uses in a run."""
    y = np.empty(len(x))
    prev = float(y0)
    for i, xi in enumerate(x.tolist()):
        prev = g * prev + xi
        y[i] = prev
    return y

#: OSQP settings used unless overridden; polishing makes the active set exact,
#: which keeps u_0 on its bounds when the bounds bind.  eps 1e-4 is 0.1 W on u
#: (the clearing's step is a whole heat pump, ~1 kW) and 2e-5 K on theta; at
#: 1e-5 the hardest QPs of the case study took up to 4775 iterations (above the
#: former max_iter 4000), at 1e-4 225-1200 (tests/fixtures/mpc_qps).
DEFAULT_SETTINGS = dict(eps_abs=1e-4, eps_rel=1e-4, max_iter=20000, polishing=True, verbose=False,
                        warm_starting=True)


@dataclass(frozen=True)
class QPResult:
    """One solve of :class:`CentralQP`."""

    ok: bool              #: True iff OSQP reports "solved"
    status: str           #: OSQP's status text
    u: np.ndarray         #: W, N planned heat-pump powers (NaN when not ok)
    theta: np.ndarray     #: degC, N+1 predicted states, theta[0] the measured one
    objective: float      #: value of (9) in W^2 (without the constant), NaN when not ok
    iterations: int
    y: np.ndarray         #: the dual variables (for KKT checks)
    relaxed: bool = False  #: the comfort bounds were relaxed to the reachable trajectory


class CentralQP:
    """The QP (9) of horizon N, built once.

    Parameters
    ----------
    N : int
        Horizon, in steps.
    model : AggregatedModel
        a and c of equation (2).
    T_m, T_M : float
        Comfort band of the aggregated temperature, degC.
    W : float
        Weight of the consumption in (9), W.
    u_max : float
        Upper bound (7) of u_i for i >= 1, W (33 P_nom).
    settings : dict, optional
        OSQP settings over :data:`DEFAULT_SETTINGS`.
    keep_hardest : int, default 0
        Keep the data of this many solves with the most iterations (``self.hardest``).
    """

    def __init__(self, N, model=None, T_m=52.0, T_M=60.0, W=0.0, u_max=33 * 1200.0, settings=None,
                 keep_hardest=0):
        if int(N) != N or N < 1:
            raise SettingsError(f"CentralQP: N must be a positive integer, got {N!r}")
        if not T_m < T_M:
            raise SettingsError(f"CentralQP: T_m must be < T_M, got {T_m!r} and {T_M!r}")
        self.N = N = int(N)
        self.model = model or AggregatedModel()
        self.T_m, self.T_M, self.W, self.u_max = float(T_m), float(T_M), float(W), float(u_max)
        a, c = self.model.a, self.model.c * 1000.0
        self._theta_c = 0.5 * (self.T_m + self.T_M)
        self._s = s = (self.u_max / 1000.0) / (self.T_M - self.T_m)
        # Equality rows i = 0..N-1 in COO, tagged so the positions of a and c in
        # the CSC data are known after conversion.
        rows, cols, vals, tags = [], [], [], []
        for i in range(N):
            rows += [i, i]
            cols += [N + i, i]                       # theta_{i+1}, u_i
            vals += [1.0, -s * c]
            tags += [0, 2]
            if i > 0:
                rows.append(i)
                cols.append(N + i - 1)               # theta_i
                vals.append(-(1.0 + a))
                tags.append(1)
        n = 2 * N
        eye_rows = list(range(N, N + n))
        rows += eye_rows
        cols += list(range(n))
        vals += [1.0] * n
        tags += [0] * n
        order = np.arange(len(vals), dtype=float) + 1.0
        shape = (N + n, n)
        A = sp.csc_matrix((vals, (rows, cols)), shape=shape)
        pos = sp.csc_matrix((order, (rows, cols)), shape=shape)
        where = pos.data.astype(int) - 1             # CSC slot -> COO entry
        tags = np.asarray(tags)[where]
        self._a_idx = np.flatnonzero(tags == 1)
        self._c_idx = np.flatnonzero(tags == 2)
        self._Ax = A.data.copy()
        P = sp.diags(np.r_[np.full(N, 2.0), np.zeros(N)], format="csc")
        self._l = np.empty(N + n)
        self._u = np.empty(N + n)
        self._l[N:2 * N] = 0.0
        self._u[N:2 * N] = self.u_max / 1000.0
        self._l[2 * N:] = s * (self.T_m - self._theta_c)
        self._u[2 * N:] = s * (self.T_M - self._theta_c)
        self._q = np.zeros(n)
        self._rhs = np.empty(N)
        opts = dict(DEFAULT_SETTINGS)
        opts.update(settings or {})
        self.settings = opts
        self.stats = {"solves": 0, "not_solved": 0, "retries": 0, "relaxed": 0, "exact": 0,
                      "iterations": []}
        self.relaxed = False
        self.keep_hardest = int(keep_hardest)
        self.hardest = []   # (iterations, dict of arrays), most iterations first
        self._last = None   # (x, y) of the last solve: the warm start of the next
        self._solver = osqp.OSQP()
        # The equality rows' bounds are set by every solve(); zeros until then.
        self._solver.setup(P, self._q, A, np.r_[np.zeros(N), self._l[N:]],
                           np.r_[np.zeros(N), self._u[N:]], **opts)
        self.P, self.A = P, A  # kept for independent checks (tests)

    def to_solver(self, u, theta):
        """x in the solver's variables from u (W, N) and theta (degC, N values theta_1..theta_N)."""
        return np.r_[np.asarray(u) / 1000.0, self._s * (np.asarray(theta) - self._theta_c)]

    def set_model(self, model):
        """Change a and c in place (no new factorisation structure)."""
        self.model = model
        self._Ax[self._a_idx] = -(1.0 + model.a)
        self._Ax[self._c_idx] = -self._s * model.c * 1000.0
        self.A.data[:] = self._Ax
        self._solver.update(Ax=self._Ax)

    def vectors(self, theta0, theta_out, P_occ, P_pv, P_m, P_M, d=None, u_max=None):
        """(q, l, u) of the QP for one step, in the solver's units (for tests)."""
        N, a, s, tc = self.N, self.model.a, self._s, self._theta_c
        # s a (theta_c - theta_out), and theta_0 moved into the first row.
        np.subtract(tc, theta_out, out=self._rhs)
        self._rhs *= s * a
        self._rhs[0] = s * ((1.0 + a) * theta0 - a * theta_out[0] - tc)
        if d is not None and self.model.e != 0.0:
            # The draw variant: e d_i on the right side of every model row.
            self._rhs += (s * self.model.e) * np.asarray(d, float)
        self._l[:N] = self._rhs
        self._u[:N] = self._rhs
        self._l[N] = P_m / 1000.0
        self._u[N] = P_M / 1000.0
        umax = self.u_max if u_max is None else u_max
        self._u[N + 1:2 * N] = umax / 1000.0
        self._relax(theta0, theta_out, d, P_m, P_M, umax)
        self._q[:N] = (np.asarray(P_occ) - np.asarray(P_pv)) * (2.0 / 1000.0) + self.W / 1000.0
        return self._q, self._l, self._u

    #: K inside the reachable trajectory: a relaxed bound leaves the solver this much room (at
    #: 1e-4 or 0.02 K the feasible set is so thin that ADMM can stop at its iteration limit
    #: when the recovery takes many steps; at 0.2 K, about two thirds of one full-power step
    #: of the identified model, it solves in a few thousand).
    RELAX_MARGIN = 0.2

    def _reach(self, theta0, theta_out, d, u0, ui):
        """theta_1..theta_N of the model with u_0 = u0 and u_i = ui (W), as one linear filter."""
        m = self.model
        x = -m.a * np.asarray(theta_out, float) + m.c * np.r_[u0, np.full(self.N - 1, ui)]
        if d is not None and m.e != 0.0:
            x = x + m.e * np.asarray(d, float)
        return _first_order(x, 1.0 + m.a, theta0)

    def _relax(self, theta0, theta_out, d, P_m, P_M, umax):
        N, s, tc = self.N, self._s, self._theta_c
        hi = self._reach(theta0, theta_out, d, P_M, umax)
        lo = self._reach(theta0, theta_out, d, P_m, 0.0)
        T_lo = np.minimum(self.T_m, hi - self.RELAX_MARGIN)
        T_hi = np.maximum(self.T_M, lo + self.RELAX_MARGIN)
        self.relaxed = bool(np.any(T_lo < self.T_m) or np.any(T_hi > self.T_M))
        self._l[2 * N:] = s * (T_lo - tc)
        self._u[2 * N:] = s * (T_hi - tc)

    def solve(self, theta0, theta_out, P_occ, P_pv, P_m=0.0, P_M=None, d=None, u_max=None):
        """Solve for one step.

        Parameters
        ----------
        theta0 : float
            Mean measured tank temperature, degC.
        theta_out, P_occ, P_pv : arrays of N floats
            Predicted outdoor temperature (degC), household and PV power (W).
        P_m, P_M : float
            Bounds (6) of u_0 from the bidding curves, W; P_M defaults to u_max.
        d : array of N floats, optional
            Predicted heat of the DHW draws, W (used when the model's e is not 0).
        u_max : float, optional
            Bound (7) of u_1..u_{N-1} for this solve, W (default: the constructor's).

        Returns
        -------
        QPResult
        """
        if P_M is None:
            P_M = self.u_max if u_max is None else u_max
        q, l, u = self.vectors(theta0, theta_out, P_occ, P_pv, P_m, P_M, d, u_max)
        self._solver.update(q=q, l=l, u=u)
        warm = self._last
        # Statuses are results here, not exceptions: the caller falls back on them.
        res = self._solver.solve(raise_error=False)
        iters = int(res.info.iter)
        ok = res.info.status_val == _SOLVED and np.all(np.isfinite(res.x))
        if not ok:
            # A warm start from a far plan can stall ADMM: one retry from zero.
            self.stats["retries"] += 1
            self._solver.warm_start(x=np.zeros(2 * self.N), y=np.zeros(3 * self.N))
            res = self._solver.solve(raise_error=False)
            iters += int(res.info.iter)
            ok = res.info.status_val == _SOLVED and np.all(np.isfinite(res.x))
        status = str(res.info.status)
        x = res.x if ok else None
        if not ok:
            # ADMM can crawl on these nearly linear QPs (W/1000 against a Hessian of 2, the
            # optimum on a vertex): solve the condensed problem in u exactly instead.
            x = self._exact(q, l, u, res.x)
            ok = x is not None
            if ok:
                self.stats["exact"] += 1
                status = "solved (condensed SLSQP after OSQP: " + status + ")"
        self.stats["solves"] += 1
        self.stats["relaxed"] += self.relaxed
        self.stats["iterations"].append(iters)
        if not ok:
            self.stats["not_solved"] += 1
        if self.keep_hardest:
            self._keep(iters, status, q, l, u, warm)
        # What OSQP will warm-start the next solve from, whatever this one's status.
        self._last = None if res.x is None or res.y is None else (np.array(res.x), np.array(res.y))
        N = self.N
        if ok:
            uW = x[:N] * 1000.0
            theta = np.r_[theta0, self._theta_c + x[N:] / self._s]
            d = np.asarray(P_occ) - np.asarray(P_pv)
            obj = float(np.sum(uW * uW + 2.0 * uW * d) + self.W * np.sum(uW))
        else:
            uW = np.full(N, np.nan)
            theta = np.full(N + 1, np.nan)
            obj = float("nan")
        return QPResult(bool(ok), status, uW, theta, obj, iters,
                        None if res.y is None else np.array(res.y), self.relaxed)

    def _exact(self, q, l, u, x_admm):
        """x of the QP by SLSQP on the condensed problem (z eliminated), or None.

        The model rows give z = z_free + H u (H lower triangular), so the QP is
        min u'u + q_u'u over the box of u and l_z <= z_free + H u <= u_z, strictly
        convex with N variables.  Used only when OSQP stops without a solution."""
        from scipy.optimize import minimize

        N = self.N
        A = self.A.toarray()[:N]                  # [-(s c) on u | bidiagonal on z]
        Ez, Eu = A[:, N:], A[:, :N]
        rhs = l[:N]
        try:
            Einv = np.linalg.inv(Ez)
        except np.linalg.LinAlgError:
            return None
        z_free, H = Einv @ rhs, -Einv @ Eu
        lu, uu = l[N:2 * N], u[N:2 * N]
        lz, uz = l[2 * N:], u[2 * N:]
        qu = q[:N]
        start = np.clip(np.nan_to_num(x_admm[:N]) if x_admm is not None else lu, lu, uu)
        cons = [{"type": "ineq", "fun": lambda v: z_free + H @ v - lz, "jac": lambda v: H},
                {"type": "ineq", "fun": lambda v: uz - z_free - H @ v, "jac": lambda v: -H}]
        # The objective scaled to order 1 (q_u is W/1000 ~ 10^2-10^3): SLSQP's tolerances are absolute.
        k = 1.0 / max(1.0, float(np.max(np.abs(qu))))
        r = minimize(lambda v: k * (v @ v + qu @ v), start, jac=lambda v: k * (2.0 * v + qu), method="SLSQP",
                     bounds=list(zip(lu, uu)), constraints=cons, options={"ftol": 1e-12, "maxiter": 500})
        # Status 8 ("positive directional derivative in the line search") is SLSQP at the limit of
        # its precision, at the optimum on these problems; feasibility is checked below either way.
        if not (r.success or r.status == 8) or not np.all(np.isfinite(r.x)):
            return None
        v = np.clip(r.x, lu, uu)
        z = z_free + H @ v
        tol = 1e-6 + 1e-4 * max(1.0, float(np.max(np.abs(z))))
        if np.any(z < lz - tol) or np.any(z > uz + tol):
            return None
        return np.r_[v, z]

    def _keep(self, iters, status, q, l, u, warm):
        if len(self.hardest) >= self.keep_hardest and iters <= self.hardest[-1][0]:
            return
        rec = {"q": q.copy(), "l": l.copy(), "u": u.copy(), "iterations": np.int64(iters),
               "status": np.array(status)}
        if warm is not None:
            rec["x0"], rec["y0"] = warm
        self.hardest.append((iters, rec))
        self.hardest.sort(key=lambda r: -r[0])
        del self.hardest[self.keep_hardest:]

    def problem(self):
        """(P, A) in OSQP's form, CSC (the constant part of every solve)."""
        return self.P, self.A


def save_hardest(qp, directory, prefix):
    """Write ``qp.hardest`` as DIRECTORY/PREFIX_<rank>.npz (P, A as CSC arrays, q, l, u, the
    warm start x0, y0 when there was one, the iterations and status of the run); returns the paths."""
    from pathlib import Path

    out = []
    d = Path(directory)
    d.mkdir(parents=True, exist_ok=True)
    for rank, (_, rec) in enumerate(qp.hardest):
        arrays = dict(rec)
        for name, M in (("P", qp.P), ("A", qp.A)):
            arrays[f"{name}_data"], arrays[f"{name}_indices"] = M.data, M.indices
            arrays[f"{name}_indptr"], arrays[f"{name}_shape"] = M.indptr, np.array(M.shape)
        path = d / f"{prefix}_{rank}.npz"
        np.savez_compressed(path, **arrays)
        out.append(path)
    return out


def load_qp(path):
    """A QP written by :func:`save_hardest`: dict with P, A (CSC), q, l, u, x0, y0 (or None),
    iterations, status."""
    with np.load(path, allow_pickle=False) as z:
        f = {k: z[k] for k in z.files}
    qp = {k: f[k] for k in ("q", "l", "u")}
    for name in ("P", "A"):
        qp[name] = sp.csc_matrix((f[f"{name}_data"], f[f"{name}_indices"], f[f"{name}_indptr"]),
                                 shape=tuple(f[f"{name}_shape"]))
    qp["x0"], qp["y0"] = f.get("x0"), f.get("y0")
    qp["iterations"], qp["status"] = int(f["iterations"]), str(f["status"])
    return qp

