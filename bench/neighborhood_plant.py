# SPDX-License-Identifier: BSD-3-Clause
"""Wall time of the neighbourhood plant: 3 simulated days under the reference control
(goal: at most 10 s), and how the cost grows with the number of dwellings.

The plant is one 33-dwelling feeder; 99 and 330 dwellings are 3 and 10 feeders, each its own
simulation with its own occupants (seeds 0..9), run one after the other in this process and,
separately, spread over a process pool of every core.  The scenarios are made first and not
timed.

Usage: python bench/neighborhood_plant.py [--period winter] [--feeders 1,3,10] [--native-only]
"""
import argparse
import concurrent.futures as cf
import json
import multiprocessing
import os
import sys
import tempfile
import time
from pathlib import Path

from pyctrl.neighborhood import run as nbh_run
from pyctrl.neighborhood.scenario import read_scenario
from pyctrl.simulate import simulate


def one(scenario_dir, controller):
    meta = read_scenario(scenario_dir).meta
    t0 = time.perf_counter()
    simulate("neighborhood", controller, None, period=60.0, start_time=meta["start"], stop_time=meta["stop"],
             params={"scenario": str(scenario_dir)})
    return time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--period", default="winter")
    ap.add_argument("--feeders", default="1,3,10")
    ap.add_argument("--native-only", action="store_true")
    a = ap.parse_args(argv)
    feeders = [int(x) for x in a.feeders.split(",")]
    report = {"period": a.period, "days": 3, "runs": {}}
    with tempfile.TemporaryDirectory() as tmp:
        scen = [nbh_run.ensure_scenario(a.period, seed, Path(tmp)) for seed in range(max(feeders))]
        controllers = ["native:dhw_reference"] + ([] if a.native_only else ["reference"])
        for ctrl in controllers:
            times = [one(scen[0], ctrl) for _ in range(3)]
            report["runs"][ctrl] = {"wall_s_best_of_3": min(times), "wall_s_all": times}
        scaling = []
        ctx = multiprocessing.get_context("spawn")
        for n in feeders:
            t0 = time.perf_counter()
            for s in scen[:n]:
                one(s, "native:dhw_reference")
            sequential = time.perf_counter() - t0
            t0 = time.perf_counter()
            with cf.ProcessPoolExecutor(max_workers=os.cpu_count(), mp_context=ctx) as pool:
                list(pool.map(one, scen[:n], ["native:dhw_reference"] * n))
            pooled = time.perf_counter() - t0
            scaling.append({"feeders": n, "dwellings": 33 * n, "sequential_s": sequential,
                            "pool_s": pooled, "pool_workers": os.cpu_count()})
        report["scaling"] = scaling
    print(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
