# SPDX-License-Identifier: BSD-3-Clause
"""PV sizing from the plant itself (pyctrl.neighborhood.sizing): the sized PV covers the
simulated yearly use, the per-dwelling heat-pump sums are the plant's own integral, the use
does not depend on the PV, the cache keys on what determines the result, and the sizing
factor scales the rule.

Every test here runs the real plant (pyctrl-sim's neighborhood, CVODE) on the synthetic year.
The representative windows against a whole year is a slow comparison (several minutes):
``PYCTRL_SLOW_TESTS=1`` runs it; ``bench/pv_sizing.py compare`` prints the figures.
"""
import json
import os

import numpy as np
import pytest

pytest.importorskip("pvlib")

from pyctrl.errors import SettingsError
from pyctrl.neighborhood import pv, sizing
from pyctrl.neighborhood.periods import parse_period
from pyctrl.neighborhood.scenario import Context, read_scenario, write_scenario
from pyctrl.simulate import simulate

SEED = 11


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("sizing-cache")


@pytest.fixture(scope="module")
def ctx():
    return Context(SEED)


@pytest.fixture(scope="module")
def sized(tmp_path_factory, cache):
    d = tmp_path_factory.mktemp("sized")
    write_scenario(d, "winter", seed=SEED, cache_dir=cache)
    return read_scenario(d)


def test_pv_of_the_sized_scenario_covers_the_simulated_yearly_use(sized, ctx):
    m = sized.meta
    kwp = np.array(m["pv_kwp"])
    use = np.array(m["annual_use_kwh"])
    # The use is the household's year plus the plant's heat pump, both positive and plausible.
    hp = np.array(m["annual_hp_kwh"])
    assert np.allclose(use, np.array(m["annual_household_kwh"]) + hp)
    assert np.all(hp > 100) and np.all(hp < 5000), hp
    # The yield the scenario was sized on is the year of what the plant is given per kWp: the
    # written window's P_pv_avail per kWp is the context's profile there.
    per_kwp = sized.block("P_pv_avail")[:, 0] / kwp[0]
    t = sized["time"]
    np.testing.assert_allclose(per_kwp, pv.hourly_to_steps(ctx.hourly["ac_per_kwp"], t), rtol=1e-12)
    year_kwh = pv.hourly_to_steps(ctx.hourly["ac_per_kwp"], np.arange(0.0, 365 * 86400.0, 60.0)).sum() / 60e3
    assert m["pv_yield_kwh_per_kwp"] == pytest.approx(year_kwh, rel=1e-12)
    produced = kwp * year_kwh
    ratio = produced.sum() / use.sum()
    assert ratio == pytest.approx(1.0, abs=0.03), ratio
    assert m["pv_use_ratio_total"] == pytest.approx(ratio, rel=1e-12)
    # Each dwelling: whole 230 Wp panels, within half a panel's yield of its use.
    assert np.allclose(kwp / pv.PANEL_KWP, np.rint(kwp / pv.PANEL_KWP))
    assert np.all(np.abs(produced - use) <= 0.5 * pv.PANEL_KWP * year_kwh + 1e-6)
    assert m["pv_sizing"]["factor"] == 1.0 and m["pv_sizing"]["method"] == "windows"


def test_the_factor_scales_the_rule_and_reuses_the_cached_use(sized, cache, tmp_path):
    s = write_scenario(tmp_path / "s", "winter", seed=SEED, pv_factor=1.4, cache_dir=cache)
    m = s.meta
    assert m["annual_use_kwh"] == sized.meta["annual_use_kwh"]  # the same cached plant figures
    assert m["pv_sizing"]["cache_key"] == sized.meta["pv_sizing"]["cache_key"]
    assert m["pv_use_ratio_total"] == pytest.approx(1.4, abs=0.03)
    assert sum(m["pv_kwp"]) > 1.3 * sum(sized.meta["pv_kwp"])
    for bad in (0, -1, "x", float("nan"), 11):
        with pytest.raises(SettingsError, match="PV sizing factor"):
            write_scenario(tmp_path / "bad", "winter", seed=SEED, pv_factor=bad, cache_dir=cache)


def test_window_sums_are_the_plants_integral_and_the_use_does_not_depend_on_pv(ctx, sized, tmp_path):
    # One window without warm-up over the scenario's own period, with no PV ...
    p = parse_period("winter")
    part = sizing.run_window(ctx, sizing.Window(p.start, p.start, p.stop, 1.0), tmp_path)
    hp = part["el_dhw"] + part["el_fh"]
    assert hp.sum() == pytest.approx(part["hp_integral"], rel=1e-9)
    # The heat-pump's heat in each mode over its electricity is a COP the map can give.
    assert np.all(part["q_dhw"] / part["el_dhw"] > 1.5) and np.all(part["q_fh"] / part["el_fh"] > 1.5)
    # The stored-heat changes are the plant's own (its neighbourhood outputs): a March window
    # from the plant's initial state (tanks at 55 degC) loses tank heat; the taps drew heat.
    assert np.all(part["draw"] > 0) and np.all(part["tank_loss"] > 0) and part["d_tank"].sum() < 0
    # ... gives each dwelling the heat-pump energy of the sized scenario's run, PV and all.
    r = simulate("neighborhood", sizing.CONTROLLER, period=60.0, start_time=p.start, stop_time=p.stop,
                 params={"scenario": str(_scenario_dir(sized, tmp_path))})
    assert r["pv_produced_kwh"][-1] > 10  # the PV is there and produces
    first = r.names.index("P_hp[1]")
    with_pv = r.data[:-1, first:first + ctx.n].sum(axis=0) * 60 / 3.6e6
    # Equal up to the solver: the PV changes the instants CVODE restarts at, not the physics.
    np.testing.assert_allclose(hp, with_pv, rtol=1e-5)


def _scenario_dir(scenario, tmp_path):
    from pyctrl.neighborhood.scenario import write

    return write(scenario, tmp_path / "with-pv")


def test_cache_keys_on_what_determines_the_use(ctx, cache, tmp_path):
    one_day = [sizing.Window(30 * 86400.0, 31 * 86400.0, 32 * 86400.0, 365.0)]
    a = sizing.yearly_use(ctx, cache_dir=tmp_path, windows=one_day)
    assert not a.cached and a.method == "custom"
    files = list(tmp_path.glob("*.json"))
    assert [f.stem for f in files] == [a.key]
    entry = json.loads(files[0].read_text())
    ident = entry["identity"]
    for k in ("seed", "weather", "plant", "scenario_format", "sizing_version", "windows", "rtol", "controller"):
        assert k in ident, k
    assert ident["plant"]["parameters"]["UA_air"] is not None and len(ident["plant"]["library_sha256"]) == 64
    b = sizing.yearly_use(ctx, cache_dir=tmp_path, windows=one_day)
    assert b.cached and b.key == a.key and np.array_equal(a.hp_kwh, b.hp_kwh)
    # Another seed, another weather content, other windows: other keys.
    other_seed = Context(SEED + 1)
    assert sizing.key_of(sizing.identity(other_seed, windows=one_day)) != a.key
    shifted = Context(SEED)
    shifted.weather.notes["radiation_shift_s"] = 1800.0
    assert sizing.key_of(sizing.identity(shifted, windows=one_day)) != a.key
    assert sizing.key_of(sizing.identity(ctx, windows=one_day[:0] + [sizing.Window(0, 0, 86400.0, 365.0)])) != a.key
    # A damaged entry is computed again, not trusted.
    files[0].write_text("{ not json")
    c = sizing.yearly_use(ctx, cache_dir=tmp_path, windows=one_day)
    assert not c.cached and np.array_equal(a.hp_kwh, c.hp_kwh)
    assert json.loads(files[0].read_text())["key"] == a.key


def test_an_unwritable_cache_warns_and_still_sizes(ctx, tmp_path):
    blocker = tmp_path / "file"
    blocker.write_text("not a folder")
    one_day = [sizing.Window(0.0, 0.0, 86400.0, 365.0)]
    with pytest.warns(RuntimeWarning, match="cannot write the cache"):
        r = sizing.yearly_use(ctx, cache_dir=blocker / "sub", windows=one_day)
    assert np.all(r.hp_kwh > 0)


def test_windows_cover_what_they_claim():
    rep = sizing.representative_windows()
    assert len(rep) == 12
    assert sum(w.weight * (w.stop - w.start) for w in rep) == pytest.approx(365 * 86400.0)
    assert all(w.warm_start <= w.start < w.stop for w in rep)
    year = sizing.year_windows()
    covered = np.concatenate([np.arange(w.start, w.stop, 86400.0) for w in year])
    assert np.array_equal(covered, np.arange(0.0, 365 * 86400.0, 86400.0))
    with pytest.raises(SettingsError, match="PV sizing method"):
        sizing.windows_of("monthly")


@pytest.mark.skipif(not os.environ.get("PYCTRL_SLOW_TESTS"), reason="a whole year of the plant (several minutes); "
                    "set PYCTRL_SLOW_TESTS=1, or see bench/pv_sizing.py compare")
def test_representative_windows_agree_with_the_whole_year(ctx):
    rep = sizing.simulate_use(ctx, "windows")
    year = sizing.simulate_use(ctx, "year")
    rel = np.abs(rep.use_kwh - year.use_kwh) / year.use_kwh
    assert rel.max() <= 0.03, rel
