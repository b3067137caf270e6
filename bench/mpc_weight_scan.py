# SPDX-License-Identifier: BSD-3-Clause
"""How MarketMPC's weight W (objective (9): sum (u + P_occ - P_PV)^2 + W u) moves it in the
loss-benefit space: MPC24 at k = 0 and k = 8 for several W, in both periods, against the
reference, on the same scenarios as the sweep.

Usage: python bench/mpc_weight_scan.py --output DIR [--weather FILE] [--seed 0] [--workers N]
Writes DIR/summary.md and DIR/summary.csv (the sweep's format).
"""
import argparse
import sys

from pyctrl.neighborhood import sweep
from pyctrl.neighborhood.sweep import Case

WEIGHTS = (1e3, 3e4, 1e5, 3e5, 1e6)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--output", required=True)
    ap.add_argument("--weather", default=None)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=None)
    a = ap.parse_args(argv)
    cases = [Case("Reference", "Reference", None, "reference", {})]
    for k in (0, 8):
        for w in WEIGHTS:
            cases.append(Case(f"MPC24 k={k}", f"MPC24 k={k} W={w:g}", w, "market_mpc",
                              {"N": 96, "T_max": 60.0 + k, "W": w}))
    rows = sweep.execute(cases, ["winter", "summer"], a.output, seed=a.seed, workers=a.workers,
                         weather=a.weather)
    sweep.write_summary(rows, a.output)
    print((__import__("pathlib").Path(a.output) / "summary.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
