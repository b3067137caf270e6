# SPDX-License-Identifier: BSD-3-Clause
"""Where one sweep run's time goes, per strategy: the split outside and inside the plant.

    python bench/sweep_run_split.py --output DIR [--period winter] [--seed 0] [--weather FILE]
                                    [--strategies reference,clock_dhw,vgrid_var,mpc12,mpc24]
                                    [--cold] [--json FILE] [--integrator auto|cvode|blocks]

Each strategy runs once as the sweep runs it (:func:`pyctrl.neighborhood.run.run_case`'s steps:
the 4-day warm-up and the 3-day window, the same scenario and the MPC's identified model), in
this process, one after another, with every step timed in wall and CPU time (user + system):

- **prepare**, once: the scenario (build with its PV sizing, then its reuse) and the MPC's
  identification (training scenario, 7-day reference run, LM fit; then its cached reuse).
  ``--cold`` points PYCTRL_CACHE_DIR at a fresh folder under DIR, so the PV sizing is computed
  rather than read from ~/.cache/pyctrl/sizing;
- **per run**: the simulation (the plant and the controller together), the controller's own
  CPU inside it (its ``exchange`` calls timed by the thread's CPU clock, which the plant's C
  code on the same thread does not reach), the metrics, and the time series and JSON files;
- **process start** of a sweep worker (``python -c`` importing the worker's modules) and of the
  MPC's imports (OSQP, SciPy), in fresh processes, 3 times each (the least is kept).

Prints a table and writes it as JSON (default DIR/split.json).  On a shared machine, the CPU
times are the figures to compare; the wall times include the waits for a core.
"""
import argparse
import json
import os
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))


def _cpu():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


class Timer:
    def __init__(self):
        self.rows = {}

    def __call__(self, name, f, *args, **kwargs):
        w, c = time.perf_counter(), _cpu()
        value = f(*args, **kwargs)
        self.rows[name] = {"wall_s": time.perf_counter() - w, "cpu_s": _cpu() - c}
        print(f"  {name:44s} {self.rows[name]['wall_s']:7.2f} s wall {self.rows[name]['cpu_s']:7.2f} s CPU",
              flush=True)
        return value


def _fresh_process(code, times=3):
    """Least wall and CPU (user + system) of ``python -c code`` over ``times`` starts."""
    best = None
    for _ in range(times):
        before = resource.getrusage(resource.RUSAGE_CHILDREN)
        w = time.perf_counter()
        subprocess.run([sys.executable, "-c", code], check=True, env=dict(os.environ))
        wall = time.perf_counter() - w
        after = resource.getrusage(resource.RUSAGE_CHILDREN)
        cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
        best = (wall, cpu) if best is None else (min(best[0], wall), min(best[1], cpu))
    return {"wall_s": best[0], "cpu_s": best[1]}


def _timed_exchange(cls, box):
    """Wrap ``cls.exchange`` so that box["cpu_s"] adds the thread CPU time of every call."""
    inner = cls.exchange

    def exchange(self, t, u):
        c = time.thread_time()
        try:
            return inner(self, t, u)
        finally:
            box["cpu_s"] += time.thread_time() - c
            box["calls"] += 1

    cls.exchange = exchange
    return inner


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--output", required=True, metavar="DIR")
    ap.add_argument("--period", default="winter")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--weather", default=None)
    ap.add_argument("--strategies", default="reference,clock_dhw,vgrid_var,mpc12,mpc24")
    ap.add_argument("--cold", action="store_true", help="compute the PV sizing (a fresh PYCTRL_CACHE_DIR under DIR)")
    ap.add_argument("--json", default=None, help="where to write the table (default DIR/split.json)")
    ap.add_argument("--integrator", default="auto", choices=("auto", "cvode", "blocks"),
                    help="pyctrl-sim's integrator of the runs (default auto: each dwelling on its own)")
    a = ap.parse_args(argv)
    out = Path(a.output).resolve()
    out.mkdir(parents=True, exist_ok=True)
    if a.cold:
        os.environ["PYCTRL_CACHE_DIR"] = tempfile.mkdtemp(prefix="cache-", dir=out)

    import numpy as np

    from pyctrl import _atomic
    from pyctrl.neighborhood import metrics as M
    from pyctrl.neighborhood import run as R
    from pyctrl.neighborhood import sweep as S
    from pyctrl.neighborhood.scenario import read_scenario
    from pyctrl.simulate import simulate
    from pyctrl.targets import resolve

    weather = None if a.weather in (None, "synthetic") else str(Path(a.weather).resolve())
    report = {"integrator": a.integrator, "period": a.period, "seed": a.seed, "weather": weather or "synthetic", "cold": a.cold,
              "cores": os.cpu_count(), "load_1min_at_start": os.getloadavg()[0], "prepare": {}, "runs": {}}
    print(f"prepare (seed {a.seed}, {a.period}, {report['weather']}):", flush=True)
    tm = Timer()
    root = out / "scenarios"
    span = R.scenario_period(a.period)
    scen = tm("scenario: build (with PV sizing unless cached)", R.ensure_scenario, span, a.seed, root, weather)
    tm("scenario: reuse", R.ensure_scenario, span, a.seed, root, weather)
    strategies = [s.strip() for s in a.strategies.split(",") if s.strip()]
    cases = {c.strategy.lower(): c for c in S.default_cases((4,), (0,))}
    unknown = [s for s in strategies if s not in cases]
    if unknown:
        print(f"sweep_run_split: unknown strategy {', '.join(unknown)}; known: {', '.join(cases)}", file=sys.stderr)
        return 2
    if any(R.identifies(cases[s].target) for s in strategies):
        tm("MPC identification (training run + LM fit)", R.identification_for, a.period, a.seed, scen, weather)
        tm("MPC identification: cached", R.identification_for, a.period, a.seed, scen, weather)
    report["prepare"] = tm.rows
    window = R.parse_period(a.period)
    meta = json.loads((scen / "scenario.json").read_text())
    for s in strategies:
        case = cases[s]
        resolved = R.controller_target(case.target)
        settings = dict(case.settings)
        box = {"cpu_s": 0.0, "calls": 0}
        cls = inner = None
        if not resolved.startswith("native:"):
            cls = resolve(resolved)
            if R._wants_scenario(resolved):
                settings["scenario"] = str(scen.resolve())
            inner = _timed_exchange(cls, box)
        if R.identifies(resolved):
            _, fitted = R.identification_for(a.period, a.seed, scen, weather)
            settings = {**fitted, "report": str(out / f"{s}_mpc.json"), "report_from": window.start, **settings}
        print(f"{case.label}:", flush=True)
        t = Timer()
        try:
            res = t("simulate (plant + controller)", simulate, "neighborhood", resolved, settings or None,
                    period=R.SAMPLE_PERIOD_S, stop_time=meta["stop"], start_time=meta["start"], rtol=1e-6,
                    params={"scenario": str(scen.resolve())}, integrator=a.integrator)
        finally:
            if cls is not None:
                cls.exchange = inner
        scenario = None if all(k in res for k in M.SCENARIO_FREE) else read_scenario(scen)
        m = t("metrics", M.compute, res, scenario, wall_s=t.rows["simulate (plant + controller)"]["wall_s"],
              window_start=window.start)

        def write():
            rows = M.window_rows(res["time"], window.start)
            _atomic.save_npz(out / f"{s}_timeseries.npz", names=np.array(list(res.names)), data=res.data[rows])
            _atomic.write_json(out / f"{s}_metrics.json", m)

        t("timeseries.npz + metrics.json", write)
        t.rows["integrator"] = dict(res.stats or {})
        t.rows["controller exchange (thread CPU)"] = {"cpu_s": box["cpu_s"], "calls": box["calls"]}
        print(f"  {'controller exchange (thread CPU)':44s} {'':14s} {box['cpu_s']:7.2f} s CPU "
              f"({box['calls']} calls)", flush=True)
        report["runs"][case.label] = t.rows
    print("process start:", flush=True)
    report["process"] = {
        "worker start (python -c, sweep and run modules)": _fresh_process(
            "import pyctrl.neighborhood.sweep, pyctrl.neighborhood.run, pyctrl.simulate"),
        "worker start + MarketMPC imports": _fresh_process(
            "import pyctrl.neighborhood.sweep, pyctrl.neighborhood.run, pyctrl.simulate, "
            "pyctrl.controllers.market_mpc"),
    }
    for k, v in report["process"].items():
        print(f"  {k:44s} {v['wall_s']:7.2f} s wall {v['cpu_s']:7.2f} s CPU", flush=True)
    path = Path(a.json) if a.json else out / "split.json"
    path.write_text(json.dumps(report, indent=2))
    print(f"wrote {path}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
