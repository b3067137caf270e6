# SPDX-License-Identifier: BSD-3-Clause
"""Statistics over seeds: the seed-list parser, the t-interval and the paired test against a
hand computation, the claims' verdicts and the merging of identical runs, and a tiny real
sweep (2 seeds, 2 strategies, one day) through the command line whose stats.csv must match
the per-seed rows of its own summary.csv."""
import csv
import math

import pytest

from pyctrl.errors import SettingsError
from pyctrl.neighborhood import stats


@pytest.mark.parametrize("text, seeds", [
    ("0-9", list(range(10))), ("0,3,5-7", [0, 3, 5, 6, 7]), ("4", [4]), (" 2 , 2,1 ", [1, 2]),
    ("7-7", [7]), ("3,1-2", [1, 2, 3])])
def test_seed_lists_and_ranges(text, seeds):
    assert stats.parse_seeds(text) == seeds


@pytest.mark.parametrize("text, part", [("", "names no seed"), ("a", "'a'"), ("3-1", "backwards"),
                                        ("-1", "'-1'"), ("1,,2", "''"), ("1.5", "'1.5'"), ("0-x", "'0-x'")])
def test_bad_seed_lists_name_the_part(text, part):
    with pytest.raises(SettingsError, match="--seeds") as e:
        stats.parse_seeds(text)
    assert part in str(e.value) and "\n" not in str(e.value)


def test_t_interval_against_a_hand_computation():
    # 1, 2, 3, 4: mean 2.5; s^2 = (2.25 + 0.25 + 0.25 + 2.25) / 3 = 5/3; t(0.975, 3) = 3.182446
    # (the table value); half-width = 3.182446 * sqrt(5/3) / 2 = 2.054254.
    mean, half, n = stats.t_interval([1.0, 2.0, 3.0, 4.0])
    assert n == 4 and mean == pytest.approx(2.5)
    assert half == pytest.approx(3.182446 * math.sqrt(5.0 / 3.0) / 2.0, rel=1e-6)
    # Two values: t(0.975, 1) = 12.706205; s = |a - b| / sqrt(2); half = t s / sqrt(2) = 12.706205 * |a - b| / 2.
    mean, half, n = stats.t_interval([0.01, 0.03])
    assert mean == pytest.approx(0.02) and half == pytest.approx(12.706205 * 0.01, rel=1e-6)
    assert stats.t_interval([5.0]) == (5.0, None, 1)
    assert stats.t_interval([None, float("nan")]) == (None, None, 0)


def test_paired_test_and_verdicts():
    a = {0: 0.03, 1: 0.05, 2: 0.04}
    b = {0: 0.01, 1: 0.02, 2: 0.02, 9: 1.0}  # seed 9 has no partner: left out
    t = stats.paired_test(a, b)
    # d = 0.02, 0.03, 0.02: mean 0.023333, s = 0.0057735, t(0.975, 2) = 4.302653
    assert t["n"] == 3 and t["seeds"] == [0, 1, 2]
    assert t["mean"] == pytest.approx(0.07 / 3)
    half = 4.302653 * 0.0057735027 / math.sqrt(3)
    assert t["half"] == pytest.approx(half, rel=1e-5)
    # p from the t statistic 0.023333 / (0.0057735 / sqrt 3) = 7.0 with 2 degrees of freedom
    assert t["p"] == pytest.approx(2 * (0.5 - 7.0 / (2 * math.sqrt(2 + 49.0))), rel=1e-6)
    assert stats.verdict(t) == "holds"
    assert stats.verdict(stats.paired_test(b, a)) == "does not hold"
    assert stats.verdict(t, threshold=0.025) == "not distinguishable"
    assert stats.verdict(t, threshold=0.05, above=False) == "holds"
    same = stats.paired_test(a, dict(a))
    assert same["identical"] and stats.verdict(same) == "not distinguishable"
    assert stats.verdict(stats.paired_test({0: 1.0}, {0: 0.0})) == "not distinguishable"  # one seed


def _row(period, seed, strategy, label, number, x, y, sha=None, ub=None, ref=False):
    return {"period": period, "seed": seed, "strategy": strategy, "label": label, "number": number,
            "reference": ref, "status": "ok", "x": x, "y": y, "consumption_kwh": 100.0 * (1 + x),
            "pv_curtailed_kwh": 10.0 - 100.0 * y, "ohmic_loss_kwh": 0.0, "dhw_cold_draws": 1,
            "mpc_commands_sha256": sha, "mpc_upper_bound_plans": ub}


def test_identical_runs_merge_and_claims_are_decided():
    rows = []
    for s, (dx, dy, e12) in enumerate([(0.000, 0.010, -0.004), (0.001, 0.012, 0.003), (0.002, 0.011, 0.0005)]):
        rows += [_row("summer", s, "Reference", "Reference", None, 0.0, 0.0, ref=True),
                 _row("summer", s, "VGrid_var", "VGrid_var dT=4", 4, 0.001, 0.002),
                 _row("summer", s, "MPC24", "MPC24 k=0", 0, dx, dy, sha=f"h{s}", ub=0),
                 _row("summer", s, "MPC24", "MPC24 k=8", 8, dx, dy, sha=f"h{s}", ub=0),
                 _row("summer", s, "MPC12", "MPC12 k=0", 0, dx, dy + e12, sha=f"g{s}", ub=3)]
    summary = stats.summarise(rows)
    labels = [e["label"] for e in summary]
    assert labels == ["Reference", "VGrid_var dT=4", "MPC24 k=0,8", "MPC12 k=0"]
    m24 = summary[2]
    assert m24["members"] == ["MPC24 k=0", "MPC24 k=8"] and m24["n"] == 3
    assert m24["net"] == pytest.approx((0.010 + 0.011 + 0.009) / 3)
    # A hash that differs in one seed keeps the runs apart.
    rows[-2] = dict(rows[-2], mpc_commands_sha256="other")
    assert "MPC24 k=0,8" not in [e["label"] for e in stats.summarise(rows)]
    rows[-2] = dict(rows[-2], mpc_commands_sha256="h2")
    verdicts = {(c["claim"].split(" (")[0], c["compared"]): c["verdict"] for c in stats.claims(rows)}
    assert verdicts[("MPC24 outperforms all rule-based strategies", "MPC24 k=0,8 - VGrid_var dT=4 (best rule)")] == "holds"
    assert verdicts[("MPC12 is worse than MPC24", "MPC24 k=0,8 - MPC12 k=0")] == "not distinguishable"
    assert verdicts[("MPC24 barely increases consumption", "MPC24 k=0,8: x")] == "holds"  # x <= 0.2 %
    cut = [c for c in stats.claims(rows) if "cuts" in c["claim"]][0]
    # L = 10 kWh - 100 y: the cut is 10 y, 11 % on average, with a t-interval of +-2.48 %, which holds 9 %.
    assert cut["mean"] == pytest.approx(11.0) and cut["verdict"] == "not distinguishable"
    text = stats.stats_markdown(summary, stats.claims(rows), [0, 1, 2])
    assert "t-interval" in text and "MPC24 k=0,8" in text and "Merged" in text


def test_tiny_sweep_over_two_seeds(tmp_path):
    """2 seeds x (reference, VGrid_var) on one day, through the command line."""
    import pyctrl
    from pyctrl.cli import main

    try:
        pyctrl.describe("neighborhood")
    except Exception as e:  # pragma: no cover - only without a build
        pytest.skip(f"the neighbourhood plant is not built: {e}")
    out = tmp_path / "sw"
    day = "2011-03-18:2011-03-19"
    assert main(["neighborhood", "sweep", "--periods", day, "--strategies", "reference,vgrid_var",
                 "--seeds", "5-6", "--no-progress", "--workers", "2", "--output", str(out)]) == 0
    with open(out / "summary.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert {r["seed"] for r in rows} == {"5", "6"} and len(rows) == 2 * 6
    assert all((out / f"seed{r['seed']}" / day.replace(":", ":")).is_dir() for r in rows)
    with open(out / "stats.csv", newline="") as f:
        st = {r["label"]: r for r in csv.DictReader(f)}
    for label in ("VGrid_var dT=4", "VGrid_var dT=10"):
        per = [float(r["y"]) - float(r["x"]) for r in rows if r["label"] == label]
        assert len(per) == 2
        mean, half = sum(per) / 2, 12.706205 * abs(per[0] - per[1]) / 2
        assert float(st[label]["net"]) == pytest.approx(mean, abs=1e-12)
        assert float(st[label]["net_half"]) == pytest.approx(half, rel=1e-5, abs=1e-12)
    # The reference's x and y are 0 by construction in every seed: mean 0, half-width 0.
    assert float(st["Reference"]["x"]) == 0.0 and float(st["Reference"]["x_half"]) == 0.0
    assert (out / f"loss_benefit_{day}.png").stat().st_size > 0
    assert "t-interval" in (out / "stats.md").read_text()


@pytest.mark.parametrize("seeds", ["3-1", "", "x"])
def test_sweep_refuses_a_bad_seed_list_before_any_work(tmp_path, seeds, capsys):
    from pyctrl.cli import main

    assert main(["neighborhood", "sweep", "--seeds", seeds, "--output", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("pyctrl neighborhood sweep: --seeds") and "\n" not in err
    assert not (tmp_path / "o").exists()


def test_sweep_variants_can_be_chosen():
    from pyctrl.neighborhood import sweep

    labels = [c.label for c in sweep.select_cases("clock_dhw,mpc24", None, (2, 10), (0, 8))]
    assert labels == ["Clock_DHW dT=2", "Clock_DHW dT=10", "MPC24 k=0", "MPC24 k=8"]
    assert len(sweep.select_cases(None)) == 21
