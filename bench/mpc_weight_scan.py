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

Usage: python bench/mpc_weight_scan.py --output DIR [--weather FILE] [--seed 0] [--workers N]
           [--weights 1e4,5e4,1.6e5,3e5,1e6] [--ks 0] [--figure docs/img/mpc_w_scan.png]
Writes DIR/<period>/... (the sweep's run folders), DIR/reports/*.json (the controller's
diagnostics of each run), DIR/w_scan.csv, and the figure.
"""
import argparse
import csv
import json
import sys
from pathlib import Path

import numpy as np

from pyctrl.neighborhood import sweep
from pyctrl.neighborhood.identification import identify_plant
from pyctrl.neighborhood.periods import parse_period
from pyctrl.neighborhood.sweep import Case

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


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--output", required=True)
    ap.add_argument("--weather", default=None)
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--workers", type=int, default=None)
    ap.add_argument("--weights", default=",".join(f"{w:g}" for w in WEIGHTS))
    ap.add_argument("--ks", default="0", help="upper comfort bounds 60 + k to scan (default 0)")
    ap.add_argument("--periods", default="winter,summer")
    ap.add_argument("--figure", default=str(Path(__file__).resolve().parents[1] / "docs/img/mpc_w_scan.png"))
    a = ap.parse_args(argv)
    out = Path(a.output)
    weights, ks = _floats(a.weights), _floats(a.ks)
    periods = [p.strip() for p in a.periods.split(",") if p.strip()]
    w_star = w_rule()
    print(f"W rule: f V^2 / R_eq = {F_EXTRA} x {V_NOM:g}^2 / {r_eq():.4f} ohm = {w_star:.3g} W "
          f"(charge beyond comfort above {w_star / 2 / 1e3:.0f} kW of net export)")
    rows_all = []
    for period in periods:
        fit = identify_plant(period, a.seed, a.weather, cache_dir=out / "identification")
        print(f"{period}: identified on {fit.training}: a={fit.a:.4g}, c={fit.c:.4g} K/W, R2={fit.r2:.3f}, "
              f"residual {fit.resid_mean:+.4f} +- {fit.resid_std:.4f} K; power map R2={fit.p_r2:.3f}")
        cases = [Case("Reference", "Reference", None, "reference", {})]
        for name, N in (("MPC12", 48), ("MPC24", 96)):
            for k in ks:
                for w in weights:
                    label = f"{name} k={k:g} W={w:g}"
                    rep = out / "reports" / f"{period}_{name}_k{k:g}_W{w:g}.json"
                    cases.append(Case(name, label, w, "market_mpc",
                                      {**fit.settings(), "N": N, "T_max": 60.0 + k, "W": w,
                                       "report": str(rep.resolve()),
                                       # the evaluation window, after the run layer's warm-up
                                       "report_from": parse_period(period).start}))
        rows = sweep.execute(cases, [period], out / period, seed=a.seed, workers=a.workers,
                             weather=a.weather)
        sweep.add_coordinates(rows)
        by_label = {r["label"]: r for r in rows}
        for c in cases:
            r = by_label.get(c.label, {})
            if c.target != "market_mpc":
                continue
            rep = Path(c.settings["report"])
            diag = json.loads(rep.read_text()) if rep.is_file() else {}
            net = None if r.get("x") is None else r["y"] - r["x"]
            rows_all.append({"period": period, "mpc": c.strategy, "k": c.settings["T_max"] - 60.0,
                             "W": c.settings["W"], "x": r.get("x"), "y": r.get("y"), "net_saving": net,
                             "dhw_cold_draws": r.get("dhw_cold_draws"),
                             **{key: diag.get(key) for key in
                                ("fallbacks", "upper_bound_plans", "theta_pred_max_c", "bias_mean_k",
                                 "delivered_over_cleared", "qp_iterations_max", "commands_sha256")}})
    with (out / "w_scan.csv").open("w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=list(rows_all[0]))
        w.writeheader()
        w.writerows(rows_all)
    def fmt(v, spec):
        return "n/a" if v is None else format(v, spec)

    for r in rows_all:
        net = "n/a" if r["net_saving"] is None else f"{100 * r['net_saving']:+.2f} %"
        print(f"{r['period']:6s} {r['mpc']} k={r['k']:g} W={r['W']:8.3g}: net saving {net}, "
              f"upper bound binds in {fmt(r['upper_bound_plans'], 'd')} plans, max predicted "
              f"{fmt(r['theta_pred_max_c'], '.2f')} degC, fallbacks {fmt(r['fallbacks'], 'd')}, "
              f"bias {fmt(r['bias_mean_k'], '+.4f')} K, delivered/cleared "
              f"{fmt(r['delivered_over_cleared'], '.3f')}, cold draws {r['dhw_cold_draws']}")
    plot(rows_all, w_star, a.figure)
    print(f"wrote {out / 'w_scan.csv'} and {a.figure}")
    return 0


def plot(rows, w_star, path):
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    periods = sorted({r["period"] for r in rows}, key=lambda p: ("winter", "summer").index(p)
                     if p in ("winter", "summer") else 9)
    fig, axes = plt.subplots(1, len(periods), figsize=(5.2 * len(periods), 3.8), squeeze=False)
    for ax, period in zip(axes[0], periods):
        for (mpc, k), style in (((m, k), None) for m in ("MPC12", "MPC24")
                                for k in sorted({r["k"] for r in rows})):
            pts = sorted((r["W"], 100 * r["net_saving"]) for r in rows
                         if r["period"] == period and r["mpc"] == mpc and r["k"] == k
                         and r["net_saving"] is not None)
            if not pts:
                continue
            ws, ns = zip(*pts)
            ax.plot(ws, ns, "o-" if k == 0 else "s--", color="tab:blue" if mpc == "MPC12" else "tab:red",
                    label=f"{mpc} k={k:g}")
        ax.axhline(0.0, color="black", lw=0.8)
        ax.axvline(w_star, color="grey", ls=":", label=f"rule W = {w_star:.2g} W")
        ax.set_xscale("log")
        ax.set_xlabel("W (W)")
        ax.set_ylabel("net saving y - x (% of the reference's use)")
        ax.set_title(period)
        ax.legend(fontsize=8)
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    sys.exit(main())
