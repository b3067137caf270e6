# SPDX-License-Identifier: BSD-3-Clause
"""Median time of one MarketMPC control step (goal: <= 5 ms for N = 96, less for N = 48).

A control step is one exchange at an MPC instant: the bids of the 33 device
agents, the update of the QP's vectors from the predictions, the OSQP solve
(warm-started), the clearing of the market and the 33 commands.  The
scenario is synthetic (a clear-sky-like PV bell, constant household load) so
the benchmark runs without the scenario generator; tank temperatures follow
a crude plant so that the bounds P_m, P_M and the active constraints change
from step to step as they would in a run.  Also reported: the exchanges
between two plans (the device agents reacting to their own tanks), the OSQP
iterations per plan and the fallbacks.  The model and power map are those
identified on the synthetic winter week before the study period (seed 0,
pyctrl.neighborhood.identification), given as settings so that the
benchmark needs no plant run.

    python bench/mpc_step.py [--steps 300]
"""
import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "python"))

from pyctrl.controllers.market_mpc import MarketMPC  # noqa: E402
from pyctrl.mpc import write_scenario  # noqa: E402
from pyctrl.neighborhood.interface import N_DWELLINGS, pack_measurements  # noqa: E402

START = 76 * 86400.0
#: identify_plant("winter", 0): a, c of (2) and the DHW power map (b0, b_T_out, b_T_bottom, b_T_top).
FITTED = {"a": -7.313e-4, "c": 8.522e-6, "p_dhw": [109.7, -25.17, 15.43, 10.94]}


def make_scenario(d, days):
    rows = days * 1440
    t = START + 60.0 * np.arange(rows)
    tod = (t % 86400) / 3600
    pv = np.maximum(0.0, np.sin(np.pi * (tod - 7) / 12))[:, None] * np.full((1, N_DWELLINGS), 3500.0)
    load = 350.0 + 250.0 * np.random.default_rng(1).random((rows, N_DWELLINGS))
    return write_scenario(Path(d) / "scen", START, 6 + 4 * np.sin(2 * np.pi * (tod - 9) / 24), load, pv)


def bench(scen, N, steps):
    c = MarketMPC(scenario=str(scen), N=N, **FITTED)
    rng = np.random.default_rng(0)
    T = rng.uniform(53.0, 58.0, N_DWELLINGS)
    plan_times, hold_times = [], []
    t = START
    for _ in range(steps):
        for k in range(15):
            u = pack_measurements(N_DWELLINGS, time=t, T_out=6.0, T_top=T, T_bottom=T - 12.0)
            t0 = time.perf_counter()
            y = c.exchange(t, u)
            dt = time.perf_counter() - t0
            (plan_times if k == 0 else hold_times).append(dt)
            # crude plant: draws cool, charging heats (K per minute)
            T = T - 0.012 - 0.05 * (rng.random(N_DWELLINGS) < 0.01) + 0.035 * np.asarray(y)
            t += 60.0
    return c, plan_times, hold_times


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=300, help="MPC steps per horizon (default 300)")
    args = ap.parse_args()
    with tempfile.TemporaryDirectory() as d:
        scen = make_scenario(d, days=args.steps * 900 // 86400 + 3)
        for N in (96, 48):
            c, plan, hold = bench(scen, N, args.steps)
            ms = [1e3 * x for x in plan]
            print(f"N={N:3d}: control step median {statistics.median(ms):.3f} ms, "
                  f"p90 {np.percentile(ms, 90):.3f} ms, max {max(ms):.3f} ms over {len(ms)} steps; "
                  f"between plans median {1e6 * statistics.median(hold):.1f} us; "
                  f"OSQP iterations median {np.median(c.qp.stats['iterations']):.0f}, "
                  f"max {max(c.qp.stats['iterations'])}; "
                  f"fallbacks {c.stats['fallbacks']}/{c.stats['plans']}")


if __name__ == "__main__":
    main()
