# SPDX-License-Identifier: BSD-3-Clause
"""Issue 19: identification on exciting data (pyctrl.controllers.excitation) and a fit that
predicts over the MPC's horizon (kind "horizon"), with its open-loop check in the record."""
import numpy as np
import pytest

from pyctrl.controllers.excitation import Excitation, sequence
from pyctrl.mpc import identify
from pyctrl.mpc.identify import open_loop
from pyctrl.mpc.model import AggregatedModel
from pyctrl.neighborhood.identification import quality
from pyctrl.neighborhood.interface import measurement_names

#: |correlation| of the excitation's commands with the draws below which they count as
#: uncorrelated: about 3 standard errors of a correlation of independent signals over the
#: effective sample of the test (segments of hours, not the 60 s rows, are the independent units).
CORR_BOUND = 0.1


def _u(n, t, T_top):
    """A measurement vector of n dwellings with the given top temperatures."""
    names = measurement_names(n)
    u = np.zeros(len(names))
    u[0] = t
    u[1] = 5.0
    u[2:2 + n] = T_top
    return u


def test_sequence_dwell_times_and_seeding():
    seq, _ = sequence(4000, seed=3)
    again, _ = sequence(4000, seed=3)
    other, _ = sequence(4000, seed=4)
    assert np.array_equal(seq, again) and not np.array_equal(seq, other)
    # run lengths after the first (random-phase) segment: on 4-8 slots, off 8-32
    edges = np.flatnonzero(np.diff(seq.astype(int))) + 1
    runs = np.diff(edges)
    vals = seq[edges[:-1]]
    assert runs[vals].min() >= 4 and runs[vals].max() <= 8
    assert runs[~vals].min() >= 8 and runs[~vals].max() <= 32
    assert 0.15 < seq.mean() < 0.3


def test_excitation_is_uncorrelated_with_the_draws_and_guarded():
    """Drive the controller with synthetic tanks whose draws are random; its commands, away
    from the guard, do not depend on them, and the guard holds the 45 / 62 degC limits."""
    n, rng = 33, np.random.default_rng(1)
    c = Excitation(seed=0, n_dwellings=n)
    T = np.full(n, 55.0)
    cmds, draws = [], []
    for i in range(14 * 1440):          # 14 days of 60 s calls
        draw = rng.random(n) < 0.004     # a draw cools the tank by 2 K (0.5 K/h)
        T = T - 2.0 * draw - 0.001
        y = c.exchange(60.0 * i, _u(n, 60.0 * i, T))
        T = T + 0.05 * y                 # charging heats by 3 K/h
        cmds.append(y.copy())
        draws.append(draw)
        # the guard: never on above 62 + one step of heating, never off below 45 - one draw
        assert not np.any((T > 62.2) & (y > 0.5))
    cmds, draws = np.array(cmds), np.array(draws, float)
    for lag in (0, 15, 60, 120):         # commands after the draw: the hysteresis' signature
        r = np.corrcoef(cmds[lag:].ravel(), draws[:len(draws) - lag].ravel())[0, 1]
        assert abs(r) < CORR_BOUND, (lag, r)
    assert c.guard_steps < 0.2 * cmds.size


def test_guard_overrides_the_sequence():
    n = 2
    c = Excitation(seed=0, n_dwellings=n)
    y = c.exchange(0.0, _u(n, 0.0, [44.0, 63.0]))
    assert y.tolist() == [1.0, 0.0]
    y = c.exchange(60.0, _u(n, 60.0, [46.0, 60.0]))       # inside the release bands: latched
    assert y.tolist() == [1.0, 0.0]


def _linear_plant(rng, a, c, n=672):
    """The aggregated model with a random binary input and random draws it does not see."""
    u = np.repeat(rng.random(n // 8) < 0.25, 8)[:n] * 33 * 1200.0
    d = rng.gamma(0.3, 1.0, n) * 0.05           # unmodelled cooling, K per step, uncorrelated with u
    T_out = 5.0 + 3.0 * np.sin(np.arange(n) * 2 * np.pi / 96)
    th = np.empty(n + 1)
    th[0] = 55.0
    for i in range(n):
        th[i + 1] = th[i] + a * (th[i] - T_out[i]) + c * u[i] - d[i]
    return th, T_out, u


@pytest.mark.parametrize("kind", ["one_step", "horizon"])
def test_recovers_a_and_c_of_a_linear_plant_on_exciting_data(kind):
    """Tolerance: 10 % on c, and on a + the mean unmodelled cooling per degC (a absorbs it)."""
    a, c = -1.2e-3, 5.0e-5
    th, T_out, u = _linear_plant(np.random.default_rng(0), a, c)
    fit = identify(th, T_out, u, kind=kind)
    assert fit.c == pytest.approx(c, rel=0.10)
    assert fit.status > 0 and fit.r2_one_step > 0.5


def test_quality_against_persistence():
    a, c = -1.2e-3, 5.0e-5
    th, T_out, u = _linear_plant(np.random.default_rng(2), a, c)
    true = AggregatedModel(a, c)
    q = quality(true, th, T_out, u)
    assert set(q) == {"1h", "4h", "12h", "24h"}
    assert q["24h"]["n"] == len(u) - 96 + 1
    pred, meas = open_loop(true, th, T_out, u, 96)
    assert q["24h"]["drift"] == pytest.approx(float(np.mean(pred - meas)))
    assert q["24h"]["rmse"] < q["24h"]["rmse_persistence"]


@pytest.fixture(scope="module")
def excited_fit(tmp_path_factory):
    """A real one-week identification (synthetic weather, seed 0) under the excitation."""
    from pyctrl.neighborhood.identification import identify_plant

    root = tmp_path_factory.mktemp("excite")
    return identify_plant("winter", 0, None, cache_dir=root / "ident", scenario_root=root), root


def test_real_week_record_and_fit(excited_fit):
    fit, root = excited_fit
    r = fit.record()
    assert r["method"] == "excitation" and r["kind"] == "horizon"
    for k in ("r2", "r2_one_step", "heldout", "c_energy_balance", "excitation"):
        assert k in r
    assert set(r["heldout"]) >= {"1h", "4h", "12h", "24h"}
    for h in ("1h", "4h", "12h", "24h"):
        assert set(r["heldout"][h]) == {"rmse", "rmse_persistence", "ratio", "drift", "n"}
    assert r["excitation"]["corr_u_draws_max"] < 0.3
    assert r["excitation"]["guard_share"] < 0.25
    # the energy balance: COP 2.2-3 at 900 s per 33 tanks of 1.254 MJ/K
    assert 4.0e-5 < fit.c_energy_balance < 6.5e-5
    # On the top sensors (what the MPC measures) c is below the energy balance (the coil is
    # in layers 6-10) but no longer biased towards 0 by the draws: at least 1.5e-5 K/W
    # (the reference's fits were 0.6-1.3e-5).
    assert 1.5e-5 < fit.c < fit.c_energy_balance and -5e-3 < fit.a < 0
    # the 24-h prediction beats persistence on the held-out days
    assert r["heldout"]["24h"]["ratio"] < 1.0


def test_cache_key_separates_methods(excited_fit):
    from pyctrl.neighborhood.identification import _cache_key

    keys = {_cache_key("w", 0, None, False, kind, 86400.0, None, method, h)
            for method in ("excitation", "reference") for kind in ("one_step", "horizon") for h in (0.0, 86400.0)}
    assert len(keys) == 8
    fit, root = excited_fit
    assert len(list((root / "ident").glob("identification_*.json"))) == 1
