# SPDX-License-Identifier: BSD-3-Clause
"""The market of pyctrl.market: bidding-curve orientation, clearing with ties,
inflexible devices and none, the five messages, and properties (hypothesis)
that must hold for any tank temperatures and target."""
import math

import pytest
from hypothesis import given, settings, strategies as st

from pyctrl.market import BusinessAgent, DeviceAgent, breakpoint, run_round

T_m, T_M, P = 52.0, 60.0, 1200.0

# Temperatures from a small grid produce many ties; the floats add arbitrary values.
temps = st.one_of(st.sampled_from([45.0, 51.9, 52.0, 54.0, 56.0, 58.0, 60.0, 60.1, 65.0]),
                  st.floats(40.0, 70.0, allow_nan=False))


def agents(n):
    return [DeviceAgent(k, T_m, T_M, P) for k in range(n)]


def test_orientation_cold_tank_wants_power_full_tank_refuses():
    # Just inside the band at the cold side: P_nom up to priority ~99; the
    # printed equation (1) would give P_nom only below priority ~1.
    cold = DeviceAgent(0, T_m, T_M, P).bid(T_m + 0.08)
    assert cold.power(90.0) == P and cold.power(99.5) == 0.0
    warm = DeviceAgent(1, T_m, T_M, P).bid(T_M - 0.08)
    assert warm.power(0.5) == P and warm.power(10.0) == 0.0
    assert breakpoint(56.0, T_m, T_M) == 50.0
    assert DeviceAgent(2, T_m, T_M, P).bid(T_m - 1).power(100.0) == P   # must run
    assert DeviceAgent(3, T_m, T_M, P).bid(T_M + 1).power(0.0) == 0.0   # refuses


def test_colder_tank_is_switched_on_first():
    r = run_round(agents(3), [58.0, 53.0, 55.0], P, 0.0, 900.0)
    assert [c.command for c in r.consumption] == [0.0, 1.0, 0.0]


def test_ties_are_split_by_agent_id():
    # Five tanks at exactly the same temperature: one breakpoint, a jump of 5 P_nom.
    r = run_round(agents(5), [56.0] * 5, 2.4 * P, 0.0, 900.0)
    assert r.equilibrium.cleared == 2 * P
    assert r.broadcast.priority == 50.0 and r.broadcast.tie_cutoff == 2
    assert [c.command for c in r.consumption] == [1.0, 1.0, 0.0, 0.0, 0.0]


@pytest.mark.parametrize("T, expected", [(50.0, 4 * P), (61.0, 0.0)])
@pytest.mark.parametrize("target", [0.0, 2 * P, 10 * P])
def test_all_inflexible(T, expected, target):
    r = run_round(agents(4), [T] * 4, target, 0.0, 900.0)
    assert r.equilibrium.P_m == r.equilibrium.P_M == expected
    assert r.equilibrium.cleared == expected
    assert sum(s.power for s in r.setpoints) == expected


def test_no_devices():
    r = run_round([], [], 5000.0, 0.0, 900.0)
    eq = r.equilibrium
    assert (eq.P_m, eq.P_M, eq.cleared) == (0.0, 0.0, 0.0)
    assert r.bids == () and r.setpoints == () and r.consumption == ()


def test_nan_temperature_bids_nothing():
    r = run_round(agents(3), [float("nan"), 50.0, 55.0], 3 * P, 0.0, 900.0)
    assert [c.command for c in r.consumption] == [0.0, 1.0, 1.0]


def test_five_messages_are_consistent():
    ags = agents(6)
    r = run_round(ags, [50.0, 53.0, 55.0, 57.0, 59.0, 62.0], 3 * P, 600.0, 900.0)
    assert len(r.bids) == len(r.setpoints) == len(r.consumption) == 6
    assert [b.agent for b in r.bids] == list(range(6))
    assert (r.broadcast.priority, r.broadcast.tie_cutoff) == (r.equilibrium.priority,
                                                              r.equilibrium.tie_cutoff)
    for b, s, c, a in zip(r.bids, r.setpoints, r.consumption, ags):
        assert s.power == b.power(r.broadcast.priority, r.broadcast.tie_cutoff)
        assert c.command == (1.0 if s.power else 0.0) == a.command
        assert (c.start, c.duration) == (600.0, 900.0)


def test_device_reacts_only_outside_the_band():
    a = DeviceAgent(0, T_m, T_M, P)
    a.command = 0.0
    assert a.react(55.0) == 0.0 and a.react(51.99) == 1.0 and a.react(55.0) == 1.0
    assert a.react(60.0) == 0.0 and a.react(float("nan")) == 0.0


@settings(max_examples=300, deadline=None)
@given(T=st.lists(temps, min_size=0, max_size=40), frac=st.floats(0.0, 1.0))
def test_cleared_power_within_one_p_nom_of_a_reachable_target(T, frac):
    bids = [a.bid(x) for a, x in zip(agents(len(T)), T)]
    P_m, P_M = BusinessAgent.bounds(bids)
    target = P_m + frac * (P_M - P_m)
    eq = BusinessAgent().clear(bids, target)
    assert abs(eq.cleared - target) <= P
    assert P_m <= eq.cleared <= P_M
    # What the devices do at the broadcast priority is what was cleared.
    assert sum(b.power(eq.priority, eq.tie_cutoff) for b in bids) == eq.cleared
    assert 0.0 <= eq.priority <= 100.0


@settings(max_examples=300, deadline=None)
@given(T=st.lists(temps, min_size=1, max_size=40),
       target=st.one_of(st.floats(-1e5, 1e5, allow_nan=False), st.just(math.inf)))
def test_comfort_band_is_respected_for_any_target(T, target):
    r = run_round(agents(len(T)), T, target, 0.0, 900.0)
    for x, c in zip(T, r.consumption):
        if x < T_m:
            assert c.command == 1.0, f"tank at {x} degC below the band did not run"
        if x > T_M:
            assert c.command == 0.0, f"tank at {x} degC above the band ran"
    # Outside [P_m, P_M] the market clears at the nearer bound.
    eq = r.equilibrium
    if math.isfinite(target) and target <= eq.P_m:
        assert eq.cleared == eq.P_m
    if target >= eq.P_M:
        assert eq.cleared == eq.P_M


def test_bids_at_the_expected_power_clear_to_what_the_devices_draw():
    """A device agent that knows what its heat pump will draw (p) bids that instead of P_nom;
    the cleared power is the sum over the devices switched on, nearest the target."""
    ags = agents(4)
    T_s = [53.0, 54.0, 55.0, 56.0]
    p = [1500.0, 900.0, 1100.0, 700.0]
    bids = tuple(a.bid(T, x) for a, T, x in zip(ags, T_s, p))
    assert [b.p_nom for b in bids] == p
    eq = BusinessAgent().clear(bids, 2500.0)
    # colder first: 1500, then 1500 + 900 = 2400 is nearest 2500 (next would be 3500)
    assert eq.cleared == 2400.0 and eq.P_M == sum(p)
    assert [b.power(eq.priority, eq.tie_cutoff) for b in bids] == [1500.0, 900.0, 0.0, 0.0]
    assert ags[0].bid(53.0).p_nom == P       # without p: the fixed P_nom of the paper
