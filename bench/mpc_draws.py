# SPDX-License-Identifier: BSD-3-Clause
"""Does the draw variant of MarketMPC close the gap to VGrid_var?  Paired over seeds.

    python bench/mpc_draws.py --output DIR [--seeds 0-2] [--periods winter] [--weather FILE]
                              [--delta-t 4] [--k 0] [--workers N]

The labelled variant (beyond the paper): MarketMPC with the predicted heat of the DHW draws as
a second disturbance of its aggregated model, theta[i+1] = (1 + a) theta[i] - a theta_out[i]
+ c u[i] + e d[i], with a, c, e and the power map fitted together by LM on each seed's own
reference week before the period (``identify_plant(..., draws=True)``).  Per seed and period
it runs, on the same scenario and through the sweep's :func:`pyctrl.neighborhood.sweep.execute`
(4-day warm-up, keyed and reused; the runs in DIR/<period>/, the scenarios and the model fits in
DIR/scenarios, where a multi-seed sweep into DIR keeps them too, so that
``--output`` the folder of ``bench/mpc_weight_scan.py --seeds ...`` reuses its scenarios, PV
sizings and fits):

- the reference (the normalisation of x and y),
- VGrid_var at ``--delta-t`` (default 4 K, the case study's choice),
- MPC24 at k (default 0) as the case study runs it (model without draws),
- "MPC24+draws" at the same k and W, with the draw model.

It then reports, with :func:`pyctrl.neighborhood.stats.paired_test` over the seeds, the mean
difference of the net saving y - x (in % of the reference's use) and its 95 % t-interval for
MPC24+draws - VGrid_var, MPC24 - VGrid_var and MPC24+draws - MPC24, with the verdict of
"greater than 0" (:func:`pyctrl.neighborhood.stats.verdict`), and the cold draws.  Writes
DIR/draws.csv (one row per seed and case), DIR/draws_paired.csv and DIR/draws.md.
"""
import argparse
import csv
import os
import resource
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))

from pyctrl.errors import PyctrlError  # noqa: E402
from pyctrl.neighborhood import run as nbh_run  # noqa: E402
from pyctrl.neighborhood import stats, sweep  # noqa: E402
from pyctrl.neighborhood.identification import identify_plant  # noqa: E402
from pyctrl.neighborhood.sweep import Case  # noqa: E402

DRAWS_LABEL = "MPC24+draws"
COMPARED = ((DRAWS_LABEL, "VGrid_var"), ("MPC24", "VGrid_var"), (DRAWS_LABEL, "MPC24"))


def _cpu():
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def _prepare(seed, periods, out, weather):
    """The draw model's fit of each period for one seed ({period: PlantFit}); the scenario and
    the training run live where the sweep of that seed finds them (its scenarios folder)."""
    fits = {}
    root = out / "scenarios"
    for p in periods:
        scen = nbh_run.ensure_scenario(nbh_run.scenario_period(p), seed, root, weather)
        fits[p] = identify_plant(p, seed, weather, draws=True, cache_dir=Path(scen) / "identification")
    return seed, fits


def cases_for(fit, delta_t, k):
    base = {"N": 96, "T_max": 60.0 + k}
    return [Case("Reference", "Reference", None, "reference", {}),
            Case("VGrid_var", "VGrid_var", delta_t, "vgrid_var", {"delta_T": delta_t}),
            Case("MPC24", "MPC24", k, "market_mpc", dict(base)),
            # The run layer adds its own fit (without draws) first; these settings replace it.
            Case("MPC24+draws", DRAWS_LABEL, k, "market_mpc", {**base, **fit.settings()})]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--output", required=True)
    ap.add_argument("--seeds", default="0-2", help="seed list or ranges (default 0-2)")
    ap.add_argument("--periods", default="winter")
    ap.add_argument("--weather", default=None, help="EPW or .mos file (default: the synthetic year)")
    ap.add_argument("--delta-t", type=float, default=4.0, help="VGrid_var's delta T, K (default 4)")
    ap.add_argument("--k", type=float, default=0.0, help="MPC upper comfort bound 60 + k (default 0)")
    ap.add_argument("--workers", type=int, default=None, help="worker processes (default one per core)")
    a = ap.parse_args(argv)
    try:
        seeds = stats.parse_seeds(a.seeds)
    except PyctrlError as e:
        print(f"mpc_draws: {e}", file=sys.stderr)
        return 2
    periods = [p.strip() for p in a.periods.split(",") if p.strip()]
    out = Path(a.output).resolve()
    weather = None if a.weather in (None, "synthetic") else str(Path(a.weather).resolve())
    t0, c0 = time.perf_counter(), _cpu()
    # The draw fits of every seed first, the seeds in parallel (scenario, PV sizing, training run).
    workers = a.workers or os.cpu_count() or 1
    if workers > 1 and len(seeds) > 1:
        import concurrent.futures as cf
        import multiprocessing as mp

        with cf.ProcessPoolExecutor(min(workers, len(seeds)), mp_context=mp.get_context("fork")) as ex:
            fits = dict(ex.map(_prepare, seeds, [periods] * len(seeds), [out] * len(seeds),
                               [weather] * len(seeds)))
    else:
        fits = dict(_prepare(s, periods, out, weather) for s in seeds)
    t_prep, c_prep = time.perf_counter() - t0, _cpu() - c0
    rows = []
    for s in seeds:
        for p in periods:
            f = fits[s][p]
            print(f"seed {s} {p}: draw model a={f.a:.4g} c={f.c:.4g} K/W e={f.e:.4g} K/W, R2={f.r2:.3f}, "
                  f"residual {f.resid_mean:+.4f} ± {f.resid_std:.4f} K", flush=True)
            try:
                # Each seed has its own fit, hence its own cases: one sweep per seed (and period).
                rows += sweep.execute(cases_for(f, a.delta_t, a.k), [p], out, seed=s,
                                      workers=a.workers, weather=weather, progress=False)
            except sweep.SweepInterrupted as e:
                print(f"mpc_draws: stopped by {e}; finished runs kept in {out}", file=sys.stderr)
                return 128 + e.signum
    wall, cpu = time.perf_counter() - t0, _cpu() - c0
    failed = [r for r in rows if r.get("status") != "ok"]
    cols = ("period", "seed", "label", "x", "y", "net", "dhw_cold_draws", "consumption_kwh", "ohmic_loss_kwh",
            "pv_curtailed_kwh", "mpc_fallbacks", "mpc_bias_mean_k", "mpc_delivered_over_cleared", "status")
    for r in rows:
        r["net"] = None if r.get("x") is None else r["y"] - r["x"]
    with (out / "draws.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=cols, extrasaction="ignore")
        w.writeheader()
        w.writerows(rows)
    table = stats.per_seed(rows)
    lines = [f"Net saving y - x, % of the reference's use, over seeds {a.seeds} "
             f"(VGrid_var dT={a.delta_t:g}, MPC24 k={a.k:g}):", "",
             "| period | case | mean ± 95 % half-width | cold draws (mean) | n |", "|---|---|---|---|---|"]
    for p in periods:
        for lab in ("Reference", "VGrid_var", "MPC24", DRAWS_LABEL):
            runs = table.get((p, lab), {})
            m, h, n = stats.t_interval([r["y"] - r["x"] for r in runs.values()])
            cd, _, _ = stats.t_interval([r.get("dhw_cold_draws") for r in runs.values()])
            cell = "" if m is None else f"{100 * m:+.2f}" + ("" if h is None else f" ± {100 * h:.2f}")
            lines.append(f"| {p} | {lab} | {cell} | {'' if cd is None else f'{cd:.1f}'} | {n} |")
    lines += ["", "Paired differences of the net saving (A - B), % of the reference's use:", "",
              "| period | A - B | mean [95 % interval] | p | A > B | seeds |", "|---|---|---|---|---|---|"]
    paired = []
    for p in periods:
        for A, B in COMPARED:
            na = {s: r["y"] - r["x"] for s, r in table.get((p, A), {}).items()}
            nb = {s: r["y"] - r["x"] for s, r in table.get((p, B), {}).items()}
            t = stats.paired_test(na, nb)
            v = stats.verdict(t, 0.0, above=True)
            paired.append({"period": p, "a": A, "b": B, "n": t["n"], "mean_pct": _pct(t["mean"]),
                           "lo_pct": _pct(t["lo"]), "hi_pct": _pct(t["hi"]), "p": t["p"], "verdict": v,
                           "seeds": " ".join(map(str, t["seeds"]))})
            iv = "" if t["mean"] is None else f"{100 * t['mean']:+.2f}" + (
                "" if t["lo"] is None else f" [{100 * t['lo']:+.2f}, {100 * t['hi']:+.2f}]")
            pv = "" if t["p"] is None else f"{t['p']:.3f}"
            lines.append(f"| {p} | {A} - {B} | {iv} | {pv} | **{v}** | {' '.join(map(str, t['seeds']))} |")
    with (out / "draws_paired.csv").open("w", newline="") as fh:
        w = csv.DictWriter(fh, fieldnames=list(paired[0]))
        w.writeheader()
        w.writerows(paired)
    lines += ["", f"{len(rows)} runs ({len(failed)} failed), {wall:.0f} s wall and {cpu:.0f} s CPU on "
              f"{os.cpu_count()} cores (of which the draw fits, scenarios and sizing {t_prep:.0f} s wall, "
              f"{c_prep:.0f} s CPU)."]
    text = "\n".join(lines) + "\n"
    (out / "draws.md").write_text(text)
    print(text)
    return 1 if failed else 0


def _pct(v):
    return None if v is None else 100.0 * v


if __name__ == "__main__":
    sys.exit(main())
