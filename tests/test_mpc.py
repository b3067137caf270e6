# SPDX-License-Identifier: BSD-3-Clause
"""The central MPC: the OSQP solution of (9) against an independent solve,
KKT residuals, in-place updates and warm start, identification of a and c,
the predictions, and the fallback when OSQP finds no plan."""
import logging
from pathlib import Path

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
    """A plan needs a finite theta_0; without one the period runs on the reference rule."""
    d, start, *_ = scenario(tmp_path, n=5)
    c = MarketMPC(scenario=str(d), N=48, a=-0.001, c=2e-5)
    ref = Reference(n_dwellings=5)
    T = 56.0 + np.array([0.0, 0.5, 1.0, 13.5, np.nan])
    with caplog.at_level(logging.WARNING, logger="pyctrl.mpc"):
        for k in range(3):
            u = pack_measurements(5, time=start + 60 * k, T_top=T - 0.7 * k)
            assert list(c.exchange(start + 60 * k, u)) == list(ref.exchange(start + 60 * k, u))
    assert c.stats["fallbacks"] == 1 and c.fallback
    assert any("no plan" in m and "non-finite" in m for m in caplog.messages), caplog.messages


def test_osqp_stopping_short_is_solved_exactly():
    """OSQP stopped at its iteration limit (here max_iter 25): the condensed problem solved by
    SLSQP gives the plan, and it is the optimum of (9) (against OSQP run to tight tolerances)."""
    N = 16
    rng = np.random.default_rng(7)
    T_out, P_occ, P_pv = paper_problem(N, rng)
    short = CentralQP(N, MODEL, 52.0, 60.0, 3000.0, 39600.0, {"max_iter": 25})
    r = short.solve(55.0, T_out, P_occ, P_pv, 2400.0, 30000.0)
    assert r.ok and "SLSQP" in r.status and short.stats["exact"] == 1
    tight = CentralQP(N, MODEL, 52.0, 60.0, 3000.0, 39600.0, TIGHT).solve(55.0, T_out, P_occ, P_pv,
                                                                          2400.0, 30000.0)
    np.testing.assert_allclose(r.u, tight.u, atol=5.0)
    assert r.objective == pytest.approx(tight.objective, rel=1e-6, abs=1e3)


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
    assert c.plan.u[0] == pytest.approx(6000.0, abs=10.0) and np.all(np.diff(th[:back + 1]) > 0)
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


FIXTURES = sorted((Path(__file__).parent / "fixtures" / "mpc_qps").glob("*.npz"))


@pytest.mark.parametrize("path", FIXTURES, ids=[p.stem for p in FIXTURES])
def test_hardest_recorded_qps_solve_without_fallback(path):
    """The QPs with the most OSQP iterations in real runs of the case study (MarketMPC's
    keep_hardest, bench: see tests/fixtures/mpc_qps/README), warm-started as they were:
    DEFAULT_SETTINGS solve each, and the solution meets the KKT conditions."""
    import osqp
    from pyctrl.mpc.qp import DEFAULT_SETTINGS, load_qp

    qp = load_qp(path)
    s = osqp.OSQP()
    s.setup(qp["P"], qp["q"], qp["A"], qp["l"], qp["u"], **DEFAULT_SETTINGS)
    if qp["x0"] is not None:
        s.warm_start(x=qp["x0"], y=qp["y0"])
    r = s.solve(raise_error=False)
    assert r.info.status_val == osqp.SolverStatus.OSQP_SOLVED, (path.name, r.info.status)
    x, y = r.x, r.y
    Ax = qp["A"] @ x
    # OSQP's own termination test, at twice its tolerances (eps_abs + eps_rel * scale).
    ea, er = 2 * DEFAULT_SETTINGS["eps_abs"], 2 * DEFAULT_SETTINGS["eps_rel"]
    Px, Aty = qp["P"] @ x, qp["A"].T @ y
    dual = max(np.max(np.abs(Px)), np.max(np.abs(Aty)), np.max(np.abs(qp["q"])))
    assert np.max(np.abs(Px + qp["q"] + Aty)) < ea + er * dual                     # stationarity
    tol = ea + er * np.max(np.abs(Ax))
    assert np.all(Ax >= qp["l"] - tol) and np.all(Ax <= qp["u"] + tol)             # feasibility


def test_hardest_qps_are_kept_and_written(tmp_path):
    """keep_hardest keeps the K solves with the most iterations, most first, and save_hardest
    writes files that load_qp reads back into the same problem."""
    from pyctrl.mpc.qp import load_qp, save_hardest

    rng = np.random.default_rng(5)
    qp = CentralQP(24, MODEL, 52.0, 60.0, 3e5, 39600.0, keep_hardest=2)
    for theta0 in (53.0, 57.0, 59.5, 52.1):
        T_out, P_occ, P_pv = paper_problem(24, rng)
        qp.solve(theta0, T_out, P_occ, P_pv, 0.0, 30000.0)
    its = sorted(qp.stats["iterations"], reverse=True)
    assert [h[0] for h in qp.hardest] == its[:2]
    paths = save_hardest(qp, tmp_path, "x")
    back = load_qp(paths[0])
    np.testing.assert_array_equal(back["A"].toarray(), qp.A.toarray())
    assert back["iterations"] == its[0] and len(back["q"]) == 48


def test_clearing_prices_each_heat_pump_at_its_expected_power(tmp_path):
    """With p_dhw, each device agent bids b0 + b1 T_out + b2 T_bottom + b3 T_top; the cleared
    power is the sum of those of the devices switched on, and the bound (7) their sum."""
    d, start, *_ = scenario(tmp_path, n=6)
    coef = [100.0, -20.0, 10.0, 8.0]
    c = MarketMPC(scenario=str(d), N=48, log_market=True, a=-7e-4, c=2e-5, p_dhw=coef)
    T = np.array([51.0, 53.0, 55.0, 57.0, 59.0, 61.0])
    Tb = T - 15.0
    c.exchange(start, pack_measurements(6, time=start, T_out=5.0, T_top=T, T_bottom=Tb))
    r = c.rounds[-1]
    p = 100.0 - 20.0 * 5.0 + 10.0 * Tb + 8.0 * T
    np.testing.assert_allclose([b.p_nom for b in r.bids], p)
    on = [k for k, x in enumerate(r.consumption) if x.command == 1.0]
    assert r.equilibrium.cleared == pytest.approx(sum(p[k] for k in on))
    assert r.equilibrium.P_m == pytest.approx(p[0])       # the one tank below T_min
    assert c.diagnostics()["power_source"] == "p_dhw"


def test_cleared_against_delivered_is_accounted_per_period(tmp_path):
    """The plant's draw of the running heat pumps (P_hp while dhw_cmd is 1), sampled over a
    period, is set against the power cleared for it; and theta_0 of the next plan against the
    predicted theta_1 gives the bias."""
    d, start, *_ = scenario(tmp_path, n=4)
    c = MarketMPC(scenario=str(d), N=48, a=-7e-4, c=2e-5, p_dhw=[1000.0, 0.0, 0.0, 0.0])
    T = np.array([51.0, 53.0, 53.5, 54.0])
    y = c.exchange(start, pack_measurements(4, time=start, T_top=T, T_bottom=T - 10))
    cleared = 1000.0 * float(np.sum(y))
    theta1 = c.plan.theta[1]
    for k in range(1, 16):
        t = start + 60.0 * k
        # the running heat pumps draw 10 % more than assumed
        u = pack_measurements(4, time=t, T_top=T, T_bottom=T - 10, P_hp=1100.0 * np.asarray(y),
                              dhw_cmd=np.asarray(y))
        y = c.exchange(t, u)
    diag = c.diagnostics()
    assert diag["cleared_kwh"] == pytest.approx(cleared * 0.25 / 1000.0)
    assert diag["delivered_over_cleared"] == pytest.approx(1.1)
    assert diag["bias_n"] == 1 and diag["bias_mean_k"] == pytest.approx(np.mean(T) - theta1)
    assert diag["p_assumed_w"] == 1000.0 and diag["p_measured_w"] == pytest.approx(1100.0)


def test_defaults_are_a_stated_fallback(tmp_path, caplog):
    d, *_ = scenario(tmp_path, n=3)
    with caplog.at_level(logging.WARNING, logger="pyctrl.mpc"):
        c = MarketMPC(scenario=str(d), N=8)
    assert c.model_source == "default" and c.diagnostics()["model"]["source"] == "default"
    assert any("computed defaults" in m for m in caplog.messages)
    assert any("bids p_nom" in m for m in caplog.messages)
    from pyctrl.errors import SettingsError
    with pytest.raises(SettingsError, match="go together"):
        MarketMPC(scenario=str(d), N=8, a=-1e-3)
    with pytest.raises(SettingsError, match="needs 'e'"):
        MarketMPC(scenario=str(d), N=8, a=-1e-3, c=1e-5, draws=True)
    with pytest.raises(SettingsError, match="p_dhw"):
        MarketMPC(scenario=str(d), N=8, a=-1e-3, c=1e-5, p_dhw=[1.0, 2.0])


def test_draw_variant_moves_the_plan(tmp_path):
    """draws=True puts e d_i on the model rows: a predicted draw makes the plan charge more
    than the paper's model with the same a and c."""
    n, days = 4, 2
    start = 76 * 86400.0
    rows = days * 1440
    dhw = np.zeros((rows, n))
    dhw[60:120, :] = 8.0            # l/min at 45 degC, an hour of draws from 01:00
    d = write_scenario(tmp_path / "s", start, np.full(rows, 5.0), np.full((rows, n), 300.0),
                       np.zeros((rows, n)), dhw=dhw)
    base = dict(scenario=str(d), N=16, a=-7e-4, c=2e-5, p_dhw=[1200.0, 0, 0, 0])
    u = pack_measurements(n, time=start, T_top=np.full(n, 53.0), T_bottom=np.full(n, 45.0))
    paper = MarketMPC(**base)
    paper.exchange(start, u)
    variant = MarketMPC(**base, draws=True, e=-6e-6)
    variant.exchange(start, u)
    assert variant.predictions.draws(start, 16)[4:8].max() > 0
    assert variant.plan.u.sum() > paper.plan.u.sum() + 1000.0
    assert variant.diagnostics()["model"]["draws"] is True


def test_runs_that_never_reach_the_upper_bound_hash_alike(tmp_path):
    """Two upper bounds, the same measurements: while no plan reaches T_max the commands and
    so their hash are the same (upper_bound_plans 0 for both); a T_max that binds is counted,
    and a W that changes the plans changes the hash."""
    d, start, *_ = scenario(tmp_path, n=5, days=1)
    runs = {}
    for T_max, W in ((60.0, 1e6), (68.0, 1e6), (53.0, 1e6), (60.0, 0.0)):
        c = MarketMPC(scenario=str(d), N=16, T_max=T_max, W=W, a=-7e-4, c=2e-5,
                      p_dhw=[1200.0, 0, 0, 0])
        T = np.array([52.5, 53.0, 53.2, 53.4, 53.5])
        for k in range(120):
            t = start + 60.0 * k
            y = c.exchange(t, pack_measurements(5, time=t, T_top=T, T_bottom=T - 10))
            T = T - 0.01 + 0.04 * np.asarray(y)
        runs[T_max, W] = c.diagnostics()
    assert runs[60.0, 1e6]["upper_bound_plans"] == runs[68.0, 1e6]["upper_bound_plans"] == 0
    assert runs[60.0, 1e6]["commands_sha256"] == runs[68.0, 1e6]["commands_sha256"]
    assert runs[53.0, 1e6]["upper_bound_plans"] > 0          # a bound that binds is reported
    assert runs[60.0, 0.0]["commands_sha256"] != runs[60.0, 1e6]["commands_sha256"]
