# SPDX-License-Identifier: BSD-3-Clause
"""The local pool's order: the longest runs (the MPC's) first, the sweep's order kept otherwise."""
from dataclasses import asdict

from pyctrl.neighborhood import sweep


def _specs(cases, seeds=(0, 1)):
    return [{"case": asdict(c), "seed": s, "period": "winter"} for s in seeds for c in cases]


def test_mpc_runs_go_first_and_the_order_is_kept_within_a_kind():
    cases = sweep.default_cases((2, 4), (0, 8))
    specs = _specs(cases)
    ordered = sorted(specs, key=sweep._expected_cost, reverse=True)
    labels = [(s["case"]["label"], s["seed"]) for s in ordered]
    n24 = 2 * 2  # two k, two seeds
    assert all(lab.startswith("MPC24") for lab, _ in labels[:n24])
    assert all(lab.startswith("MPC12") for lab, _ in labels[n24:2 * n24])
    assert not any(lab.startswith("MPC") for lab, _ in labels[2 * n24:])
    # Within a kind the sweep's own order (seed, then case) stays.
    rest = [x for x in labels if not x[0].startswith("MPC")]
    assert rest == [(s["case"]["label"], s["seed"]) for s in specs if not s["case"]["label"].startswith("MPC")]


def test_a_user_case_without_settings_counts_as_a_short_run():
    user = sweep.Case("Mine", "Mine", None, "my.module:Mine", {})
    mpc = sweep.Case("MPC12", "MPC12 k=0", 0, "market_mpc", {"N": 48})
    assert sweep._expected_cost({"case": asdict(user)}) < sweep._expected_cost({"case": asdict(mpc)})
    assert sweep._expected_cost({}) == 1.0
