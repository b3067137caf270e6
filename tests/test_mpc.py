# SPDX-License-Identifier: BSD-3-Clause
"""The central MPC: the OSQP solution of (9) against an independent solve,
KKT residuals, in-place updates and warm start, identification of a and c,
the predictions, and the fallback when OSQP finds no plan."""
import logging

import numpy as np
import pytest
from scipy.optimize import minimize

from pyctrl.controllers.market_mpc import MarketMPC
from pyctrl.controllers.reference import Reference
from pyctrl.mpc import AggregatedModel, CentralQP, Predictions, identify, write_scenario
from pyctrl.neighborhood.interface import pack_measurements

TIGHT = dict(eps_abs=1e-9, eps_rel=1e-9, max_iter=200000)
MODEL = AggregatedModel(a=-0.002, c=4e-5)


def paper_problem(N, rng):
    """Predictions with a PV surplus around the middle, and a forced minimum u_0."""
    T_out = rng.uniform(0, 15, N)
    P_occ = rng.uniform(5e3, 2e4, N)
    P_pv = 4e4 * np.sin(np.linspace(0, np.pi, N)) ** 2
    return T_out, P_occ, P_pv


def scipy_solve(N, model, theta0, T_out, P_occ, P_pv, P_m, P_M, T_m, T_M, W, u_max):
    """Equation (9) written out again from the paper, solved by SLSQP in kW."""
    def theta(u_kw):
        th, out = theta0, []
        for i in range(N):
            th = th + model.a * (th - T_out[i]) + model.c * 1000.0 * u_kw[i]
            out.append(th)
        return np.array(out)

    d = (P_occ - P_pv) / 1000.0
    def J(x):
        return float(np.sum((x + d) ** 2) + W / 1000.0 * np.sum(x))

    def grad(x):
        return 2.0 * (x + d) + W / 1000.0

    cons = [{"type": "ineq", "fun": lambda x: theta(x) - T_m},
            {"type": "ineq", "fun": lambda x: T_M - theta(x)}]
    bounds = [(P_m / 1000.0, P_M / 1000.0)] + [(0.0, u_max / 1000.0)] * (N - 1)
    x0 = np.full(N, P_m / 1000.0)
    r = minimize(J, x0, jac=grad, method="SLSQP", bounds=bounds, constraints=cons,
                 options={"ftol": 1e-11, "maxiter": 1000})
    assert r.success, r.message
    return r.x * 1000.0, J(r.x) * 1e6


@pytest.mark.parametrize("N, theta0, P_m, W", [(4, 56.0, 2400.0, 0.0), (8, 59.0, 0.0, 1000.0),
                                               (12, 52.5, 6000.0, 3000.0)])
def test_qp_agrees_with_an_independent_solve(N, theta0, P_m, W):
    rng = np.random.default_rng(N)
    T_out, P_occ, P_pv = paper_problem(N, rng)
    qp = CentralQP(N, MODEL, 52.0, 60.0, W, 39600.0, TIGHT)
    r = qp.solve(theta0, T_out, P_occ, P_pv, P_m, 30000.0)
    assert r.ok, r.status
    u_ref, J_ref = scipy_solve(N, MODEL, theta0, T_out, P_occ, P_pv, P_m, 30000.0, 52.0, 60.0, W, 39600.0)
    const = float(np.sum((P_occ - P_pv) ** 2))
    assert r.objective + const == pytest.approx(J_ref, rel=1e-6, abs=1e-2)
    np.testing.assert_allclose(r.u, u_ref, atol=1.0)   # W, of up to 39600
    np.testing.assert_allclose(r.theta, np.r_[theta0, MODEL.simulate(theta0, T_out, r.u)[1:]], atol=1e-6)
    assert np.all(r.theta[1:] <= 60.0 + 1e-6) and np.all(r.theta[1:] >= 52.0 - 1e-6)
    assert P_m - 1e-3 <= r.u[0] <= 30000.0 + 1e-3


def test_kkt_residuals_vanish():
    N = 16
    rng = np.random.default_rng(1)
    T_out, P_occ, P_pv = paper_problem(N, rng)
    qp = CentralQP(N, MODEL, 52.0, 60.0, 500.0, 39600.0, TIGHT)
    r = qp.solve(57.0, T_out, P_occ, P_pv, 1200.0, 20000.0)
    assert r.ok
    q, l, u = (v.copy() for v in qp.vectors(57.0, T_out, P_occ, P_pv, 1200.0, 20000.0))
    x = qp.to_solver(r.u, r.theta[1:])
    y = r.y
    Ax = qp.A @ x
    assert np.max(np.abs(qp.P @ x + q + qp.A.T @ y)) < 1e-6            # stationarity
    assert np.all(Ax >= l - 1e-6) and np.all(Ax <= u + 1e-6)            # primal feasibility
    # Complementarity: y > 0 only on upper bounds, y < 0 only on lower ones.
    assert np.all((y <= 1e-6) | (np.abs(Ax - u) < 1e-6))
    assert np.all((y >= -1e-6) | (np.abs(Ax - l) < 1e-6))


def test_set_model_updates_in_place_and_warm_start_pays():
    N = 48
    rng = np.random.default_rng(2)
    T_out, P_occ, P_pv = paper_problem(N, rng)
    qp = CentralQP(N, AggregatedModel(), 52.0, 60.0, 1000.0)
    first = qp.solve(55.0, T_out, P_occ, P_pv)
    again = qp.solve(55.0, T_out, P_occ, P_pv)
    assert first.ok and again.ok and again.iterations < first.iterations
    qp.set_model(MODEL)
    fresh = CentralQP(N, MODEL, 52.0, 60.0, 1000.0)
    a, b = qp.solve(55.0, T_out, P_occ, P_pv), fresh.solve(55.0, T_out, P_occ, P_pv)
    assert a.ok and b.ok
    np.testing.assert_allclose(a.u, b.u, atol=50.0)
    np.testing.assert_allclose(qp.A.toarray(), fresh.A.toarray())


@pytest.mark.parametrize("kind", ["simulation", "one_step"])
def test_identification_recovers_known_a_and_c(kind):
    rng = np.random.default_rng(3)
    n = 400
    true = AggregatedModel(a=-0.0015, c=5.2e-5)
    # On/off heat pumps: total power in steps of 1200 W, as the plant produces.
    u = 1200.0 * rng.integers(0, 12, n)
    T_out = 8 + 5 * np.sin(np.arange(n) * 2 * np.pi / 96)
    theta = true.simulate(55.0, T_out, u - 4000.0)  # a draw-like offset keeps theta bounded
    exact = identify(theta, T_out, u - 4000.0, kind=kind)
    assert exact.a == pytest.approx(true.a, rel=1e-6) and exact.c == pytest.approx(true.c, rel=1e-6)
    assert exact.rmse < 1e-8 and exact.r2 > 0.999999
    noisy = theta + rng.normal(0, 0.01, n + 1)
    fit = identify(noisy, T_out, u - 4000.0, kind=kind)
    assert abs(fit.a - true.a) < 4 * fit.stderr_a + 1e-12
    assert abs(fit.c - true.c) < 4 * fit.stderr_c + 1e-15
    assert 0.005 < fit.rmse < 0.05
    assert fit.status > 0 and fit.n == n


def test_identify_rejects_bad_shapes():
    with pytest.raises(ValueError, match="theta needs 11"):
        identify(np.zeros(10), np.zeros(10), np.zeros(10))


def scenario(tmp_path, n=4, days=2, pv_peak=3000.0):
    start = 76 * 86400.0
    rows = days * 1440
    t = start + 60.0 * np.arange(rows)
    tod = (t % 86400) / 3600
    pv = np.maximum(0.0, np.sin(np.pi * (tod - 7) / 12))[:, None] * np.full((1, n), pv_peak)
    load = 300.0 + 50.0 * np.arange(n)[None, :] + 0 * pv
    T_out = 5 + 0.001 * np.arange(rows)
    return write_scenario(tmp_path / "scen", start, T_out, load, pv), start, T_out, load, pv


def test_predictions_are_block_means_and_hold_the_last_row(tmp_path):
    d, start, T_out, load, pv = scenario(tmp_path)
    p = Predictions(d, 900.0, 96)
    t = start + 60.0 * 7
    To, Po, Pp = p.horizon(t, 4)
    np.testing.assert_allclose(To, [T_out[7 + 15 * i: 22 + 15 * i].mean() for i in range(4)], rtol=1e-12)
    np.testing.assert_allclose(Po, [load[7 + 15 * i: 22 + 15 * i].sum(axis=1).mean() for i in range(4)])
    np.testing.assert_allclose(Pp, [pv[7 + 15 * i: 22 + 15 * i].sum(axis=1).mean() for i in range(4)])
    late = p.horizon(start + 60.0 * (len(T_out) - 1), 96)[0]
    np.testing.assert_allclose(late, T_out[-1], rtol=1e-12)


def test_market_mpc_plans_clears_and_holds(tmp_path):
    d, start, *_ = scenario(tmp_path, n=6)
    c = MarketMPC(scenario=str(d), N=48, log_market=True)
    T = np.array([51.0, 53.0, 55.0, 57.0, 59.0, 61.0])
    y = c.exchange(start, pack_measurements(6, time=start, T_top=T))
    r = c.rounds[-1]
    assert c.plan.ok and r.equilibrium.P_m == 1200.0 and r.equilibrium.P_M == 6000.0
    assert r.equilibrium.P_m - 1e-6 <= c.plan.u[0] <= r.equilibrium.P_M + 1e-6
    assert abs(sum(y) * 1200.0 - c.plan.u[0]) <= 1200.0
    assert y[0] == 1.0 and y[5] == 0.0
    held = list(y)
    # 60 s later, within the band: held; one tank has fallen below T_min: forced on.
    T2 = T.copy()
    T2[2] = 51.5
    y2 = c.exchange(start + 60, pack_measurements(6, time=start + 60, T_top=T2))
    assert [v for k, v in enumerate(y2) if k != 2] == [v for k, v in enumerate(held) if k != 2]
    assert y2[2] == 1.0 and len(c.rounds) == 1
    c.exchange(start + 900, pack_measurements(6, time=start + 900, T_top=T))
    assert len(c.rounds) == 2 and c.stats == {"plans": 2, "fallbacks": 0}


def test_fallback_to_reference_hysteresis(tmp_path, caplog):
    d, start, *_ = scenario(tmp_path, n=5)
    c = MarketMPC(scenario=str(d), N=48, osqp={"max_iter": 1}, a=-0.001, c=2e-5)
    ref = Reference(n_dwellings=5)
    T = 56.0 + np.array([0.0, 0.5, 1.0, 13.5, 14.5])
    with caplog.at_level(logging.WARNING, logger="pyctrl.mpc"):
        for k in range(3):
            u = pack_measurements(5, time=start + 60 * k, T_top=T - 0.7 * k)
            assert list(c.exchange(start + 60 * k, u)) == list(ref.exchange(start + 60 * k, u))
    assert c.stats["fallbacks"] == 1 and c.fallback
    assert any("no plan" in m and "maximum" in m for m in caplog.messages), caplog.messages


def test_theta0_below_the_band_relaxes_instead_of_failing(tmp_path):
    """A theta_0 the model cannot bring back to T_min in one step gives a plan that climbs as
    fast as the model allows (every bound met from the step it can be met), not a fallback."""
    d, start, *_ = scenario(tmp_path, n=5)
    c = MarketMPC(scenario=str(d), N=48, a=-0.001, c=5e-5)
    T = np.full(5, 50.0)
    c.exchange(start, pack_measurements(5, time=start, T_top=T))
    assert c.stats["fallbacks"] == 0 and c.plan.ok and c.plan.relaxed
    th = c.plan.theta
    back = int(np.argmax(th >= 52.0 - 1e-3))
    assert th[1] < 52.0 and 1 < back < 48
    np.testing.assert_allclose(c.plan.u[:back - 1], 6000.0, atol=10.0)  # full power until back
    assert np.all(th[back:] >= 52.0 - 1e-3)
    assert c.diagnostics()["relaxed_plans"] == 1


def test_identification_from_logged_measurements():
    """60 s rows of the neighbourhood interface, aggregated to 900 s steps, give back a and c."""
    from pyctrl.mpc import identify_from_measurements
    rng = np.random.default_rng(4)
    true = AggregatedModel(a=-0.002, c=6e-5)
    steps, n = 60, 3
    on = rng.integers(0, 2, (steps, n)).astype(float)
    u = on.sum(axis=1) * 1200.0
    T_out = rng.uniform(0, 10, steps)
    theta = true.simulate(55.0, T_out, u)
    times, rows = [], []
    for i in range(steps):
        for k in range(15):
            t = 900.0 * i + 60.0 * k
            T = theta[i] + (theta[i + 1] - theta[i]) * k / 15   # anything between the samples
            times.append(t)
            rows.append(pack_measurements(n, time=t, T_out=T_out[i], T_top=[T] * n,
                                          P_hp=1200.0 * on[i] + 500.0 * (1 - on[i]), dhw_cmd=on[i]))
    times.append(900.0 * steps)
    rows.append(pack_measurements(n, time=times[-1], T_out=T_out[-1], T_top=[theta[-1]] * n))
    fit = identify_from_measurements(times, rows)
    assert fit.n == steps
    assert fit.a == pytest.approx(true.a, rel=1e-6) and fit.c == pytest.approx(true.c, rel=1e-6)
