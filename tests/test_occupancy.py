# SPDX-License-Identifier: BSD-3-Clause
"""The stochastic occupant generator: Markov-chain presence, loads and tap events."""
import numpy as np
import pytest

from pyctrl.neighborhood import occupancy as occ
from pyctrl.neighborhood.periods import weekday_of_day


def test_day_profiles_are_distributions_and_types_differ():
    at_10h = {}
    for t in occ.TYPES:
        for day in (t.weekday, t.weekend):
            pi = occ.day_profile(day)
            assert pi.shape == (144, 3)
            assert np.allclose(pi.sum(axis=1), 1.0)
            assert (pi > 0).all()
            # Asleep at 03:00, mostly awake at 12:00.
            assert pi[18, occ.ASLEEP] > 0.9
            assert pi[72, occ.ASLEEP] < 0.1
        at_10h[t.number] = occ.day_profile(t.weekday)[60, occ.ABSENT]
    # Working couple out on a weekday morning far more than the retired.
    assert at_10h[1] > 0.7 > 0.5 > at_10h[4]


def test_transition_matrices_map_each_profile_onto_the_next():
    pi = occ.year_profile(occ.TYPES[1], n_days=3)
    P = occ.transition_matrices(pi)
    assert np.allclose(P.sum(axis=2), 1.0)
    assert (P >= -1e-15).all()
    x = pi[0]
    for j in range(len(P)):
        x = x @ P[j]
        assert np.allclose(x, pi[j + 1], atol=1e-12)


def test_chain_with_survival_draws_reproduces_the_target_profile():
    n_days = 14
    states = occ.simulate_occupancy(np.random.default_rng(7), [3] * 600, n_days=n_days)
    assert states.shape == (600, n_days * 144)
    pi = occ.year_profile(occ.TYPES[2], n_days)
    for s in range(3):
        got = (states == s).mean(axis=0)
        # Hourly means over 600 people: the binomial spread is below 0.02 (3 sigma ~0.06).
        hourly_got = got.reshape(-1, 6).mean(axis=1)
        hourly_want = pi[:, s].reshape(-1, 6).mean(axis=1)
        assert np.max(np.abs(hourly_got - hourly_want)) < 0.06
    # States last: a person changes state only a few times per hour at most, on average far less.
    changes = (np.diff(states, axis=1) != 0).sum(axis=1) / n_days
    assert 2 < changes.mean() < 30


def test_same_seed_same_occupants_and_different_seed_differs():
    ghi = np.zeros(365 * 144)
    a = occ.Occupants(11, 6, ghi)
    b = occ.Occupants(11, 6, ghi)
    c = occ.Occupants(12, 6, ghi)
    ra, rb, rc = (o.render(86400 * 40, 86400 * 41) for o in (a, b, c))
    for key in ("P_load", "dhw", "T_set", "Q_int"):
        assert np.array_equal(ra[key], rb[key])
    assert not np.array_equal(ra["P_load"], rc["P_load"])


@pytest.fixture(scope="module")
def year():
    # A real-looking daylight cycle for the lighting: sun up 07:00-19:00.
    hour = (np.arange(365 * 144) % 144) / 6.0
    ghi = np.where((hour > 7) & (hour < 19), 300.0, 0.0)
    return occ.Occupants(2024, 33, ghi)


def test_yearly_household_electricity_in_reference_range(year):
    kwh = year.annual_household_kwh()
    assert 2500 <= kwh.mean() <= 4500
    # Singles use less and large families more; none is implausible.
    assert kwh.min() > 1500 and kwh.max() < 6500
    # Bigger households use more on average.
    p = year.households.persons
    assert kwh[p >= 3].mean() > kwh[p == 1].mean()


def test_yearly_dhw_near_45_litres_per_person_per_day_at_60C(year):
    per_person_day = occ.litres_at_60(year.annual_dhw_litres()) / year.households.persons / 365
    assert 40 <= per_person_day.mean() <= 50
    assert per_person_day.min() > 25


def test_render_is_consistent_with_presence_and_yearly_totals(year):
    r = year.render(0, 7 * 86400)
    # Taps only run while somebody is active at home (a shower may outlast its slot by minutes).
    drawing = r["dhw"] > 0
    nobody = r["n_active"] == 0
    slot_start = nobody & np.roll(nobody, 10, axis=1) & np.roll(nobody, -10, axis=1)
    assert not (drawing & slot_start).any()
    assert set(np.unique(r["T_set"])) <= {16.0, 20.0}
    assert np.array_equal(r["T_set"] == 20.0, r["n_active"] > 0)
    # Flow rates are sums of the four tap kinds.
    assert r["dhw"].max() <= 14 + 8 + 6 + 6 + 1
    # Internal gains exceed 80 % of the electricity by the occupants' heat.
    assert (r["Q_int"] >= 0.8 * r["P_load"] - 1e-9).all()
    # The week's electricity is a plausible share of the year's.
    week = r["P_load"].sum(axis=1) / 60 / 1000
    assert 0.5 < (week.sum() * 52 / year.annual_household_kwh().sum()) < 1.6


def test_weekends_follow_the_2011_calendar():
    # 1 January 2011 was a Saturday, 18 March 2011 a Friday.
    assert weekday_of_day(0) == 5
    assert weekday_of_day(76) == 4
