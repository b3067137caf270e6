# SPDX-License-Identifier: BSD-3-Clause
"""pyctrl.controllers.Hysteresis: the switching rule, element-wise state, settings errors."""
import math

import numpy as np
import pytest
from hypothesis import given, settings, strategies as st

from pyctrl import Controller
from pyctrl.controllers import Hysteresis
from pyctrl.controllers.hysteresis import _LOOP_MAX as LOOP_MAX
from pyctrl.errors import SettingsError


def reference(low, high, initial, rows):
    """The rule of the common brief, written out as plainly as possible, one element at a time."""
    n = len(rows[0])
    on = [initial] * n
    out = []
    for u in rows:
        for i in range(n):
            if u[i] < low:
                on[i] = True
            elif u[i] > high:
                on[i] = False
        out.append([1.0 if s else 0.0 for s in on])
    return out


def run(h, rows):
    return [list(h.exchange(float(k), np.asarray(u, dtype=np.float64))) for k, u in enumerate(rows)]


def test_is_a_controller_with_brief_defaults():
    h = Hysteresis()
    assert isinstance(h, Controller)
    assert (h.low, h.high, h.initial) == (20.0, 21.0, False)
    assert h.on is None


def test_switching_exactly_at_the_rule():
    h = Hysteresis()
    seq = [20.5, 20.0, 19.999999, 20.0, 20.999, 21.0, 21.000001, 21.0, 20.0, 19.0, 25.0]
    #      keep  keep  on         keep  keep    keep  off       keep  keep  on    off
    want = [0.0, 0.0, 1.0, 1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0]
    got = [h.exchange(t, np.array([x]))[0] for t, x in enumerate(seq)]
    assert got == want


def test_boundaries_do_not_switch():
    # u == low does not switch on, u == high does not switch off: strict < and >.
    off = Hysteresis(low=20.0, high=21.0, initial=False)
    on = Hysteresis(low=20.0, high=21.0, initial=True)
    assert off.exchange(0.0, np.array([20.0]))[0] == 0.0
    assert on.exchange(0.0, np.array([21.0]))[0] == 1.0


def test_initial_state_holds_inside_the_band():
    assert Hysteresis(initial=True).exchange(0.0, np.array([20.5]))[0] == 1.0
    assert Hysteresis(initial=False).exchange(0.0, np.array([20.5]))[0] == 0.0


def test_nan_keeps_the_state():
    h = Hysteresis()
    assert h.exchange(0, np.array([19.0]))[0] == 1.0
    assert h.exchange(1, np.array([math.nan]))[0] == 1.0
    assert h.exchange(2, np.array([22.0]))[0] == 0.0
    assert h.exchange(3, np.array([math.nan]))[0] == 0.0


def test_output_is_a_fresh_sequence_of_nu_floats():
    for n in (1, 3):
        h = Hysteresis()
        u = np.full(n, 19.0)
        u.flags.writeable = False  # libpyctrl passes a read-only view
        y = h.exchange(0.0, u)
        # a list of floats up to _LOOP_MAX inputs (libpyctrl's cheapest return), a float64 array above
        assert len(y) == n and all(type(v) in (float, np.float64) for v in y)
        y[:] = [0.0] * n  # the caller owns it: scribbling on it must not change the state
        assert list(h.exchange(1.0, np.full(n, 20.5))) == [1.0] * n


def test_elementwise_independent_states():
    h = Hysteresis(initial=False)
    rows = [[19.0, 20.5, 22.0], [20.5, 19.0, 20.5], [22.0, 20.5, 19.0], [20.5, 22.0, 20.5]]
    assert run(h, rows) == [[1, 0, 0], [1, 1, 0], [0, 1, 1], [0, 0, 1]]
    assert list(h.on) == [False, False, True]


def test_accepts_lists_too():
    h = Hysteresis()
    assert list(h.exchange(0.0, [19.0])) == [1.0]
    assert list(h.exchange(1.0, [22.0])) == [0.0]  # not only at the first call
    h2 = Hysteresis()
    assert list(h2.exchange(0.0, [19.0, 22.0])) == [1.0, 0.0]
    assert list(h2.exchange(1.0, (22.0, 19.0))) == [0.0, 1.0]


def test_inputs_must_stay_flat():
    h = Hysteresis()
    h.exchange(0.0, np.zeros(2))
    with pytest.raises(ValueError, match="flat sequence, got shape"):
        h.exchange(1.0, [[1.0, 2.0]])


@pytest.mark.parametrize("n", [LOOP_MAX, LOOP_MAX + 1, 3 * LOOP_MAX])
def test_loop_and_vector_paths_follow_the_same_rule(n):
    rng = np.random.default_rng(n)
    rows = rng.choice([18.0, 19.5, 20.0, 20.5, 21.0, 21.5, math.nan], size=(30, n)).tolist()
    h = Hysteresis(initial=True)
    assert run(h, rows) == reference(20.0, 21.0, True, rows)
    assert h.on.dtype == bool and h.on.shape == (n,)


def test_input_count_must_not_change():
    h = Hysteresis()
    h.exchange(0.0, np.zeros(2))
    with pytest.raises(ValueError, match="got 3 inputs, but the first exchange had 2"):
        h.exchange(1.0, np.zeros(3))
    h1 = Hysteresis()
    h1.exchange(0.0, np.zeros(1))
    with pytest.raises(ValueError, match="got 2 inputs, but the first exchange had 1"):
        h1.exchange(1.0, np.zeros(2))


temps = st.one_of(st.floats(18.0, 23.0), st.sampled_from([20.0, 21.0, 19.5, 21.5, math.nan]))


@settings(max_examples=200, deadline=None)
@given(n=st.integers(1, 4), initial=st.booleans(), data=st.data())
def test_matches_reference_rule(n, initial, data):
    rows = data.draw(st.lists(st.lists(temps, min_size=n, max_size=n), min_size=1, max_size=40))
    assert run(Hysteresis(initial=initial), rows) == reference(20.0, 21.0, initial, rows)


@settings(max_examples=100, deadline=None)
@given(rows=st.lists(st.lists(temps, min_size=3, max_size=3), min_size=1, max_size=30))
def test_vector_equals_one_scalar_controller_per_element(rows):
    vec = run(Hysteresis(), rows)
    for i in range(3):
        scalar = run(Hysteresis(), [[r[i]] for r in rows])
        assert [v[i] for v in vec] == [s[0] for s in scalar]


def test_custom_band():
    h = Hysteresis(low=-1, high=1)  # ints are numbers too
    assert (h.low, h.high) == (-1.0, 1.0)
    assert [h.exchange(0, np.array([x]))[0] for x in (0.0, -1.5, 0.5, 1.5)] == [0.0, 1.0, 1.0, 0.0]


@pytest.mark.parametrize("low, high", [(21.0, 20.0), (20.0, 20.0)])
def test_low_not_below_high_is_a_settings_error_naming_both(low, high):
    with pytest.raises(SettingsError) as info:
        Hysteresis(low=low, high=high)
    assert f"low={low!r}" in str(info.value) and f"high={high!r}" in str(info.value)
    assert isinstance(info.value, ValueError)


@pytest.mark.parametrize("kwargs, words", [
    ({"low": "20"}, "'low' must be a number"),
    ({"high": None}, "'high' must be a number"),
    ({"low": True}, "'low' must be a number"),
    ({"low": math.nan}, "'low' must be finite"),
    ({"high": math.inf}, "'high' must be finite"),
    ({"initial": 1}, "'initial' must be true or false"),
    ({"initial": "yes"}, "'initial' must be true or false"),
    ({"lo": 19.0}, "unknown setting(s) 'lo'; known: low, high, initial"),
])
def test_bad_settings_are_settings_errors(kwargs, words):
    with pytest.raises(SettingsError) as info:
        Hysteresis(**kwargs)
    assert words in str(info.value)


def test_registered_name_resolves_to_this_class():
    from pyctrl import targets

    loaded = targets.load("hysteresis", {"low": 19.0, "high": 22.0}, 1, 1)
    assert isinstance(loaded.instance, Hysteresis)
    assert (loaded.instance.low, loaded.instance.high) == (19.0, 22.0)
    assert list(loaded.exchange(0.0, np.array([18.0]))) == [1.0]
    with pytest.raises(SettingsError, match="low=22.0 and high=19.0"):
        targets.load("hysteresis", {"low": 22.0, "high": 19.0}, 1, 1)


def test_registered_under_its_short_name():
    from importlib import metadata

    from pyctrl import targets

    assert targets.registered()["hysteresis"] == "pyctrl.controllers:Hysteresis"
    assert targets.resolve("hysteresis") is Hysteresis
    # If an installed distribution also declares it as an entry point, that must be this class too.
    eps = metadata.entry_points()
    # entry_points(group=...) and .select() are Python 3.10's; 3.9 gives a dict of groups.
    group = eps.select(group=targets.ENTRY_POINT_GROUP) if hasattr(eps, "select") else \
        eps.get(targets.ENTRY_POINT_GROUP, [])
    for ep in group:
        if ep.name == "hysteresis":
            assert ep.load() is Hysteresis


@pytest.mark.parametrize("inputs", [[19.0], [19.0, 22.0]])
def test_subclass_exchange_called_once_per_call(inputs):
    """A subclass that overrides exchange (to count) sees each sample once, the first one too (issue 13)."""
    from pyctrl_fixtures.omc import CountingHysteresis

    h = CountingHysteresis()
    for k in range(3):
        h.exchange(float(k), np.array(inputs))
    assert (h.calls, h.times) == (3, [0.0, 1.0, 2.0])


def test_subclass_called_once_per_sample_through_libpyctrl():
    """The same through pyctrl-sim's C loop and libpyctrl: one call per sample instant."""
    import pyctrl
    from pyctrl_fixtures.omc import CountingHysteresis

    try:
        r = pyctrl.simulate("room", "pyctrl_fixtures.omc:CountingHysteresis", {"low": 20, "high": 21},
                            period=900, stop_time=86400)
    except FileNotFoundError as e:
        pytest.skip(f"libpyctrl_sim not built: {e}")
    h = CountingHysteresis.last
    assert h.calls == len(r["time"]) and h.times == list(r["time"])
