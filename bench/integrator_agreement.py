# SPDX-License-Identifier: BSD-3-Clause
"""Do the neighbourhood's results depend on the integrator?  Every metric and every switching
instant of case-study runs under pyctrl-sim's two integrators, on one monthly 3-day window of
each month:

  blocks        each dwelling on its own (explicit Dormand-Prince 5(4)), at the default rtol;
                the integrator of every run since it came in;
  cvode         CVODE over the whole plant at the default rtol: the plant as it was before;
  cvode-tight   CVODE over the whole plant at a tight rtol (default 1e-9): the converged
                solution both are measured against.

For each strategy and window it reports, per metric, |a - b| / |b| between the pairs, how many
switchings of the DHW commands (dhw_cmd[k] changing between two samples) of one run have a
switching in the same direction and dwelling within one sample in the other, and the energy
account's residual of every run.  The figures go to a JSON file and a Markdown table.

Usage: python bench/integrator_agreement.py [--months 1-12] [--days 3] [--warmup-days 4]
       [--seed 0] [--weather uccle] [--strategies reference,clock_dhw:6,vgrid_var:6,mpc24:4]
       [--tight-rtol 1e-9] [--jobs 2] [--out DIR] [--json OUT.json] [--markdown OUT.md]
"""
import argparse
import calendar
import concurrent.futures as cf
import json
import os
import resource
import sys
import time
from pathlib import Path

from pyctrl.neighborhood import agreement
from pyctrl.neighborhood import run as nbh_run
from pyctrl.weather import resolve as resolve_weather

#: The integrators compared: name -> (pyctrl-sim integrator, rtol or None for the default).
VARIANTS = {"blocks": ("blocks", None), "cvode": ("cvode", None), "cvode-tight": ("cvode", "tight")}
#: Strategy names accepted by --strategies: name -> (target, settings from the number after ':').
STRATEGIES = {
    "reference": lambda v: ("reference", {}),
    "clock_dhw": lambda v: ("clock_dhw", {"delta_T": float(v)}),
    "vgrid_var": lambda v: ("vgrid_var", {"delta_T": float(v)}),
    "mpc12": lambda v: ("market_mpc", {"N": 48, "T_max": 60.0 + float(v)}),
    "mpc24": lambda v: ("market_mpc", {"N": 96, "T_max": 60.0 + float(v)}),
}


def parse_strategies(text):
    out = []
    for item in text.split(","):
        name, _, value = item.strip().partition(":")
        if name not in STRATEGIES:
            raise SystemExit(f"integrator_agreement: unknown strategy {name!r} (one of {', '.join(STRATEGIES)})")
        target, settings = STRATEGIES[name](value or 0)
        out.append((item.strip(), target, settings))
    return out


def parse_months(text):
    lo, _, hi = text.partition("-")
    months = list(range(int(lo), int(hi or lo) + 1))
    if not months or months[0] < 1 or months[-1] > 12:
        raise SystemExit(f"integrator_agreement: --months {text!r} is not within 1-12")
    return months


def window_of(month, days):
    """Days 11 .. 11 + days of the month in the typical year (room for a warm-up before)."""
    last = min(11 + days, calendar.monthrange(2011, month)[1] + 1)
    return f"2011-{month:02d}-11:2011-{month:02d}-{last:02d}"


def _cpu_since(c0):
    c1 = resource.getrusage(resource.RUSAGE_SELF)
    return (c1.ru_utime + c1.ru_stime) - (c0.ru_utime + c0.ru_stime)


def _finished(d, identity):
    """(metrics, wall_s, cpu_s) of a run this bench finished in d with this identity, else None
    (so that an interrupted call, called again, redoes only what is missing)."""
    try:
        run = json.loads((d / "run.json").read_text())
        metrics = json.loads((d / "metrics.json").read_text())
    except (OSError, ValueError):
        return None
    if run.get("key") != nbh_run.run_key(identity):
        return None
    try:
        times = json.loads((d / "bench_times.json").read_text())
    except (OSError, ValueError):  # finished before this bench timed its runs: the simulation's wall only
        times = {"wall_s": metrics.get("wall_s"), "cpu_s": None}
    return metrics, times["wall_s"], times["cpu_s"]


def one_window(job):
    """All variants of all strategies on one window (one process: its scenario is made once)."""
    month, period, strategies, a = job
    out = []
    scen = Path(a["out"]) / f"m{month:02d}" / "scenario"
    for label, target, settings in strategies:
        runs = {}
        for variant, (integrator, rtol) in VARIANTS.items():
            rtol = a["tight_rtol"] if rtol == "tight" else 1e-6
            d = Path(a["out"]) / f"m{month:02d}" / f"{label.replace(':', '_')}-{variant}"
            identity = nbh_run.run_identity(target, settings, period, a["seed"], resolve_weather(a["weather"]), rtol=rtol,
                                            warmup_days=a["warmup_days"], integrator=integrator)
            done = _finished(d, identity)
            c0 = resource.getrusage(resource.RUSAGE_SELF)
            t0 = time.perf_counter()
            if done is None:
                m = nbh_run.run_case(target, settings, period, d, seed=a["seed"], scenario_dir=scen,
                                     weather=a["weather"], warmup_days=a["warmup_days"], rtol=rtol,
                                     integrator=integrator, identity=identity)
                wall, cpu = time.perf_counter() - t0, _cpu_since(c0)
            else:  # a finished run of this very identity, from an earlier call: its own times
                m, wall, cpu = done
            stats = json.loads((d / "run.json").read_text())["stats"]
            if done is None:
                (d / "bench_times.json").write_text(json.dumps({"wall_s": wall, "cpu_s": cpu}))
            runs[variant] = {"metrics": m, "dir": str(d), "wall_s": wall, "cpu_s": cpu, "reused": done is not None,
                             "stats": stats, "switchings": agreement.switchings(nbh_run.load_timeseries(d))}
        out.append(compare(month, period, label, runs))
        print(json.dumps({k: out[-1][k] for k in ("month", "strategy", "worst")}), file=sys.stderr, flush=True)
    return out


def compare(month, period, label, runs):
    pairs = {"blocks~cvode": ("blocks", "cvode"), "blocks~tight": ("blocks", "cvode-tight"),
             "cvode~tight": ("cvode", "cvode-tight")}
    row = {"month": month, "period": period, "strategy": label, "pairs": {}, "runs": {}}
    for name, (x, y) in pairs.items():
        diffs = agreement.relative_differences(runs[x]["metrics"], runs[y]["metrics"])
        worst = max(diffs, key=lambda k: diffs[k]) if diffs else None
        sx, sy = runs[x]["switchings"], runs[y]["switchings"]
        row["pairs"][name] = {"rel_diff": diffs, "worst_metric": worst,
                              "worst_rel_diff": diffs[worst] if worst else None,
                              "switchings": len(sx), "matched_within_one_sample": agreement.matched(sx, sy)}
    for v, r in runs.items():
        m = r["metrics"]
        row["runs"][v] = {"wall_s": r["wall_s"], "cpu_s": r["cpu_s"], "stats": r["stats"],
                          "energy_account_residual_kwh": m.get("energy_account_residual_kwh"),
                          "heat_in_kwh": m.get("heat_in_kwh")}
    row["worst"] = {n: (p["worst_metric"], p["worst_rel_diff"]) for n, p in row["pairs"].items()}
    return row


def markdown(rows, a):
    lines = [f"Seed {a['seed']}, weather {a['weather']}, {a['days']}-day windows from the 11th of each month after "
             f"a {a['warmup_days']}-day warm-up; rtol 1e-6 (cvode-tight: {a['tight_rtol']:g}).", "",
             "| month | strategy | worst blocks~cvode | worst blocks~tight | worst cvode~tight | switchings matched "
             "blocks~cvode | blocks~tight | CPU s blocks / cvode / tight | account residual, kWh (blocks) |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        p = r["pairs"]

        def w(name):
            m, v = r["worst"][name]
            return f"{v:.1e} ({m})" if m else "-"

        def s(name):
            return f"{p[name]['matched_within_one_sample']}/{p[name]['switchings']}"

        cpu = " / ".join("-" if r["runs"][v]["cpu_s"] is None else f"{r['runs'][v]['cpu_s']:.1f}" for v in VARIANTS)
        lines.append(f"| {r['month']} | {r['strategy']} | {w('blocks~cvode')} | {w('blocks~tight')} | "
                     f"{w('cvode~tight')} | {s('blocks~cvode')} | {s('blocks~tight')} | {cpu} | "
                     f"{r['runs']['blocks']['energy_account_residual_kwh']:.2e} |")
    tot = {n: (sum(r["pairs"][n]["matched_within_one_sample"] for r in rows),
               sum(r["pairs"][n]["switchings"] for r in rows)) for n in rows[0]["pairs"]} if rows else {}
    lines += ["", "Switchings matched within one sample, all windows: " +
              ", ".join(f"{n} {m}/{t} ({100.0 * m / t:.2f} %)" if t else f"{n} -" for n, (m, t) in tot.items())]
    return "\n".join(lines) + "\n"


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--months", default="1-12")
    ap.add_argument("--days", type=int, default=3)
    ap.add_argument("--warmup-days", type=int, default=nbh_run.DEFAULT_WARMUP_DAYS)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--weather", default="uccle")
    ap.add_argument("--strategies", default="reference,clock_dhw:6,vgrid_var:6,mpc24:4")
    ap.add_argument("--tight-rtol", type=float, default=1e-9)
    ap.add_argument("--jobs", type=int, default=min(2, os.cpu_count() or 1))
    ap.add_argument("--out", default="out/integrator_agreement")
    ap.add_argument("--json", default=None)
    ap.add_argument("--markdown", default=None)
    args = ap.parse_args(argv)
    a = {"seed": args.seed, "weather": args.weather, "warmup_days": args.warmup_days, "days": args.days,
         "tight_rtol": args.tight_rtol, "out": args.out}
    strategies = parse_strategies(args.strategies)
    jobs = [(m, window_of(m, args.days), strategies, a) for m in parse_months(args.months)]
    t0 = time.perf_counter()
    rows = []
    with cf.ProcessPoolExecutor(max_workers=max(1, args.jobs)) as pool:
        for part in pool.map(one_window, jobs):
            rows.extend(part)
    report = {"settings": a, "wall_s": time.perf_counter() - t0, "load_average_1min": os.getloadavg()[0],
              "rows": rows}
    text = markdown(rows, a)
    print(text)
    if args.json:
        Path(args.json).write_text(json.dumps(report, indent=1) + "\n", encoding="utf-8")
    if args.markdown:
        Path(args.markdown).write_text(text, encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
