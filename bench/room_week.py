# SPDX-License-Identifier: BSD-3-Clause
"""One week of the HysteresisRoom at a 60 s controller period: Python controller vs C controller.

Both run in this process through pyctrl.simulate (the same C loop and CVODE
settings), alternated, best of N.  The interpreter is already running, so
the difference is the per-exchange cost of the Python controller.  Also
times the pyctrl-sim command line, where the Python run pays the
interpreter's start-up once.

Usage: python bench/room_week.py [--period 60] [--repeat 7]
"""
import argparse
import json
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pyctrl
from pyctrl import _paths

CONTROLLERS = {"c": "native:hysteresis", "python": "pyctrl.controllers:Hysteresis"}


def in_process(controller, period):
    t0 = time.perf_counter()
    r = pyctrl.simulate("room", controller, {"low": 20, "high": 21}, period=period, stop_time=604800)
    return time.perf_counter() - t0, r


def cli(controller, period, out):
    t0 = time.perf_counter()
    subprocess.run([str(_paths.sim_executable()), "room", "--controller", controller, "--settings",
                    '{"low": 20, "high": 21}', "--period", str(period), "--stop-time", "604800",
                    "--output", str(out)], check=True)
    return time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--period", type=float, default=60.0)
    ap.add_argument("--repeat", type=int, default=7)
    a = ap.parse_args(argv)
    times = {k: [] for k in CONTROLLERS}
    cli_times = {k: [] for k in CONTROLLERS}
    results = {}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(a.repeat):
            for k, target in CONTROLLERS.items():
                dt, results[k] = in_process(target, a.period)
                times[k].append(dt)
                cli_times[k].append(cli(target, a.period, Path(tmp) / f"{k}.mat"))
    same = (results["c"].data == results["python"].data).all()
    report = {
        "model": "room", "period_s": a.period, "exchanges": int(604800 / a.period) + 1,
        "in_process_s": {k: min(v) for k, v in times.items()},
        "in_process_median_s": {k: statistics.median(v) for k, v in times.items()},
        "cli_s": {k: min(v) for k, v in cli_times.items()},
        "identical_results": bool(same),
    }
    report["python_over_c_in_process"] = report["in_process_s"]["python"] / report["in_process_s"]["c"]
    report["python_over_c_cli"] = report["cli_s"]["python"] / report["cli_s"]["c"]
    per_call = (report["in_process_s"]["python"] - report["in_process_s"]["c"]) / report["exchanges"]
    report["python_extra_us_per_exchange"] = per_call * 1e6
    print(json.dumps(report, indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
