# SPDX-License-Identifier: BSD-3-Clause
"""A long run of the 33-dwelling neighbourhood under the reference, in one process: how long
the scenario takes to build, write and read, how long the simulation takes, and the process's
peak resident memory (the goals: a year simulated in at most 60 s including the scenario, at most 400 MB
resident).

Each phase's peak is read from ``resource.getrusage`` (ru_maxrss, the process's high-water
mark so far), so the figure after the simulation is the peak of everything before it too.
Run a shorter horizon (``--days``) to see how memory and time grow with the length: the
scenario is written a month at a time and the plant reads a day of it at a time; a run of
more than 31 days keeps only the plant's sums and totals (29 columns of 60 s rows, 2 MB per
simulated day), from which its metrics are the same as from the full table.

Usage: python bench/neighborhood_year.py [--days 365] [--start 2011-01-01] [--weather FILE]
       [--warmup-days 0] [--json OUT.json] [--scenario-only] [--csv] [--integrator auto|cvode|blocks]
"""
import argparse
import datetime as dt
import json
import os
import resource
import sys
import tempfile
import time
from pathlib import Path

from pyctrl.neighborhood import run as nbh_run
from pyctrl.neighborhood import scenario as nbh_scenario
from pyctrl.neighborhood import sizing


def rss_mb():
    """Peak resident memory of this process so far, in MB (ru_maxrss is in KiB on Linux)."""
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def cpu_s():
    """CPU time of this process and its waited-for children so far (user + system), s: on a
    shared, loaded machine the wall time says more about the other jobs than about this one.
    The PV sizing runs its plant in forked helpers, hence the children."""
    total = 0.0
    for who in (resource.RUSAGE_SELF, resource.RUSAGE_CHILDREN):
        r = resource.getrusage(who)
        total += r.ru_utime + r.ru_stime
    return total


def period_of(start, days):
    first = dt.date.fromisoformat(start)
    last = first + dt.timedelta(days=days)
    if last.year > 2011 and (last.month, last.day) != (1, 1):
        raise SystemExit(f"neighborhood_year: {days} days from {start} run past the end of the typical year")
    return f"{first.isoformat()}:{last.isoformat()}"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--days", type=int, default=365)
    ap.add_argument("--start", default="2011-01-01")
    ap.add_argument("--weather", default=None, help="EPW or .mos file (default: the synthetic year)")
    ap.add_argument("--warmup-days", type=int, default=0,
                    help="warm-up before the window (default 0: a year from 1 January has no room for one)")
    ap.add_argument("--json", default=None, help="also write the figures there")
    ap.add_argument("--integrator", default="auto", choices=("auto", "cvode", "blocks"),
                    help="pyctrl-sim's integrator for the run (default auto: each dwelling on its own)")
    ap.add_argument("--scenario-only", action="store_true",
                    help="build and write the scenario, but do not simulate it")
    ap.add_argument("--csv", action="store_true", default=None,
                    help="also write profiles.csv (the default does for periods up to 31 days only)")
    a = ap.parse_args(argv)
    window = period_of(a.start, a.days)
    report = {"window": window, "days": a.days, "warmup_days": a.warmup_days,
              "weather": a.weather or "synthetic", "rss_mb_at_start": rss_mb()}
    with tempfile.TemporaryDirectory() as tmp:
        span = nbh_run.scenario_period(window, a.warmup_days)
        # The occupants' year and the PV profile (Context) are built for any window; the
        # plant-based PV sizing comes from its cache (built once per seed and weather).
        # The occupants' year, the PV profile and the plant-based PV sizing are made once per
        # seed and weather (the sizing is cached on disk): timed apart from the scenario itself.
        t0, c0 = time.perf_counter(), cpu_s()
        ctx = nbh_scenario.Context(0, a.weather)
        use = sizing.yearly_use(ctx)
        report["context_and_sizing_s"] = time.perf_counter() - t0
        report["context_and_sizing_cpu_s"] = cpu_s() - c0
        report["sizing_was_cached"] = bool(getattr(use, "cached", False))
        t0, c0 = time.perf_counter(), cpu_s()
        # Rendered and written a chunk at a time (profiles.bin; profiles.csv only on request),
        # as every run writes its scenario.
        scen = nbh_scenario.write_scenario(Path(tmp) / "scenario", span, 0, a.weather, csv=a.csv, context=ctx)
        report["scenario_build_and_write_s"] = time.perf_counter() - t0
        report["scenario_build_and_write_cpu_s"] = cpu_s() - c0
        report["scenario_rows"], report["scenario_cols"] = scen.data.shape
        report["scenario_bin_mb"] = (Path(tmp) / "scenario" / "profiles.bin").stat().st_size / 1e6
        csv = Path(tmp) / "scenario" / "profiles.csv"
        report["scenario_csv_mb"] = csv.stat().st_size / 1e6 if csv.exists() else None
        del scen, ctx
        report["rss_mb_after_scenario"] = rss_mb()
        print(json.dumps(report), file=sys.stderr, flush=True)
        if a.scenario_only:
            print(json.dumps(report, indent=1))
            return 0
        t0, c0 = time.perf_counter(), cpu_s()
        m = nbh_run.run_case("reference", None, window, Path(tmp) / "run", seed=0,
                             scenario_dir=Path(tmp) / "scenario", weather=a.weather, warmup_days=a.warmup_days,
                             integrator=a.integrator)
        report["run_case_wall_s"] = time.perf_counter() - t0
        report["run_case_cpu_s"] = cpu_s() - c0
        report["simulation_wall_s"] = m["wall_s"]
        run = json.loads((Path(tmp) / "run" / "run.json").read_text())
        report["result_columns"] = run.get("columns")
        stats = run.get("stats") or {}
        report["integrator"] = stats.get("integrator")
        report["steps"] = stats.get("steps")
        report["rejected_steps"] = stats.get("rejected_steps")
        report["rhs_evals"] = stats.get("rhs_evals")
        report["events"] = stats.get("events")
        report["rss_mb_after_run"] = rss_mb()
        report["load_average_1min"] = os.getloadavg()[0]
        report["timeseries_npz_mb"] = (Path(tmp) / "run" / "timeseries.npz").stat().st_size / 1e6
        report["consumption_kwh"] = m["consumption_kwh"]
        report["stored_heat_change_kwh"] = m.get("stored_heat_change_kwh")
    print(json.dumps(report, indent=1))
    if a.json:
        Path(a.json).write_text(json.dumps(report, indent=1) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
