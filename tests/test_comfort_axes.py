# SPDX-License-Identifier: BSD-3-Clause
"""Issue 19: both readings of the loss cut, comfort (cold draws and unmet DHW energy) beside
every figure and claim, and the per-mode stored-heat correction.

The figures are recomputed here by hand from metrics.json-like rows of known values, and
dhw_unmet_kwh and the per-mode COPs of a real one-day run from its own time series."""
import csv
import json
import math

import numpy as np
import pytest

from pyctrl.neighborhood import stats, sweep

T975 = {2: 12.706204736, 3: 4.302652730, 4: 3.182446305}  # t_{0.975, n-1}


def _run(period, seed, strategy, label, number=None, *, use, curt, ohmic=0.0, du_tank=0.0, du_zone=0.0,
         cop_dhw=2.5, cop_floor=3.8, cop_mean=3.0, unmet=1.0, draws=2, ref=False, sha=None):
    """A row as the sweep makes it from metrics.json (before add_coordinates)."""
    return {"period": period, "seed": seed, "strategy": strategy, "label": label, "number": number,
            "reference": ref, "status": "ok", "consumption_kwh": use, "pv_curtailed_kwh": curt,
            "ohmic_loss_kwh": ohmic, "stored_heat_change_tanks_kwh": du_tank,
            "stored_heat_change_zones_kwh": du_zone, "stored_heat_change_kwh": du_tank + du_zone,
            "cop_dhw": cop_dhw, "cop_floor": cop_floor, "cop_mean": cop_mean, "dhw_unmet_kwh": unmet,
            "dhw_cold_draws": draws, "mpc_commands_sha256": sha}


def test_coordinates_per_mode_both_readings_and_fallbacks():
    ref = _run("winter", 0, "Reference", "Reference", use=1000.0, curt=30.0, ohmic=20.0, du_tank=5.0,
               du_zone=90.0, ref=True)
    a = _run("winter", 0, "MPC24", "MPC24 k=0", 0, use=1010.0, curt=10.0, ohmic=15.0, du_tank=-2.0, du_zone=86.0,
             cop_dhw=2.4, cop_floor=3.8, cop_mean=2.9)
    no_mode = dict(_run("winter", 0, "Clock_DHW", "Clock_DHW dT=2", 2, use=1000.0, curt=40.0, ohmic=20.0,
                        du_tank=5.0, du_zone=80.0), cop_dhw=None)
    bare = dict(_run("winter", 0, "VGrid_var", "VGrid_var dT=4", 4, use=990.0, curt=50.0, ohmic=20.0),
                stored_heat_change_kwh=None, stored_heat_change_tanks_kwh=None, cop_mean=None)
    rows = sweep.add_coordinates([ref, a, no_mode, bare])
    # By hand: per mode, the tanks' -7 kWh against the reference at 2.4, the zones' -4 kWh at 3.8.
    e_corr = 1010.0 + 7.0 / 2.4 + 4.0 / 3.8
    assert a["consumption_corrected_kwh"] == pytest.approx(e_corr)
    assert a["x"] == pytest.approx((e_corr - 1000.0) / 1000.0) and a["x_basis"] == "corrected per mode"
    assert a["x_uncorrected"] == pytest.approx(0.010)
    assert a["x_mean_cop"] == pytest.approx((1010.0 + 11.0 / 2.9 - 1000.0) / 1000.0)
    assert a["x_correction"] == pytest.approx((7.0 / 2.4 + 4.0 / 3.8) / 1000.0)
    # y on the paper's axis (the reference's use) and the same cut of the reference's losses.
    assert a["y"] == pytest.approx((50.0 - 25.0) / 1000.0)
    assert a["y_loss_share"] == pytest.approx((50.0 - 25.0) / 50.0)
    assert a["y_loss_share"] / a["y"] == pytest.approx(1000.0 / 50.0)
    # No DHW COP: the single mean COP, and it says so.
    assert no_mode["x_basis"] == "corrected at the mean COP"
    assert no_mode["x"] == pytest.approx((1000.0 + 10.0 / 3.0 - 1000.0) / 1000.0) == no_mode["x_mean_cop"]
    assert bare["x_basis"] == "uncorrected" and bare["x"] == bare["x_uncorrected"] == pytest.approx(-0.01)
    assert bare["x_correction"] == 0.0 and bare["x_mean_cop"] is None
    assert ref["x"] == ref["y"] == ref["y_loss_share"] == ref["x_correction"] == 0.0


def _seeded(ys, unmet_a, unmet_ref, x=0.0, x_unc=None, period="winter"):
    """Per seed: a reference (use 1000, losses 50) and an MPC24 whose losses are 50 - 1000 y."""
    rows = []
    for s, (y, ua, ur) in enumerate(zip(ys, unmet_a, unmet_ref)):
        rows.append(_run(period, s, "Reference", "Reference", use=1000.0, curt=50.0, unmet=ur, draws=10, ref=True))
        rows.append(_run(period, s, "MPC24", "MPC24 k=0", 0, use=1000.0 * (1 + x), curt=50.0 - 1000.0 * y,
                         unmet=ua, draws=12, sha=f"a{s}"))
    sweep.add_coordinates(rows)
    if x_unc is not None:
        for r in rows:
            if not r["reference"]:
                r["x_uncorrected"] = x_unc
    return rows


def test_summary_intervals_of_comfort_and_both_readings():
    rows = _seeded([0.004, 0.006, 0.005], [3.0, 5.0, 7.0], [2.0, 2.0, 2.0])
    e = {x["label"]: x for x in stats.summarise(rows)}["MPC24 k=0"]
    # unmet DHW energy: mean 5, s = 2, half = t * 2 / sqrt(3)
    assert e["dhw_unmet_kwh"] == pytest.approx(5.0)
    assert e["dhw_unmet_kwh_half"] == pytest.approx(T975[3] * 2.0 / math.sqrt(3), rel=1e-8)
    assert e["dhw_unmet_vs_ref"] == pytest.approx(3.0)
    assert e["dhw_unmet_vs_ref_half"] == pytest.approx(T975[3] * 2.0 / math.sqrt(3), rel=1e-8)
    assert e["dhw_cold_draws"] == 12.0 and e["dhw_cold_draws_half"] == 0.0
    # loss share: 1000 y / 50 = 20 y -> 0.08, 0.12, 0.10
    assert e["y"] == pytest.approx(0.005) and e["y_loss_share"] == pytest.approx(0.10)
    assert e["y_loss_share_half"] == pytest.approx(T975[3] * 0.02 / math.sqrt(3), rel=1e-8)
    text = stats.stats_markdown(stats.summarise(rows), stats.claims(rows), [0, 1, 2])
    assert "loss cut (% of ref. losses)" in text and "unmet DHW (kWh)" in text and "y (% of ref. use)" in text


def test_loss_claim_is_judged_on_both_readings():
    # y about 0.5 % of the use (below 7 %), the cut 10 % of the losses (above 7 %).
    rows = _seeded([0.0049, 0.0050, 0.0051], [2.0, 2.0, 2.0], [2.0, 2.0, 2.0])
    cuts = [c for c in stats.claims(rows) if "cuts" in c["claim"]]
    assert len(cuts) == 2
    by = {c["reading"]: c for c in cuts}
    share, axis = by[stats.READING_SHARE], by[stats.READING_AXIS]
    assert share["mean"] == pytest.approx(10.0) and share["verdict"] == "holds"
    assert share["unit"] == "% of reference losses"
    assert axis["mean"] == pytest.approx(0.5) and axis["verdict"] == "does not hold"
    assert axis["unit"] == "% of reference use"
    assert "paper's axis" in axis["claim"] and "reference's losses" in share["claim"]
    # A window chosen from the weather carries its season's claims (peak-spring: the 7 % of March).
    peak = _seeded([0.0049, 0.0050, 0.0051], [2.0] * 3, [2.0] * 3, period="peak-spring@2011-04-18:2011-04-21")
    cuts = [c for c in stats.claims(peak) if "cuts" in c["claim"]]
    assert len(cuts) == 2 and all("more than 7 %" in c["claim"] for c in cuts)


def test_comfort_rule_and_stored_heat_flip():
    # The cut holds; the MPC's unmet DHW energy is clearly higher in every seed: not with comfort held.
    colder = _seeded([0.004, 0.0041, 0.0042], [5.0, 5.2, 5.1], [2.0, 2.1, 2.0])
    share = [c for c in stats.claims(colder) if c["reading"] == stats.READING_SHARE][0]
    assert share["verdict"] == "holds"
    assert share["unmet_diff_kwh"] == pytest.approx(np.mean([3.0, 3.1, 3.1]))
    assert share["unmet_higher"] == "holds" and share["comfort_against"] == "the reference"
    assert share["with_comfort"] == "holds, but at more unmet DHW energy (not with comfort held)"
    assert share["claim_with_comfort"].endswith("at no more unmet DHW energy than the reference")
    # Equal comfort: it holds with comfort held.
    same = _seeded([0.004, 0.0041, 0.0042], [2.0, 2.5, 1.5], [2.0, 2.0, 2.0])
    share = [c for c in stats.claims(same) if c["reading"] == stats.READING_SHARE][0]
    assert share["with_comfort"] == "holds with comfort held"
    # The rule itself, and a claim that does not hold keeps its verdict.
    assert stats.comfort_verdict("not distinguishable", None) == "not distinguishable"
    assert stats.comfort_verdict("holds", None).startswith("holds; comfort unknown")
    # x = +1.5 % corrected (not "barely"), +0.5 % uncorrected ("barely"): the correction flips it.
    flip = _seeded([0.004, 0.0041, 0.0042], [2.0, 2.0, 2.0], [2.0, 2.0, 2.0], x=0.015, x_unc=0.005)
    barely = [c for c in stats.claims(flip) if c["claim"].startswith("MPC24 barely")][0]
    assert barely["verdict"] == "does not hold" and barely["verdict_uncorrected"] == "holds"
    assert barely["correction_flips"] is True
    assert barely["correction_pp"] == pytest.approx(1.0) and barely["correction_lo"] == pytest.approx(1.0)
    text = stats.stats_markdown(stats.summarise(flip), stats.claims(flip), [0, 1, 2])
    assert "FLIPS" in text and "with comfort held" in text


def test_claims_csv_has_both_readings_and_the_comfort_verdict(tmp_path):
    rows = _seeded([0.004, 0.0041, 0.0042], [5.0, 5.2, 5.1], [2.0, 2.1, 2.0])
    for s in range(3):  # a rule, so that every claim type is there
        rows.append(_run("winter", s, "Clock_DHW", "Clock_DHW dT=2", 2, use=1001.0, curt=49.0, unmet=2.0))
    sweep.add_coordinates(rows)
    stats.write_stats(rows, tmp_path, [0, 1, 2])
    with open(tmp_path / "claims.csv", newline="") as f:
        got = list(csv.DictReader(f))
    assert set(stats.CLAIM_KEYS) <= set(got[0])
    readings = {c["reading"] for c in got if "cuts" in c["claim"]}
    assert readings == {stats.READING_SHARE, stats.READING_AXIS}
    assert all(c["with_comfort"] for c in got)
    outperform = [c for c in got if c["claim"].startswith("MPC24 outperforms")][0]
    assert outperform["comfort_against"] == "Clock_DHW dT=2" and outperform["verdict_uncorrected"]
    with open(tmp_path / "stats.csv", newline="") as f:
        st = list(csv.DictReader(f))
    assert {"dhw_unmet_kwh", "dhw_unmet_kwh_half", "y_loss_share", "x_correction"} <= set(st[0])
    sweep.write_summary(rows, tmp_path)
    md = (tmp_path / "summary.md").read_text()
    assert "loss cut (% of ref. losses)" in md and "unmet DHW" in md and "% of losses" in md
    pytest.importorskip("matplotlib")
    from pyctrl.neighborhood.plots import plot_loss_benefit_stats

    assert all(p.stat().st_size > 0 for p in plot_loss_benefit_stats(stats.summarise(rows), tmp_path, [0, 1, 2]))
    one_seed = [r for r in rows if r["seed"] == 0]
    assert all(p.stat().st_size > 0 for p in sweep.plot(one_seed, tmp_path))


@pytest.fixture(scope="module")
def one_day(tmp_path_factory):
    import pyctrl
    from pyctrl.neighborhood.run import run_case

    try:
        pyctrl.describe("neighborhood")
    except Exception as e:  # pragma: no cover - only without a build
        pytest.skip(f"the neighbourhood plant is not built: {e}")
    d = tmp_path_factory.mktemp("day") / "ref"
    m = run_case("reference", None, "2011-03-18:2011-03-19", d, seed=3, warmup_days=1)
    return d, m


def test_unmet_dhw_and_per_mode_cop_of_a_real_day(one_day):
    """dhw_unmet_kwh recomputed draw step by draw step from the scenario's profiles and the
    run's own time series; the per-mode COPs from the rows' heat output Q_hp (not what
    metrics.py reads) against the plant's electricity split."""
    from pyctrl.neighborhood.run import load_timeseries
    from pyctrl.neighborhood.scenario import read_scenario

    d, m = one_day
    record = json.loads((d / "run.json").read_text())
    r = load_timeseries(d)
    sc = read_scenario(record["scenario"])
    t = np.asarray(r["time"])
    n = int(m["n_dwellings"])
    st = np.asarray(sc["time"], float)
    flow = sc.block("dhw")
    unmet = 0.0
    for i, ts in enumerate(st):
        if ts < t[0] - 1e-6 or ts >= t[-1] - 1e-6:
            continue  # outside the window's rows (the last row holds for no time)
        j = int(np.flatnonzero(t <= ts + 1e-6)[-1])  # the row in force at the step
        length = min(st[i + 1] if i + 1 < len(st) else ts + 60.0, t[-1]) - ts
        for k in range(n):
            if flow[i, k] > 0:
                deficit = max(0.0, 45.0 - r[f"T_top[{k + 1}]"][j])
                unmet += 1000.0 * flow[i, k] / 60000.0 * 4180.0 * deficit * length
    unmet /= 3.6e6
    assert m["dhw_unmet_kwh"] == pytest.approx(unmet, rel=1e-9, abs=1e-9)
    assert (m["dhw_unmet_kwh"] > 0) == (m["dhw_cold_draws"] > 0)
    # Per mode, by another route: heat from the rows' Q_hp, electricity from their P_hp.
    dt = np.append(np.diff(t), 0.0)
    e = {True: 0.0, False: 0.0}
    q = {True: 0.0, False: 0.0}
    for k in range(1, n + 1):
        dhw = np.asarray(r[f"dhw_cmd[{k}]"]) >= 0.5
        for mode in (True, False):
            e[mode] += float(np.sum(np.asarray(r[f"P_hp[{k}]"])[dhw == mode] * dt[dhw == mode])) / 3.6e6
            q[mode] += float(np.sum(np.asarray(r[f"Q_hp[{k}]"])[dhw == mode] * dt[dhw == mode])) / 3.6e6
    assert m["hp_dhw_kwh"] == pytest.approx(e[True], rel=1e-9)
    assert m["hp_floor_kwh"] == pytest.approx(e[False], rel=1e-9)
    assert m["hp_dhw_kwh"] + m["hp_floor_kwh"] == pytest.approx(m["hp_kwh"], rel=1e-8)
    assert m["cop_dhw"] == pytest.approx(q[True] / e[True], rel=1e-6)
    assert m["cop_floor"] == pytest.approx(q[False] / e[False], rel=1e-6)
    assert 1.5 < m["cop_dhw"] < m["cop_floor"] < 6.0  # the tank condenses hotter
    tanks, zones = m["stored_heat_change_tanks_kwh"], m["stored_heat_change_zones_kwh"]
    assert tanks + zones == pytest.approx(m["stored_heat_change_kwh"], abs=1e-9)
    assert tanks == pytest.approx(m["stored_heat_end_kwh"]["tanks"] - m["stored_heat_start_kwh"]["tanks"])
