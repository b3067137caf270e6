# SPDX-License-Identifier: BSD-3-Clause
"""Issue 19, "all rules over seeds": MPC24 against every rule with a Holm-Bonferroni
correction, beside the (optimistic) test against the best rule picked on the same seeds.

The Holm adjustment is checked against a hand computation and against an independent
brute force (the closed testing procedure over every subset of the hypotheses, which is what
Holm's method is a shortcut of); scipy has no Holm (false_discovery_control does BH/BY) and
statsmodels is not a dependency.  The claim is checked on hand-made rows built so that each
verdict arises, including the case the correction exists for: MPC24 beats the best rule by
the unadjusted test, but not every rule once the multiplicity is paid for."""
import csv
import itertools
import random

import numpy as np
import pytest
from scipy import stats as st

from pyctrl.neighborhood import stats

#: The per-seed spread of the paired differences (net saving, fraction of the reference's use):
#: mean 0, sample sd 0.79e-3; a difference c + NOISE has t = c / (0.79e-3 / sqrt 5).
NOISE = np.array([-1.0, 0.0, 1.0, 0.5, -0.5]) * 1e-3
BASE = np.array([0.020, 0.022, 0.018, 0.021, 0.019])  # MPC24's net saving per seed


# --------------------------------------------------------------------------- holm()

def test_holm_against_a_hand_computation():
    # p = 0.01, 0.04, 0.03, 0.005 (m = 4); sorted 0.005, 0.01, 0.03, 0.04 ->
    # 4 * 0.005 = 0.02; 3 * 0.01 = 0.03; 2 * 0.03 = 0.06; 1 * 0.04 = 0.04, raised to the running
    # maximum 0.06.  Back in the given order: 0.03, 0.06, 0.06, 0.02.
    assert stats.holm([0.01, 0.04, 0.03, 0.005]) == pytest.approx([0.03, 0.06, 0.06, 0.02])
    # Capped at 1, and the cap carried by the running maximum: 2 * 0.5 = 1 -> 1, max(1, 0.6) = 1.
    assert stats.holm([0.5, 0.6]) == [1.0, 1.0]
    # 3 * 0.2 = 0.6; 2 * 0.3 = 0.6; 0.9.
    assert stats.holm([0.3, 0.2, 0.9]) == pytest.approx([0.6, 0.6, 0.9])
    # One test: unadjusted.  Ties: equal adjusted values whatever the order.
    assert stats.holm([0.037]) == [0.037] and stats.holm([]) == []
    assert stats.holm([0.01, 0.01, 0.2]) == pytest.approx([0.03, 0.03, 0.2])
    with pytest.raises(ValueError):
        stats.holm([0.1, float("nan")])
    with pytest.raises(ValueError):
        stats.holm([1.2])


def _closed_testing(p):
    """Holm's adjusted p by brute force: H_i is rejected at alpha when every intersection
    hypothesis H_S (S containing i) is rejected by its Bonferroni test, |S| min_{j in S} p_j
    <= alpha, so the adjusted p_i is max over S containing i of min(1, |S| min_{j in S} p_j)."""
    m = len(p)
    out = []
    for i in range(m):
        others = [j for j in range(m) if j != i]
        worst = 0.0
        for k in range(m):
            for rest in itertools.combinations(others, k):
                sub = (i,) + rest
                worst = max(worst, min(1.0, len(sub) * min(p[j] for j in sub)))
        out.append(worst)
    return out


def _step_down_rejects(p, alpha):
    """Holm's procedure as first stated: walk the sorted p-values, reject while
    p_(j) <= alpha / (m - j + 1), stop at the first that is not."""
    m = len(p)
    rejected = set()
    for j, i in enumerate(sorted(range(m), key=lambda k: p[k])):
        if p[i] > alpha / (m - j):
            break
        rejected.add(i)
    return rejected


@pytest.mark.parametrize("seed", range(40))
def test_holm_against_closed_testing_and_the_step_down_procedure(seed):
    rng = random.Random(seed)
    m = rng.randint(1, 8)
    # Small p-values (where the adjustment matters), a few large ones, and ties.
    p = [rng.choice([rng.uniform(0.0, 0.06), rng.uniform(0.0, 1.0), 0.01]) for _ in range(m)]
    adj = stats.holm(p)
    assert adj == pytest.approx(_closed_testing(p), abs=1e-15)
    for alpha in (0.01, 0.05, 0.1):
        assert {i for i in range(m) if adj[i] <= alpha} == _step_down_rejects(p, alpha)
    assert all(a >= q for a, q in zip(adj, p))  # never below the raw p


# --------------------------------------------------------------------------- the claim

def _row(period, seed, strategy, label, number, x, y, x_unc=None, unmet=2.0, ref=False):
    return {"period": period, "seed": seed, "strategy": strategy, "label": label, "number": number,
            "reference": ref, "status": "ok", "x": x, "y": y, "x_uncorrected": x if x_unc is None else x_unc,
            "x_mean_cop": x, "consumption_kwh": 1000.0, "pv_curtailed_kwh": 10.0, "ohmic_loss_kwh": 5.0,
            "dhw_unmet_kwh": unmet, "dhw_cold_draws": 1, "mpc_commands_sha256": None}


def _rows(rules, period="winter", mpc_x_unc=None):
    """A reference, MPC24 k=8 netting BASE, and one rule per {label: d}, d the per-seed
    difference net_MPC24 - net_rule (the rule's y = BASE - d, x = 0)."""
    rows = []
    for s in range(len(BASE)):
        rows.append(_row(period, s, "Reference", "Reference", None, 0.0, 0.0, ref=True))
        rows.append(_row(period, s, "MPC24", "MPC24 k=8", 8, 0.0, float(BASE[s]), x_unc=mpc_x_unc))
        for lab, d in rules.items():
            fam = lab.split()[0]
            rows.append(_row(period, s, fam, lab, int(lab.split("=")[1]), 0.0, float(BASE[s] - d[s])))
    return rows


def _outperform(rows):
    got = {c["selection"]: c for c in stats.claims(rows) if c["claim"].startswith("MPC24 outperforms")}
    assert set(got) == {stats.SELECTION_HOLM, stats.SELECTION_BEST}
    return got[stats.SELECTION_HOLM], got[stats.SELECTION_BEST]


def _p(d):
    return float(st.ttest_1samp(d, 0.0).pvalue)


def test_beating_the_best_rule_is_not_beating_them_all():
    """Four rules each lose to MPC24 with raw p 0.013-0.027: every single test says MPC24 is
    better, the best rule's included, but Holm's smallest adjusted p is 4 x 0.0132 = 0.053."""
    rules = {"Clock_DHW dT=2": 0.0012 + NOISE, "Clock_DHW dT=6": 0.0013 + NOISE,
             "VGrid_var dT=2": 0.0014 + NOISE, "VGrid_var dT=6": 0.0015 + NOISE}
    raw = {lab: _p(d) for lab, d in rules.items()}
    assert all(0.0125 < p < 0.05 for p in raw.values())  # the construction: each alone "holds"
    holm, best = _outperform(_rows(rules))
    # The best rule (highest mean net: the smallest difference) is beaten by the unadjusted test.
    assert best["worst_rival"] == "Clock_DHW dT=2" and best["verdict"] == "holds"
    assert best["compared"] == "MPC24 k=8 - Clock_DHW dT=2 (best rule)" and best["p_holm"] is None
    assert "optimistic" in best["claim"] and best["rules_tested"] == 1
    # Against every rule: not distinguishable.
    assert holm["verdict"] == "not distinguishable" and holm["rules_tested"] == 4
    assert holm["worst_rival"] == "Clock_DHW dT=2" and holm["comfort_against"] == "Clock_DHW dT=2"
    assert holm["p"] == pytest.approx(raw["Clock_DHW dT=2"], rel=1e-9)
    ps = sorted(raw.values())
    by_hand = max(4 * ps[0], 3 * ps[1], 2 * ps[2], ps[3])
    assert holm["p_holm"] == pytest.approx(by_hand, rel=1e-9) and holm["p_holm"] > 0.05
    # The interval shown is the worst rival's unadjusted 95 % one (pp), the same as the best-rule row's.
    assert holm["mean"] == pytest.approx(0.12) and (holm["lo"], holm["hi"]) == pytest.approx((best["lo"], best["hi"]))
    assert holm["lo"] > 0
    for lab in rules:
        assert lab in holm["holm_family"]
    assert holm["holm_family"].count("not distinguishable") == 4


def test_every_rule_beaten_holds():
    rules = {"Clock_DHW dT=2": 0.004 + NOISE, "VGrid_var dT=4": 0.005 + NOISE, "VGrid_var dT=10": 0.006 + NOISE}
    holm, best = _outperform(_rows(rules))
    assert holm["verdict"] == best["verdict"] == "holds"
    assert holm["rules_tested"] == 3 and holm["worst_rival"] == "Clock_DHW dT=2"
    # The closest rival has the largest raw p, so its Holm p is the last of the running maximum.
    p4, p5, p6 = (_p(c + NOISE) for c in (0.004, 0.005, 0.006))
    assert holm["p_holm"] == pytest.approx(max(3 * p6, 2 * p5, p4), rel=1e-9)
    assert holm["p_holm"] < 0.05
    assert holm["with_comfort"] == "holds with comfort held"  # same unmet DHW energy everywhere


def test_a_rule_better_than_mpc24_does_not_hold_even_when_the_best_rule_cannot_tell():
    """The best rule on the means is noisy (not distinguishable from MPC24); another rule nets
    less on average but more than MPC24 in every seed (raw p 0.001): "does not hold", which the
    best-rule test alone misses."""
    rules = {"VGrid_var dT=2": -0.005 + 10 * NOISE, "Clock_DHW dT=6": -0.003 + NOISE}
    holm, best = _outperform(_rows(rules))
    assert best["worst_rival"] == "VGrid_var dT=2" and best["verdict"] == "not distinguishable"
    assert holm["verdict"] == "does not hold" and holm["worst_rival"] == "Clock_DHW dT=6"
    assert holm["mean"] < 0 and holm["hi"] < 0
    assert holm["p_holm"] == pytest.approx(2 * _p(-0.003 + NOISE), rel=1e-9)
    assert "Clock_DHW dT=6: " in holm["holm_family"] and "rule better" in holm["holm_family"]


def test_the_closest_rival_is_the_weakest_evidence_not_the_smallest_mean():
    """The best rule is beaten clearly (p 0.005); a rule that loses by more on average but
    with ten times the spread is not (p about 0.3): the family cannot tell, and that rule is
    the closest rival."""
    rules = {"VGrid_var dT=2": 0.002 + NOISE, "VGrid_var dT=10": 0.004 + 10 * NOISE}
    assert _p(0.004 + 10 * NOISE) > 0.05
    holm, best = _outperform(_rows(rules))
    assert best["worst_rival"] == "VGrid_var dT=2" and best["verdict"] == "holds"
    assert holm["verdict"] == "not distinguishable" and holm["worst_rival"] == "VGrid_var dT=10"


def test_one_rule_is_the_unadjusted_test():
    rules = {"Clock_DHW dT=2": 0.0012 + NOISE}
    holm, best = _outperform(_rows(rules))
    assert holm["verdict"] == best["verdict"] == "holds"
    assert holm["p_holm"] == pytest.approx(holm["p"]) == pytest.approx(best["p"])
    assert (holm["mean"], holm["lo"], holm["hi"]) == (best["mean"], best["lo"], best["hi"])


def test_the_stored_heat_variant_is_the_same_family():
    """Corrected, the four close rules: not distinguishable.  Uncorrected, MPC24's x is 0.3 pp
    lower, so it beats every rule clearly: the Holm family holds, the correction flips it and
    its size is the closest rival's difference of x - x_uncorrected."""
    rules = {"Clock_DHW dT=2": 0.0012 + NOISE, "Clock_DHW dT=6": 0.0013 + NOISE,
             "VGrid_var dT=2": 0.0014 + NOISE, "VGrid_var dT=6": 0.0015 + NOISE}
    holm, best = _outperform(_rows(rules, mpc_x_unc=-0.003))
    assert holm["verdict"] == "not distinguishable" and holm["verdict_uncorrected"] == "holds"
    assert holm["correction_flips"] is True and holm["correction_pp"] == pytest.approx(0.3)
    assert holm["verdict_mean_cop"] == "not distinguishable"  # x_mean_cop = x here
    assert best["verdict"] == best["verdict_uncorrected"] == "holds" and best["correction_flips"] is False


def test_claims_csv_and_stats_md_have_both_rows(tmp_path):
    rules = {"Clock_DHW dT=2": 0.0012 + NOISE, "Clock_DHW dT=6": 0.0013 + NOISE,
             "VGrid_var dT=2": 0.0014 + NOISE, "VGrid_var dT=6": 0.0015 + NOISE}
    rows = _rows(rules) + _rows(rules, period="peak-spring@2011-04-18:2011-04-21")
    stats.write_stats(rows, tmp_path, list(range(len(BASE))))
    with open(tmp_path / "claims.csv", newline="") as f:
        got = list(csv.DictReader(f))
    assert {"selection", "rules_tested", "worst_rival", "p_holm", "holm_family"} <= set(got[0])
    out = [c for c in got if c["claim"].startswith("MPC24 outperforms")]
    assert len(out) == 4  # two periods x (every rule, Holm; best rule)
    for period in ("winter", "peak-spring@2011-04-18:2011-04-21"):
        by = {c["selection"]: c for c in out if c["period"] == period}
        h, b = by[stats.SELECTION_HOLM], by[stats.SELECTION_BEST]
        assert h["verdict"] == "not distinguishable" and b["verdict"] == "holds"
        assert h["rules_tested"] == "4" and h["worst_rival"] == "Clock_DHW dT=2"
        assert float(h["p_holm"]) > 0.05 > float(h["p"]) and b["p_holm"] == ""
        assert b["claim"].endswith("against the best rule, picked on the same seeds: optimistic)")
    md = (tmp_path / "stats.md").read_text()
    assert "Holm" in md and "MPC24 against every rule" in md and "optimistic" in md
    assert "(Holm 0.053, 4 rules)" in md
