# SPDX-License-Identifier: BSD-3-Clause
"""Does the reference curtail in the windows chosen from the weather?  (Issue 19.)

    nice python bench/peak_windows.py --output DIR [--weather uccle] [--seeds 0-9] [--workers 2]

Prints the windows ``peak-spring`` and ``peak-summer`` resolve to on the weather (the rule:
:mod:`pyctrl.neighborhood.windows`), then runs the reference strategy in the paper's two
periods (``winter``, ``summer``) and in both chosen windows for every seed (default warm-up),
and prints per seed and period the PV curtailed (kWh, metric pv_curtailed_kwh), the inverter
trips and the highest voltage, and per period the number of seeds that curtail at all.  The
goal of issue 19: the reference curtails in both chosen windows for at least 8 of 10 seeds.

Runs go through :func:`pyctrl.neighborhood.sweep.execute`, keyed and reused: a second call with
the same DIR only does what is missing.  A new seed costs its PV sizing (the plant's yearly
use, about 45 s of CPU, cached per seed and weather) and each run about 7 s.  DIR/peak_windows.json
holds the table.
"""
import argparse
import json
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT / "python"))


def main(argv=None):
    from pyctrl.neighborhood import sweep, windows
    from pyctrl.neighborhood.stats import parse_seeds
    from pyctrl.weather import resolve

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--output", "-o", required=True)
    ap.add_argument("--weather", default="uccle", help="'uccle' (default), 'synthetic' or a file")
    ap.add_argument("--seeds", default="0-9")
    ap.add_argument("--workers", type=int, default=2)
    a = ap.parse_args(argv)
    weather = None if a.weather == "synthetic" else resolve(a.weather)
    seeds = parse_seeds(a.seeds)

    # The windows first, from the weather alone: nothing below can move them.
    print("\n".join(windows.report(weather)))
    periods, chosen = windows.resolve_periods(["winter", "summer", "peak-spring", "peak-summer"], weather)
    print("periods:", ", ".join(periods), flush=True)

    cases = sweep.select_cases("reference")
    t0 = time.perf_counter()
    rows = sweep.execute(cases, periods, a.output, seeds=seeds, weather=weather, workers=a.workers,
                         progress=False)
    wall = time.perf_counter() - t0
    failed = [r for r in rows if r["status"] != "ok"]
    for r in failed:
        print(f"FAILED {r['period']} seed {r['seed']}: {r['status']}", file=sys.stderr)

    by = {(r["period"], int(r["seed"])): r for r in rows if r["status"] == "ok"}
    short = {p: p.split("@")[0] for p in periods}
    head = "| seed | " + " | ".join(f"{short[p]} curtailed kWh / trips / V_max" for p in periods) + " |"
    lines = [head, "|" + "---|" * (len(periods) + 1)]
    table = []
    for s in seeds:
        cells = []
        for p in periods:
            r = by.get((p, s))
            if r is None:
                cells.append("failed")
                continue
            cells.append(f"{r['pv_curtailed_kwh']:.1f} / {int(r['inverter_trips'])} / {r['max_voltage_v']:.2f}")
            table.append({"seed": s, "period": p, "window": short[p], "pv_curtailed_kwh": r["pv_curtailed_kwh"],
                          "inverter_trips": r["inverter_trips"], "max_voltage_v": r["max_voltage_v"],
                          "pv_produced_kwh": r.get("pv_produced_kwh")})
        lines.append(f"| {s} | " + " | ".join(cells) + " |")
    counts = []
    for p in periods:
        vals = [by[(p, s)]["pv_curtailed_kwh"] for s in seeds if (p, s) in by]
        n = sum(v > 0 for v in vals)
        mean = sum(vals) / len(vals) if vals else float("nan")
        counts.append(f"{short[p]} ({p.split('@')[-1] if '@' in p else p}): curtails in {n} of {len(vals)} seeds, "
                      f"mean {mean:.1f} kWh")
    print("\n".join(lines))
    print("\n".join(counts))
    print(f"{len(rows)} runs ({len(failed)} failed) in {wall:.0f} s")
    Path(a.output, "peak_windows.json").write_text(json.dumps(
        {"weather": str(weather or "synthetic"), "windows": {w.name: {"dates": w.dates, "pv_kwh_per_kwp": w.value}
                                                             for w in chosen},
         "periods": periods, "runs": table, "wall_s": wall}, indent=2))
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
