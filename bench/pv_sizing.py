# SPDX-License-Identifier: BSD-3-Clause
"""PV sizing from the plant (pyctrl.neighborhood.sizing): cost, figures, agreement with a whole
year, and the sensitivity of curtailment to the sizing factor.

    python bench/pv_sizing.py size [--seed 0] [--weather FILE]
        Time one sizing (representative windows, the cache bypassed) and print each
        dwelling's yearly household and heat-pump use, the yield per kWp and the sized PV.
    python bench/pv_sizing.py compare [--seed 0] [--weather FILE]
        Also run the whole year (every day, in chunks after a warm-up) and print how far the
        representative windows are from it, per dwelling (the +-3 % criterion).
    python bench/pv_sizing.py sensitivity [--period summer] [--factors 1.0,1.1,...,1.6]
                                          [--plot docs/img/pv_sizing_sensitivity.png]
        For each factor, size the PV (kWp = factor x use / yield), run the reference over the
        period and report the PV produced, curtailed, the highest voltage and the trips.

Timings are wall-clock seconds on whatever else the machine is doing; peak memory is this
process's maximum resident set.  Run after ``source tools/devenv.sh``.  Every result is also
printed as one JSON line (prefix ``RESULT``) for the README.
"""
import argparse
import json
import resource
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

from pyctrl.neighborhood import pv, sizing
from pyctrl.neighborhood.periods import parse_period
from pyctrl.neighborhood.scenario import Context, generate, write
from pyctrl.simulate import simulate

#: The feeder's overvoltage trip (EN 50438, the reference's 253 V).
V_TRIP = 253.0


def _rss_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def _progress(i, n, t):
    print(f"  window {i}/{n} after {t:.1f} s", file=sys.stderr, flush=True)


def _summary(use, label):
    kwp = pv.size_kwp(use.use_kwh, use.yield_kwh_per_kwp)
    produced = kwp * use.yield_kwh_per_kwp
    return {"method": label, "wall_s": round(use.wall_s, 1), "simulated_days": use.simulated_days,
            "hp_kwh_mean": float(use.hp_kwh.mean()), "hp_kwh_min": float(use.hp_kwh.min()),
            "hp_kwh_max": float(use.hp_kwh.max()), "household_kwh_mean": float(use.household_kwh.mean()),
            "use_kwh_total": float(use.use_kwh.sum()), "yield_kwh_per_kwp": use.yield_kwh_per_kwp,
            "pv_kwp_total": float(kwp.sum()), "pv_use_ratio_total": float(produced.sum() / use.use_kwh.sum()),
            "pv_use_ratio_min": float((produced / use.use_kwh).min()),
            "pv_use_ratio_max": float((produced / use.use_kwh).max()), "hp_integral_check": use.check}


def cmd_size(args):
    t0 = time.perf_counter()
    ctx = Context(args.seed, args.weather)
    t_ctx = time.perf_counter() - t0
    use = sizing.simulate_use(ctx, "windows", progress=_progress)
    out = _summary(use, "windows")
    out.update({"seed": args.seed, "weather": args.weather or "synthetic", "context_s": round(t_ctx, 1),
                "peak_rss_mb": round(_rss_mb())})
    print("RESULT " + json.dumps(out))
    for k in range(ctx.n):
        print(f"dwelling {k + 1:2d}: household {use.household_kwh[k]:7.0f}  heat pump {use.hp_kwh[k]:6.0f}  "
              f"use {use.use_kwh[k]:7.0f} kWh/yr")


def cmd_compare(args):
    ctx = Context(args.seed, args.weather)
    rep = sizing.simulate_use(ctx, "windows", progress=_progress)
    year = sizing.simulate_use(ctx, "year", progress=_progress)
    rel_use = (rep.use_kwh - year.use_kwh) / year.use_kwh
    rel_hp = (rep.hp_kwh - year.hp_kwh) / year.hp_kwh
    out = {"seed": args.seed, "weather": args.weather or "synthetic", "windows": _summary(rep, "windows"),
           "year": _summary(year, "year"),
           "use_rel_diff_max": float(np.abs(rel_use).max()), "use_rel_diff_mean": float(rel_use.mean()),
           "hp_rel_diff_max": float(np.abs(rel_hp).max()), "hp_rel_diff_mean": float(rel_hp.mean()),
           "total_use_rel_diff": float(rep.use_kwh.sum() / year.use_kwh.sum() - 1),
           "peak_rss_mb": round(_rss_mb())}
    print("RESULT " + json.dumps(out))


def run_period(ctx, period, factor, folder):
    """One reference run of ``period`` with the PV sized at ``factor``: the plant's totals."""
    s = generate(period, ctx.seed, ctx.weather_arg, ctx.n, pv_factor=factor, context=ctx)
    write(s, folder)
    p = parse_period(period)
    r = simulate("neighborhood", sizing.CONTROLLER, period=60.0, start_time=p.start, stop_time=p.stop,
                 params={"scenario": str(folder)})
    last = {k: float(r[k][-1]) for k in ("pv_produced_kwh", "pv_curtailed_kwh", "max_voltage_v", "inverter_trips",
                                         "consumption_kwh", "ohmic_loss_kwh")}
    available = last["pv_produced_kwh"] + last["pv_curtailed_kwh"]
    last.update({"factor": factor, "pv_kwp_total": float(sum(s.meta["pv_kwp"])), "pv_available_kwh": available,
                 "curtailed_share": last["pv_curtailed_kwh"] / available if available > 0 else 0.0,
                 "pv_use_ratio_total": s.meta["pv_use_ratio_total"]})
    return last


def cmd_sensitivity(args):
    factors = [float(x) for x in args.factors.split(",")]
    ctx = Context(args.seed, args.weather)
    rows = {}
    with tempfile.TemporaryDirectory(prefix="pyctrl-pv-sens-") as tmp:
        for period in args.period.split(","):
            rows[period] = []
            for f in factors:
                t0 = time.perf_counter()
                row = run_period(ctx, period, f, Path(tmp))
                row["wall_s"] = round(time.perf_counter() - t0, 1)
                rows[period].append(row)
                print(f"{period} factor {f:.2f}: {row['pv_kwp_total']:.1f} kWp, PV {row['pv_available_kwh']:.0f} kWh "
                      f"available, {row['pv_curtailed_kwh']:.1f} kWh curtailed ({100 * row['curtailed_share']:.2f} %), "
                      f"max {row['max_voltage_v']:.1f} V, {row['inverter_trips']:.0f} trips", flush=True)
    print("RESULT " + json.dumps({"seed": args.seed, "weather": args.weather or "synthetic", "rows": rows}))
    if args.plot:
        plot(rows, args.plot, args.weather)


def plot(rows, path, weather):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from pyctrl import _atomic

    fig, (ax1, ax2) = plt.subplots(2, 1, figsize=(6.4, 6.0), sharex=True)
    for period, data in rows.items():
        f = [r["factor"] for r in data]
        ax1.plot(f, [100 * r["curtailed_share"] for r in data], "o-", label=period)
        ax2.plot(f, [r["max_voltage_v"] for r in data], "o-", label=period)
    ax1.set_ylabel("PV curtailed (% of available)")
    ax1.legend()
    ax1.grid(alpha=0.3)
    ax2.axhline(V_TRIP, color="red", lw=1, ls="--", label=f"trip {V_TRIP:.0f} V")
    ax2.set_ylabel("highest feeder voltage (V)")
    ax2.set_xlabel("PV sizing factor (1.0 = PV covers the simulated yearly use)")
    ax2.legend()
    ax2.grid(alpha=0.3)
    name = "synthetic year" if not weather else Path(weather).stem
    fig.suptitle(f"Reference controller, 33 dwellings, {name}")
    fig.tight_layout()
    Path(path).parent.mkdir(parents=True, exist_ok=True)
    _atomic.savefig(fig, path, dpi=110)
    print(f"wrote {path}")


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    for name in ("size", "compare", "sensitivity"):
        p = sub.add_parser(name)
        p.add_argument("--seed", type=int, default=0)
        p.add_argument("--weather", default=None, help="EPW or .mos file (default: the synthetic year)")
        if name == "sensitivity":
            p.add_argument("--period", default="summer", help="period(s), comma-separated (default summer)")
            p.add_argument("--factors", default="1.0,1.1,1.2,1.3,1.4,1.5,1.6")
            p.add_argument("--plot", default=None, help="PNG to write (e.g. docs/img/pv_sizing_sensitivity.png)")
    args = ap.parse_args(argv)
    {"size": cmd_size, "compare": cmd_compare, "sensitivity": cmd_sensitivity}[args.cmd](args)


if __name__ == "__main__":
    main()
