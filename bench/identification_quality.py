# SPDX-License-Identifier: BSD-3-Clause
"""Before/after table of the MPC's tank model (issue 19): R^2, open-loop RMSE at 1/4/12/24 h
against persistence, and mean drift (predicted - measured), for

- before: the reference-hysteresis week, one-step fit on all 6 days (the earlier code:
  ``identify_plant(method="reference", kind="one_step", holdout_days=0)``);
- after:  the excitation week, 24-h open-loop fit on days 2-5 (the default).

Both models are checked on the same two held-out sets: the last 2 days of the excitation week
("exc") and the window's own reference run ("ref", the 3-day window of a run with 4 days of
warm-up, measured u).  With --mpc, MPC24 (k=0) runs with each model and every plan is logged
(:class:`ProbeMPC`); the plan drift is measured theta h steps later minus the plan's theta[h].

    source tools/devenv.sh
    nice python bench/identification_quality.py --periods winter,summer --seeds 0 --weather uccle \\
        --root /tmp/iq [--mpc]
"""
import argparse
import json
import os
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

from pyctrl.controllers.market_mpc import MarketMPC  # noqa: E402

H_STEPS = (4, 16, 48, 96)


class ProbeMPC(MarketMPC):
    """MarketMPC that logs each plan's theta trajectory and the measured theta_0 (PROBE_LOG)."""

    def __init__(self, **kw):
        super().__init__(**kw)
        self._log = open(os.environ.get("PROBE_LOG", "probe.jsonl"), "w")

    def _replan(self, t, T, ref, m=None):
        super()._replan(t, T, ref, m)
        p = self.plan
        rec = {"t": float(t), "theta0": float(np.mean(T))}
        if p is not None and p.ok and not self.fallback:
            rec["theta"] = [float(v) for v in p.theta]
        self._log.write(json.dumps(rec) + "\n")

    def close(self):
        self._log.close()
        super().close()


def plan_drift(log, t0):
    recs = [json.loads(x) for x in open(log)]
    by_t = {round(r["t"]): r for r in recs}
    out = {}
    for h in H_STEPS:
        e = [by_t[round(r["t"] + 900 * h)]["theta0"] - r["theta"][h] for r in recs
             if "theta" in r and r["t"] >= t0 and round(r["t"] + 900 * h) in by_t and h < len(r["theta"])]
        e = -np.array(e)   # predicted - measured
        out[f"{h // 4}h"] = {"drift": float(e.mean()), "rmse": float(np.sqrt(np.mean(e ** 2))), "n": len(e)}
    return out


def heldout_sets(period, seed, weather, root):
    """{"exc": (theta, theta_out, u), "ref": ...} on 900 s steps."""
    from pyctrl.neighborhood import identification as idf
    from pyctrl.neighborhood.periods import parse_period
    from pyctrl.neighborhood.run import ensure_scenario, load_timeseries, run_case
    from pyctrl.neighborhood.scenario import read_scenario
    from pyctrl.simulate import simulate

    win = idf.training_window(period)
    scen = ensure_scenario(win, seed, root / "scenarios", weather)
    meta = read_scenario(scen).meta
    n = int(meta["n_dwellings"])
    r = simulate("neighborhood", "pyctrl.controllers.excitation:Excitation", {"seed": seed, "n_dwellings": n},
                 period=60.0, start_time=meta["start"], stop_time=meta["stop"],
                 params={"scenario": str(Path(scen).resolve())}, columns=idf.training_columns(n))
    skip = (idf.TRAIN_DAYS - idf.HOLDOUT_DAYS) * idf.DAY_S
    _, th, to, u, *_ = idf.aggregate(r, n, idf.STEP_S, skip)
    sets = {"exc": (th, to, u)}
    d = root / "ref" / f"{period}_seed{seed}"
    if not (d / "run.json").is_file():
        run_case("reference", None, period, d, seed=seed, scenario_dir=None, weather=weather)
    res = load_timeseries(d)
    start = parse_period(period).start
    _, th, to, u, *_ = idf.aggregate(res, n, idf.STEP_S, start - float(res.time[0]))
    sets["ref"] = (th, to, u)
    return sets


def main(argv=None):
    import pyctrl.weather
    from pyctrl.neighborhood.identification import identify_plant, quality
    from pyctrl.neighborhood.periods import parse_period
    from pyctrl.neighborhood.run import run_case

    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--periods", default="winter,summer")
    ap.add_argument("--seeds", default="0")
    ap.add_argument("--weather", default="uccle")
    ap.add_argument("--root", default="/tmp/identification_quality")
    ap.add_argument("--mpc", action="store_true", help="also run MPC24 with each model and measure the plan drift")
    a = ap.parse_args(argv)
    weather = str(pyctrl.weather.bundled("uccle")) if a.weather == "uccle" else (a.weather or None)
    root = Path(a.root)
    rows = []
    for period in a.periods.split(","):
        for seed in [int(s) for s in a.seeds.split(",")]:
            fits = {"before": identify_plant(period, seed, weather, method="reference", kind="one_step",
                                             holdout_days=0, cache_dir=root / "ident", scenario_root=root / "scenarios"),
                    "after": identify_plant(period, seed, weather, cache_dir=root / "ident",
                                            scenario_root=root / "scenarios")}
            sets = heldout_sets(period, seed, weather, root)
            for name, fit in fits.items():
                from pyctrl.mpc.model import AggregatedModel
                model = AggregatedModel(fit.a, fit.c, fit.e)
                row = {"period": period, "seed": seed, "fit": name, "a": fit.a, "c": fit.c, "r2": fit.r2,
                       "r2_one_step": fit.r2_one_step, "c_eb": fit.c_energy_balance}
                for s, (th, to, u) in sets.items():
                    row[s] = quality(model, th, to, u)
                if a.mpc:
                    d = root / "mpc" / f"{period}_seed{seed}_{name}"
                    log = d / "plans.jsonl"
                    if not (d / "run.json").is_file():
                        os.environ["PROBE_LOG"] = str(log)
                        d.mkdir(parents=True, exist_ok=True)
                        run_case("identification_quality:ProbeMPC", {"N": 96, **fit.settings()}, period, d,
                                 seed=seed, weather=weather, native=False)
                    row["plan"] = plan_drift(log, parse_period(period).start)
                    m = json.loads((d / "metrics.json").read_text())
                    row["ohmic_loss_kwh"] = m.get("ohmic_loss_kwh")
                rows.append(row)
    print("| window | seed | fit | a | c (K/W) | c energy bal. | R^2 (crit.) | R^2 (1-step) | set | "
          "RMSE 1/4/12/24 h (K) | persistence 1/4/12/24 h (K) | ratio 24 h | drift 1/4/12/24 h (K) |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    for r in rows:
        for s in ("exc", "ref"):
            q = r[s]
            hs = ("1h", "4h", "12h", "24h")
            print(f"| {r['period']} | {r['seed']} | {r['fit']} | {r['a']:.2e} | {r['c']:.2e} | {r['c_eb']:.2e} | "
                  f"{r['r2']:.3f} | {r['r2_one_step']:.3f} | {s} | "
                  + " / ".join(f"{q[h]['rmse']:.2f}" for h in hs) + " | "
                  + " / ".join(f"{q[h]['rmse_persistence']:.2f}" for h in hs) + f" | {q['24h']['ratio']:.2f} | "
                  + " / ".join(f"{q[h]['drift']:+.2f}" for h in hs) + " |")
    if a.mpc:
        print("\n| window | seed | fit | MPC24 plan drift (pred. - meas.) 1/4/12/24 h (K) | plan RMSE 1/4/12/24 h (K) | ohmic loss (kWh) |")
        print("|---|---|---|---|---|---|")
        for r in rows:
            p = r["plan"]
            hs = ("1h", "4h", "12h", "24h")
            print(f"| {r['period']} | {r['seed']} | {r['fit']} | " + " / ".join(f"{p[h]['drift']:+.2f}" for h in hs)
                  + " | " + " / ".join(f"{p[h]['rmse']:.2f}" for h in hs) + f" | {r['ohmic_loss_kwh']:.1f} |")
    (root / "identification_quality.json").write_text(json.dumps(rows, indent=1))


if __name__ == "__main__":
    main()
