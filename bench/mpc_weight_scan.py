# SPDX-License-Identifier: BSD-3-Clause
"""Net saving of MarketMPC against its weight W (objective (9): sum (u + P_occ - P_PV)^2 + W u),
for MPC12 and MPC24, in both periods, with the aggregated model and power map identified on a
reference week before each period (pyctrl.neighborhood.identification).

W is not chosen from this scan: it is set by a rule (:func:`w_rule`, printed and drawn as a
vertical line), and the scan shows what the choice costs or gains.

The rule.  (9) adds two things in W^2.  Scaled by R_eq / V^2, the first is the feeder's ohmic
loss in W for the neighbourhood's net power P = u + P_occ - P_PV (R_eq the feeder's lumped loss
resistance: loss = R_eq P^2 / V^2), and the second is (W R_eq / V^2) u: the price of each W the
heat pumps draw, in W of loss.  A W of charging moved from a later time into a PV surplus is not
lost electricity, only the part f of it that storing heat hotter costs extra is (the COP drop
and standby loss of a tank held ~5 K hotter).  The loss avoided and the electricity spent are
equally weighted in the paper's net saving, so W R_eq / V^2 = f:

    W = f V^2 / R_eq          f = 0.10, V = 230 V, R_eq from the feeder model

With no bound active the plan charges u = (P_PV - P_occ) - W / 2: W / 2 is the net export (W)
above which the plan stores heat beyond what comfort needs.  f: at 7 degC outdoors a unit of heat
made at 60 instead of 55 degC water takes 10.5 % more electricity (COP ratio 1.105: the Carnot
ratio 1.088 times the Carnot fraction's fall of 0.31 %/K above 50 degC, both from the map in
csrc/models/neighborhood/heatpump.c); the extra standby loss of 33 tanks held 5 K hotter,
33 x 1.6 W/K x 5 K = 0.26 kW, is small against it.  f = 0.10.

Usage: python bench/mpc_weight_scan.py --output DIR [--weather FILE] [--seeds 0-2] [--workers N]
           [--weights 1e4,5e4,1.6e5,3e5,1e6] [--ks 0] [--periods winter,summer]
           [--figure docs/img/mpc_w_scan.png]

Every (W, k) case of MPC12 and MPC24 and the reference run on every seed through
:func:`pyctrl.neighborhood.sweep.execute`, as the case study's sweep runs them: the run layer
identifies the model and power map on each seed's own reference week (cached with the seed's
scenarios, fitted once per seed and period) and records the fit in run.json, the controller's
diagnostics in metrics.json.  The figure shows each case's net saving as the mean over the
seeds with its 95 % t-interval (:func:`pyctrl.neighborhood.stats.t_interval`; with one seed,
the value alone).  Writes DIR/seed<N>/<period>/... (the run folders; DIR/<period>/... for one
seed), DIR/w_scan.csv (one row per seed and case, with the MPC diagnostics),
DIR/w_scan_stats.csv (mean, half-width and n per case, and the paired difference to the
rule's W over the same seeds) and the figure.
"""
import argparse
import csv
import os
import resource
import sys
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))

from pyctrl.errors import PyctrlError  # noqa: E402
from pyctrl.neighborhood import stats, sweep  # noqa: E402
from pyctrl.neighborhood.sweep import Case  # noqa: E402

WEIGHTS = (1e4, 5e4, 1.6e5, 3e5, 1e6)
F_EXTRA = 0.10
V_NOM = 230.0


def r_eq(p_export_w=60e3):
    """Ohm: the feeder's lumped loss resistance, loss * V^2 / P^2, for P spread evenly over the
    33 dwellings (0.034 ohm at 60 kW; 0.037-0.032 from 10 to 100 kW)."""
    from pyctrl.neighborhood.feeder import feeder_solution

    p = np.r_[0.0, np.full(33, p_export_w / 33)]
    return feeder_solution(p).loss_w * V_NOM ** 2 / p_export_w ** 2


def w_rule(f=F_EXTRA):
    """W by the rule of the module docstring, W (rounded to two figures)."""
    return float(f"{f * V_NOM ** 2 / r_eq():.2g}")


def _floats(text):
    return [float(x) for x in text.split(",") if x.strip()]


def _cpu():
    own, kids = resource.getrusage(resource.RUSAGE_SELF), resource.getrusage(resource.RUSAGE_CHILDREN)
    return own.ru_utime + own.ru_stime + kids.ru_utime + kids.ru_stime


def cases_for(weights, ks):
    """The reference and every (MPC12/MPC24, k, W) case; the model and power map are not in the
    settings: the run layer fits them on each seed's plant (as in the case study's sweep)."""
    cases = [Case("Reference", "Reference", None, "reference", {})]
    for name, N in (("MPC12", 48), ("MPC24", 96)):
        for k in ks:
            for w in weights:
                cases.append(Case(name, f"{name} k={k:g} W={w:g}", w, "market_mpc",
                                  {"N": N, "T_max": 60.0 + k, "W": w}))
    return cases


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--output", required=True)
    ap.add_argument("--weather", default=None, help="EPW or .mos file (default: the synthetic year)")
    ap.add_argument("--seeds", default="0", help="seed list or ranges, e.g. 0-2 (default 0)")
    ap.add_argument("--workers", type=int, default=None, help="worker processes (default one per core)")
    ap.add_argument("--weights", default=",".join(f"{w:g}" for w in WEIGHTS))
    ap.add_argument("--ks", default="0", help="upper comfort bounds 60 + k to scan (default 0)")
    ap.add_argument("--periods", default="winter,summer")
    ap.add_argument("--figure", default=str(ROOT / "docs/img/mpc_w_scan.png"))
    a = ap.parse_args(argv)
    try:
        seeds = stats.parse_seeds(a.seeds)
    except PyctrlError as e:
        print(f"mpc_weight_scan: {e}", file=sys.stderr)
        return 2
    out = Path(a.output)
    weights, ks = _floats(a.weights), _floats(a.ks)
    periods = [p.strip() for p in a.periods.split(",") if p.strip()]
    w_star = w_rule()
    print(f"W rule: f V^2 / R_eq = {F_EXTRA} x {V_NOM:g}^2 / {r_eq():.4f} ohm = {w_star:.3g} W "
          f"(charge beyond comfort above {w_star / 2 / 1e3:.0f} kW of net export)", flush=True)
    cases = cases_for(weights, ks)
    t0, c0 = time.perf_counter(), _cpu()
    try:
        rows = sweep.execute(cases, periods, out, seeds=seeds, workers=a.workers, weather=a.weather,
                             progress=False)
    except sweep.SweepInterrupted as e:
        print(f"mpc_weight_scan: stopped by {e}; finished runs kept in {out}", file=sys.stderr)
        return 128 + e.signum
    wall, cpu = time.perf_counter() - t0, _cpu() - c0
    failed = [r for r in rows if r.get("status") != "ok"]
    by_case = {c.label: c for c in cases}
    rows_all = []
    for r in rows:
        c = by_case.get(r["label"])
        if c is None or c.target != "market_mpc":
            continue
        net = None if r.get("x") is None else r["y"] - r["x"]
        rows_all.append({"period": r["period"], "seed": r.get("seed"), "mpc": c.strategy,
                         "k": c.settings["T_max"] - 60.0, "W": c.settings["W"], "x": r.get("x"), "y": r.get("y"),
                         "net_saving": net, "dhw_cold_draws": r.get("dhw_cold_draws"),
                         **{key: r.get(f"mpc_{key}") for key in
                            ("fallbacks", "upper_bound_plans", "theta_pred_max_c", "bias_mean_k",
                             "delivered_over_cleared", "qp_iterations_max", "commands_sha256")}})
    if not rows_all:
        print("mpc_weight_scan: no MPC run finished", file=sys.stderr)
        return 1
    out.mkdir(parents=True, exist_ok=True)
    with (out / "w_scan.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows_all[0]))
        w.writeheader()
        w.writerows(rows_all)
    summary = summarise(rows_all, w_star)
    with (out / "w_scan_stats.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(summary[0]))
        w.writeheader()
        w.writerows(summary)

    def fmt(v, spec):
        return "n/a" if v is None else format(v, spec)

    for e in summary:
        print(f"{e['period']:6s} {e['mpc']} k={e['k']:g} W={e['W']:8.3g}: net saving "
              f"{fmt(None if e['net_mean'] is None else 100 * e['net_mean'], '+.2f')} "
              f"± {fmt(None if e['net_half'] is None else 100 * e['net_half'], '.2f')} % (n={e['n']}), "
              f"cold draws {fmt(e['cold_draws_mean'], '.1f')}, upper bound binds in "
              f"{fmt(e['upper_bound_plans_max'], 'd')} plans at most, fallbacks {fmt(e['fallbacks_max'], 'd')}"
              + ("" if e["vs_rule_lo"] is None or e["W"] == w_star else
                 f"; minus the rule's W, paired: {100 * e['vs_rule_mean']:+.2f} "
                 f"[{100 * e['vs_rule_lo']:+.2f}, {100 * e['vs_rule_hi']:+.2f}] %, p = {fmt(e['vs_rule_p'], '.3f')}"))
    plot(summary, w_star, a.figure, len(seeds))
    print(f"{len(rows)} runs ({len(failed)} failed) in {wall:.0f} s wall, {cpu:.0f} s CPU on {os.cpu_count()} cores; "
          f"wrote {out / 'w_scan.csv'}, {out / 'w_scan_stats.csv'} and {a.figure}")
    return 1 if failed else 0


def summarise(rows_all, w_star=None):
    """One entry per (period, mpc, k, W): the net saving's mean and 95 % half-width over seeds,
    and (when the scan has the rule's W) the paired difference to the rule's W over the same
    seeds: mean, 95 % interval and p (:func:`pyctrl.neighborhood.stats.paired_test`)."""
    groups = {}
    for r in rows_all:
        groups.setdefault((r["period"], r["mpc"], r["k"], r["W"]), []).append(r)
    out = []
    for (period, mpc, k, w), rs in sorted(groups.items(), key=lambda kv: (_period_rank(kv[0][0]), *kv[0][1:])):
        mean, half, n = stats.t_interval([r["net_saving"] for r in rs])
        rule = groups.get((period, mpc, k, w_star), [])
        test = stats.paired_test({r["seed"]: r["net_saving"] for r in rs},
                                 {r["seed"]: r["net_saving"] for r in rule})
        cold, _, _ = stats.t_interval([r["dhw_cold_draws"] for r in rs])
        ub = [r["upper_bound_plans"] for r in rs if r["upper_bound_plans"] is not None]
        fb = [r["fallbacks"] for r in rs if r["fallbacks"] is not None]
        out.append({"period": period, "mpc": mpc, "k": k, "W": w, "n": n, "net_mean": mean, "net_half": half,
                    "cold_draws_mean": cold, "upper_bound_plans_max": max(ub) if ub else None,
                    "fallbacks_max": max(fb) if fb else None,
                    "vs_rule_mean": test["mean"], "vs_rule_lo": test["lo"], "vs_rule_hi": test["hi"],
                    "vs_rule_p": test["p"],
                    "seeds": " ".join(str(r["seed"]) for r in rs if r["net_saving"] is not None)})
    return out


def _period_rank(p):
    return ("winter", "summer").index(p) if p in ("winter", "summer") else 9


def plot(summary, w_star, path, n_seeds):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    periods = sorted({e["period"] for e in summary}, key=_period_rank)
    fig, axes = plt.subplots(1, len(periods), figsize=(5.2 * len(periods), 3.9), squeeze=False)
    for ax, period in zip(axes[0], periods):
        for mpc in ("MPC12", "MPC24"):
            for k in sorted({e["k"] for e in summary}):
                pts = sorted((e["W"], 100 * e["net_mean"], 100 * (e["net_half"] or 0.0)) for e in summary
                             if e["period"] == period and e["mpc"] == mpc and e["k"] == k
                             and e["net_mean"] is not None)
                if not pts:
                    continue
                ws, ns, hs = zip(*pts)
                # MPC12 a little left of MPC24 so that the intervals do not hide each other.
                shift = 0.94 if mpc == "MPC12" else 1.06
                ax.errorbar([w * shift for w in ws], ns, yerr=hs if n_seeds > 1 else None,
                            fmt="o-" if k == 0 else "s--", capsize=3,
                            color="tab:blue" if mpc == "MPC12" else "tab:red", label=f"{mpc} k={k:g}")
        ax.axhline(0.0, color="black", lw=0.8)
        ax.axvline(w_star, color="grey", ls=":", label=f"rule W = {w_star:.2g} W")
        ax.set_xscale("log")
        ax.set_xlabel("W (W)")
        ax.set_ylabel("net saving y - x (% of the reference's use)")
        ax.set_title(f"{period}: mean of {n_seeds} seeds" + (", 95 % t-interval" if n_seeds > 1 else ""))
        ax.legend(fontsize=8)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
