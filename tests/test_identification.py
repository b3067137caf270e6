# SPDX-License-Identifier: BSD-3-Clause
"""Identification of the MPC's aggregated model: Levenberg-Marquardt recovers known a, c (and
the draw variant's e) from a simulated tank with noise; on a short reference run of the real
plant the fit explains the data (R^2 floors below) and its one-step residual is unbiased;
an MPC plan made with the fitted model predicts the next plan's theta_0 without bias."""
import numpy as np
import pytest

from pyctrl.mpc import AggregatedModel, identify
from pyctrl.neighborhood.identification import PlantFit, fit_result, training_window

#: R^2 of the one-step increments on the real plant that a fit must exceed.  Draws, which the
#: paper's model does not see, are most of the variance of theta's increments: on the 6-day
#: training weeks the paper's model explains 4-5 % of it and the draw variant 51-53 %, the
#: power map 90-91 % of the per-period DHW power.  The floors leave room for a 1.5-day window.
R2_FLOOR_PAPER = 0.01
R2_FLOOR_DRAWS = 0.30
R2_FLOOR_POWER = 0.70


def simulated_tank(rng, n=672, e=0.0, noise=0.01):
    """A week of 900 s steps of the aggregated model itself: on/off heat pumps, a daily outdoor
    swing, morning and evening draws."""
    true = AggregatedModel(a=-7e-4, c=9e-6, e=e)
    u = 1100.0 * rng.integers(0, 10, n)
    hours = (np.arange(n) * 0.25) % 24
    T_out = 6 + 4 * np.sin(2 * np.pi * (hours - 9) / 24)
    d = 3e4 * (np.exp(-((hours - 7.5) / 1.0) ** 2) + np.exp(-((hours - 20) / 1.5) ** 2)) \
        * rng.uniform(0.5, 1.5, n)
    # Keep theta in a tank's range: the draws (or, without them, a constant loss) balance u.
    drive = u - (4000.0 if e == 0.0 else 0.0)
    theta = true.simulate(55.0, T_out, drive, d if e else None)
    return true, theta + rng.normal(0.0, noise, n + 1), T_out, drive, d


@pytest.mark.parametrize("kind", ["one_step", "simulation"])
def test_recovers_known_a_and_c_from_a_noisy_simulated_tank(kind):
    rng = np.random.default_rng(11)
    true, theta, T_out, u, _ = simulated_tank(rng)
    fit = identify(theta, T_out, u, kind=kind)
    assert fit.status > 0
    # Within 4 standard errors, and the standard errors small against the values.
    assert abs(fit.a - true.a) < 4 * fit.stderr_a and fit.stderr_a < 0.3 * abs(true.a)
    assert abs(fit.c - true.c) < 4 * fit.stderr_c and fit.stderr_c < 0.05 * true.c
    assert abs(fit.resid_mean) < 0.003


def test_recovers_the_draw_coefficient():
    rng = np.random.default_rng(12)
    true, theta, T_out, u, d = simulated_tank(rng, e=-6e-6)
    fit = identify(theta, T_out, u, kind="one_step", d=d)
    assert abs(fit.e - true.e) < 4 * fit.stderr_e and fit.stderr_e < 0.1 * abs(true.e)
    assert abs(fit.c - true.c) < 4 * fit.stderr_c
    # Without the draws the fit is worse: the variant's second disturbance is what explains them.
    paper = identify(theta, T_out, u, kind="one_step")
    assert fit.r2 > paper.r2 + 0.1


def test_identify_refuses_nan_and_wrong_draw_length():
    with pytest.raises(ValueError, match="NaN"):
        identify(np.r_[np.zeros(5), np.nan], np.zeros(5), np.zeros(5))
    with pytest.raises(ValueError, match="d needs 5"):
        identify(np.zeros(6), np.zeros(5), np.zeros(5), d=np.zeros(4))


def test_training_window_is_the_week_before():
    assert training_window("winter") == "2011-03-11:2011-03-18"
    assert training_window("summer", days=3) == "2011-07-19:2011-07-22"
    from pyctrl.errors import SettingsError
    with pytest.raises(SettingsError, match="does not fit in the year"):
        training_window("2011-01-03:2011-01-05")


@pytest.fixture(scope="module")
def plant_run(tmp_path_factory):
    """1.5 days of the real plant (synthetic weather, seed 0) under the native reference."""
    import pyctrl
    from pyctrl.neighborhood.run import ensure_scenario
    from pyctrl.neighborhood.scenario import read_scenario

    root = tmp_path_factory.mktemp("ident")
    scen = ensure_scenario("2011-03-16:2011-03-18", 0, root)
    meta = read_scenario(scen).meta
    result = pyctrl.simulate("neighborhood", "native:dhw_reference", None, period=60.0,
                             start_time=meta["start"], stop_time=meta["stop"],
                             params={"scenario": str(scen)})
    return result, scen, int(meta["n_dwellings"])


@pytest.mark.parametrize("draws, floor", [(False, R2_FLOOR_PAPER), (True, R2_FLOOR_DRAWS)])
def test_fit_on_a_short_run_of_the_real_plant(plant_run, draws, floor):
    result, scen, n = plant_run
    fit = fit_result(result, scen, n, draws=draws, burn_in_s=0.5 * 86400, training="test")
    assert isinstance(fit, PlantFit) and fit.n == 144   # 1.5 days of 900 s steps
    assert fit.r2 > floor, fit.record()
    assert fit.c > 0 and (fit.e < 0 if draws else fit.e == 0.0)
    assert abs(fit.resid_mean) < 0.03
    assert fit.p_r2 > R2_FLOOR_POWER and 500.0 < fit.p_mean < 2000.0
    s = fit.settings()
    assert set(s) == ({"a", "c", "p_dhw", "draws", "e"} if draws else {"a", "c", "p_dhw"})


def test_a_plan_with_the_fitted_model_predicts_the_next_theta0(plant_run):
    """The per-plan bias check: a MarketMPC with the fitted model, fed the measurements of the
    real plant run, records theta_0 of each plan minus the theta_1 its previous plan predicted.
    The plant ran under the reference, not these plans, so the check uses the bias with the
    power the plant actually drew (bias_model): the model's own error, which must be small."""
    from pyctrl.controllers.market_mpc import MarketMPC
    from pyctrl.neighborhood.interface import measurement_names

    result, scen, n = plant_run
    fit = fit_result(result, scen, n, burn_in_s=0.5 * 86400, training="test")
    c = MarketMPC(scenario=str(scen), N=48, **fit.settings())
    cols = [result.names.index(name) for name in measurement_names(n)]
    for row in result.data[720:]:
        c.exchange(float(row[0]), row[cols])
    d = c.diagnostics()
    assert d["bias_n"] >= 90 and d["fallbacks"] == 0
    assert abs(d["bias_model_mean_k"]) < 0.03, d
    assert d["bias_model_std_k"] < 0.3
    assert d["power_source"] == "p_dhw" and d["model"]["source"] == "given"
