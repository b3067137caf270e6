# SPDX-License-Identifier: BSD-3-Clause
"""The case study over many occupant seeds, both periods and both weather sets, timed.

    python bench/seed_sweep.py --output DIR [--seeds 0-9] [--weathers synthetic,FILE.mos]
                               [--periods winter,summer] [--delta-ts 2,4,6,8,10] [--ks 0,2,4,6,8]
                               [--strategies FAMILIES] [--only LABELS] [--workers N] [--docs]

The 10-seed benchmark of the README is ``python bench/seed_sweep.py --output DIR --workers 2``
(21 strategies x 2 periods x 10 seeds x 2 weather sets = 840 runs); ``--seeds 0-2 --only
"Reference,MPC24 k=0"`` and the like run a part of it.  Runs are keyed and reused, so a second
call with the same DIR only does what is missing (and its times then cover only that).

In two timed phases:

1. **prepare**, every weather set at once: each seed's scenarios (both periods, spanning the
   4-day warm-up), the PV sizing they need (the plant's yearly use, cached per seed and weather
   content in ~/.cache/pyctrl/sizing or $PYCTRL_CACHE_DIR/sizing; a changed plant library or
   profile generator changes its key, and then the sizing is computed again) and the MPC's
   identification (a 7-day reference run and the LM fit per seed and period, cached with the
   scenarios): one job per (weather set, seed) in one pool of ``--workers`` processes;
2. **runs**, each weather set in turn: ``pyctrl neighborhood sweep --seeds ...`` (the same
   :func:`pyctrl.neighborhood.sweep.execute`), which finds the scenarios and fits ready, into
   DIR/<weather>/: one process per run, ``--workers`` at a time, the longest (the MPC's) first.

For each weather set it then writes summary.csv (every run), stats.md / stats.csv (each strategy's mean and
95 % t-interval over seeds, identical runs merged), claims.csv (the paper's claims on paired
differences) and loss_benefit_<period>.png.  DIR/bench.json holds the wall and CPU time (user + system,
this process and its children) of the whole, of the prepare phase and of each set's runs, and
per set and strategy family the number of runs and the sum of their simulation wall times (the
plant with the controller in its exchange, metrics.json's wall_s); the totals are printed at
the end.  ``python bench/sweep_run_split.py`` splits one run of each strategy further.

``--docs`` also writes docs/case_study_<weather>.md (synthetic, uccle) and the plots into
docs/img/loss_benefit_<period>[_uccle].png, the files the README's case-study section shows.
The default Uccle file is ../shared/data/weather/BEL_VLG_Uccle.064470_TMYx.2007-2021.mos
next to the repository; it is skipped with a message when absent.
"""
import argparse
import json
import os
import resource
import shutil
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))

UCCLE = ROOT.parent / "shared" / "data" / "weather" / "BEL_VLG_Uccle.064470_TMYx.2007-2021.mos"


def _numbers(text):
    return tuple(float(v) for v in text.split(",") if v.strip())


def _name(weather):
    return "synthetic" if weather == "synthetic" else ("uccle" if "uccle" in Path(weather).name.lower()
                                                       else Path(weather).stem)


def _cpu_children():
    r = resource.getrusage(resource.RUSAGE_CHILDREN)
    return r.ru_utime + r.ru_stime


def _cpu_self():
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def _pm(m, h):
    if m is None:
        return ""
    return f"{100 * m:+.2f}" + ("" if h is None else f" ± {100 * h:.2f}")


def _results_markdown(tables, seeds):
    """DIR/results.md: the net saving of every strategy (mean ± 95 % half-width over seeds) per
    weather set and period in one table, then every claim's verdict: what the README shows."""
    cols = [(name, period) for name, (summary, _) in tables.items()
            for period in dict.fromkeys(e["period"] for e in summary)]
    labels = list(dict.fromkeys(e["label"] for summary, _ in tables.values() for e in summary if not e["reference"]))
    lines = [f"Net saving y - x, % of the reference's use, mean ± half-width of the 95 % t-interval over "
             f"{len(seeds)} seeds:", "",
             "| strategy | " + " | ".join(f"{p}, {n}" for n, p in cols) + " |", "|---" * (len(cols) + 1) + "|"]
    for lab in labels:
        cells = []
        for n, p in cols:
            e = next((e for e in tables[n][0] if e["period"] == p and e["label"] == lab), None)
            cells.append("" if e is None else _pm(e["net"], e["net_half"]))
        lines.append(f"| {lab} | " + " | ".join(cells) + " |")
    lines += ["", "| claim | weather | period | compared | mean [95 % interval] | verdict |",
              "|---|---|---|---|---|---|"]
    for n, (_, claim_rows) in tables.items():
        for c in claim_rows:
            iv = "" if c["mean"] is None else f"{c['mean']:+.2f}" + (
                "" if c["lo"] is None else f" [{c['lo']:+.2f}, {c['hi']:+.2f}]")
            lines.append(f"| {c['claim']} | {n} | {c['period']} | {c['compared']} | {iv} {c['unit']} | "
                         f"**{c['verdict']}** |")
    return "\n".join(lines) + "\n"


def _prepare_job(job):
    seed, periods, root, weather, identify = job
    from pyctrl.neighborhood import sweep

    sweep._prepare_seed(seed, periods, root, weather, identify)
    return job


def _prepare(cases, periods, seeds, sets, workers):
    """The prepare phase of every weather set at once, as :func:`sweep.execute` would do it
    before its runs (the same folders and caches, so that execute then finds everything made):
    one job per (weather set, seed), ``workers`` processes, so that the two sets share one
    pool and one barrier instead of two.  ``sets``: [(folder, weather)].  Returns "N scenarios,
    M fits"."""
    import concurrent.futures as cf
    import contextlib
    import multiprocessing as mp

    from pyctrl.neighborhood import run as nbh_run, sweep

    identify = [p for p in periods if any(nbh_run.identifies(c.target) for c in cases)]
    jobs = []
    for folder, weather in sets:
        sweep.check_output_dir(folder)
        wanted = None if weather == "synthetic" else str(Path(weather).resolve())
        jobs += [(s, list(periods), str(folder.resolve() / "scenarios"), wanted, identify) for s in seeds]
    with contextlib.ExitStack() as locks:
        for folder, _ in sets:
            locks.enter_context(sweep.hold(folder.resolve()))
        n = min(workers or os.cpu_count() or 1, len(jobs))
        if n <= 1:
            for job in jobs:
                _prepare_job(job)
        else:
            ex = cf.ProcessPoolExecutor(max_workers=n, mp_context=mp.get_context("fork"))
            try:
                for f in cf.as_completed([ex.submit(_prepare_job, job) for job in jobs]):
                    f.result()
            except BaseException:
                for proc in list((getattr(ex, "_processes", None) or {}).values()):  # none outlives a stop
                    with contextlib.suppress(Exception):
                        proc.kill()
                ex.shutdown(wait=False, cancel_futures=True)
                raise
            ex.shutdown()
    return f"{len(jobs) * len(periods)} scenarios, {len(jobs) * len(identify)} fits"


def _families(rows):
    """Per strategy family: runs and the sum of their simulation wall times (s)."""
    fam = {}
    for r in rows:
        f = fam.setdefault(r.get("strategy", "?"), {"runs": 0, "ok": 0, "simulate_wall_s": 0.0})
        f["runs"] += 1
        if r.get("status") == "ok" and isinstance(r.get("wall_s"), (int, float)):
            f["ok"] += 1
            f["simulate_wall_s"] += float(r["wall_s"])
    return fam


def _integrator_counters(folder):
    """Sums of the integrator's counters (run.json "stats") over every finished run under
    folder: steps, rejected steps, right-hand-side evaluations, events, controller exchanges,
    and the integrators used."""
    total = {"runs": 0, "steps": 0, "rejected_steps": 0, "rhs_evals": 0, "events": 0, "exchanges": 0,
             "integrators": []}
    for path in sorted(Path(folder).glob("**/run.json")):
        try:
            stats = json.loads(path.read_text()).get("stats") or {}
        except (OSError, ValueError):
            continue
        total["runs"] += 1
        for k in ("steps", "rejected_steps", "rhs_evals", "events", "exchanges"):
            total[k] += int(stats.get(k) or 0)
        if stats.get("integrator") and stats["integrator"] not in total["integrators"]:
            total["integrators"].append(stats["integrator"])
    return total


def main(argv=None):
    from pyctrl.errors import PyctrlError
    from pyctrl.neighborhood import plots, stats, sweep
    from pyctrl.neighborhood.run import DEFAULT_WARMUP_DAYS

    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--output", "-o", required=True, metavar="DIR")
    ap.add_argument("--seeds", default="0-9", help="seed list or ranges (default 0-9)")
    ap.add_argument("--weathers", default=None,
                    help="comma-separated: synthetic and/or weather files (default: synthetic and the Uccle .mos)")
    ap.add_argument("--periods", default="winter,summer")
    ap.add_argument("--delta-ts", default="2,4,6,8,10", help="Clock_DHW and VGrid_var delta T (K)")
    ap.add_argument("--ks", default="0,2,4,6,8", help="MPC upper comfort bound 60 + k")
    ap.add_argument("--strategies", default=None,
                    help="families to keep (reference,clock_dhw,vgrid_var,mpc12,mpc24; default all)")
    ap.add_argument("--only", default=None, metavar="LABELS",
                    help='comma-separated case labels to keep, e.g. "Reference,VGrid_var dT=4,MPC24 k=0"')
    ap.add_argument("--workers", type=int, default=None, help="worker processes (default one per core)")
    ap.add_argument("--docs", action="store_true", help="write docs/case_study_*.md and docs/img/loss_benefit_*.png")
    args = ap.parse_args(argv)

    try:
        seeds = stats.parse_seeds(args.seeds)
    except PyctrlError as e:
        print(f"seed_sweep: {e}", file=sys.stderr)
        return 2
    weathers = [w.strip() for w in args.weathers.split(",")] if args.weathers else ["synthetic", str(UCCLE)]
    kept = []
    for w in weathers:
        if w != "synthetic" and not Path(w).is_file():
            print(f"seed_sweep: weather file {w} not found; that set is skipped", file=sys.stderr)
            continue
        kept.append(w)
    cases = sweep.default_cases(_numbers(args.delta_ts), _numbers(args.ks))
    if args.strategies:
        fams = {s.strip().lower() for s in args.strategies.split(",")}
        cases = [c for c in cases if c.strategy.lower() in fams]
    if args.only:
        keep = [x.strip() for x in args.only.split(",") if x.strip()]
        unknown = [k for k in keep if k not in {c.label for c in cases}]
        if unknown:
            print(f"seed_sweep: --only names no case {', '.join(map(repr, unknown))}", file=sys.stderr)
            return 2
        cases = [c for c in cases if c.label in keep]
    periods = [p.strip() for p in args.periods.split(",") if p.strip()]
    out = Path(args.output)
    out.mkdir(parents=True, exist_ok=True)
    report = {"seeds": seeds, "periods": periods, "cases": [c.label for c in cases], "workers": args.workers,
              "cores": os.cpu_count(), "sets": {}}
    t_all, cpu_all = time.perf_counter(), _cpu_children() + _cpu_self()
    status = 0
    tables = {}
    print(f"seed_sweep: preparing {len(kept)} weather set(s) x {len(seeds)} seeds x {len(periods)} periods "
          "(scenarios, PV sizing, MPC identification)", flush=True)
    try:
        prep = _prepare(cases, periods, seeds, [(out / _name(w), w) for w in kept], args.workers)
    except KeyboardInterrupt:
        print("seed_sweep: stopped while preparing", file=sys.stderr)
        return 130
    t_prep, c_prep = time.perf_counter() - t_all, _cpu_children() + _cpu_self() - cpu_all
    report["prepare"] = {"wall_s": t_prep, "cpu_s": c_prep, "what": prep}
    print(f"seed_sweep: prepared {prep} in {t_prep:.0f} s wall, {c_prep:.0f} s CPU", flush=True)
    for w in kept:
        name = _name(w)
        folder = out / name
        t0, c0 = time.perf_counter(), _cpu_children() + _cpu_self()
        print(f"seed_sweep: {name}: {len(cases)} strategies x {len(periods)} periods x {len(seeds)} seeds "
              f"= {len(cases) * len(periods) * len(seeds)} runs", flush=True)
        try:
            rows = sweep.execute(cases, periods, folder, seeds=seeds, workers=args.workers, progress=False,
                                 weather=None if w == "synthetic" else w)
        except sweep.SweepInterrupted as e:
            sweep.write_summary(e.rows, folder)
            print(f"seed_sweep: stopped by {e}; finished runs kept in {folder}", file=sys.stderr)
            return 128 + e.signum
        wall, cpu = time.perf_counter() - t0, _cpu_children() + _cpu_self() - c0
        sweep.write_summary(rows, folder)
        summary, claim_rows = stats.write_stats(rows, folder, seeds)
        tables[name] = (summary, claim_rows)
        pngs = plots.plot_loss_benefit_stats(summary, folder, seeds)
        failed = [r for r in rows if r.get("status") != "ok"]
        status = status or (1 if failed else 0)
        report["sets"][name] = {"weather": w, "runs": len(rows), "failed": len(failed), "wall_s": wall,
                                "cpu_s": cpu, "families": _families(rows), "integrator": _integrator_counters(folder)}
        print(f"seed_sweep: {name}: {len(rows)} runs ({len(failed)} failed) in {wall:.0f} s wall, {cpu:.0f} s CPU",
              flush=True)
        if args.docs:
            suffix = "" if name == "synthetic" else f"_{name}"
            img = ROOT / "docs" / "img"
            img.mkdir(parents=True, exist_ok=True)
            for p in pngs:
                shutil.copyfile(p, img / f"{p.stem}{suffix}.png")
            head = (f"# Case study over {len(seeds)} seeds, {name} weather\n\n"
                    f"Made by `python bench/seed_sweep.py --seeds {args.seeds} --weathers {w if name == 'synthetic' else Path(w).name}"
                    f" --delta-ts {args.delta_ts} --ks {args.ks}" + (f" --only '{args.only}'" if args.only else "")
                    + f"` ({len(rows)} runs, {len(failed)} failed, {wall:.0f} s wall for the runs on "
                    f"{os.cpu_count()} cores after {t_prep:.0f} s preparing every set). Every run: {DEFAULT_WARMUP_DAYS} days of warm-up under the same "
                    "strategy, then the 3-day window; x is the use corrected for the stored-heat change "
                    "(README), PV sized on each seed's own plant.\n\n")
            (ROOT / "docs" / f"case_study_{name}.md").write_text(head + (folder / "stats.md").read_text())
    if tables:
        (out / "results.md").write_text(_results_markdown(tables, seeds))
    report["wall_s"] = time.perf_counter() - t_all
    report["cpu_s"] = _cpu_children() + _cpu_self() - cpu_all
    report["runs"] = {k: sum(st[k] for st in report["sets"].values()) for k in ("wall_s", "cpu_s")}
    (out / "bench.json").write_text(json.dumps(report, indent=2))
    print(f"seed_sweep: all sets in {report['wall_s']:.0f} s wall ({report['wall_s'] / 60:.1f} min), "
          f"{report['cpu_s']:.0f} s CPU: prepare {t_prep:.0f} s wall / {c_prep:.0f} s CPU, runs (and statistics) "
          f"{report['runs']['wall_s']:.0f} s / {report['runs']['cpu_s']:.0f} s; {out / 'bench.json'}")
    return status


if __name__ == "__main__":
    sys.exit(main())
