# SPDX-License-Identifier: BSD-3-Clause
"""The case study's sweep: every control strategy in both periods, and where each lands
in the loss-benefit space.

A sweep is a list of :class:`Case` (a strategy with its settings) times a
list of periods.  Each run writes its own directory
``OUT/<period>/<slug>/`` (metrics.json, time series, run.json with the exact
settings and seed); a run whose metrics.json exists is not redone, so a sweep
is resumable, and a run that fails writes error.json and does not stop the
others.  Runs go to a local process pool (every core) or, with ``dask``, to
a Dask distributed cluster.

The loss-benefit space (the paper's figures 6 and 7), per period, against the
reference run R of that period::

    x = (E_use - E_use(R)) / E_use(R)              relative increase of electricity use
    y = (E_loss(R) - E_loss) / E_use(R)            relative reduction of losses

with E_use the neighbourhood's electricity use (heat pumps and households,
``consumption_kwh``) and E_loss the PV curtailment plus the feeder's ohmic
losses (``pv_curtailed_kwh + ohmic_loss_kwh``).  Both are divided by the same
quantity, the reference's use, so y - x is the net saving as a fraction of
it and the diagonal y = x is the status quo: a strategy above it saves more
than it spends.
"""
import json
import math
import os
import re
import time
import traceback
from dataclasses import asdict, dataclass, field
from pathlib import Path

#: Metric keys every run reports (the neighbourhood's metrics JSON).
METRIC_KEYS = ("consumption_kwh", "hp_kwh", "household_kwh", "pv_produced_kwh", "pv_curtailed_kwh",
               "ohmic_loss_kwh", "self_consumption", "dhw_cold_draws", "zone_deficit_kh", "max_voltage_v",
               "inverter_trips", "wall_s")

PERIODS = ("winter", "summer")


@dataclass(frozen=True)
class Case:
    """One control strategy with its settings.

    strategy : family name, used for the colour in the plot ("Reference", "Clock_DHW", ...)
    label    : unique name of the case, e.g. "MPC24 k=8"
    number   : the number drawn next to its dot (delta T or k), or None
    target   : the pyctrl target that runs it (a short name or "module:Name")
    settings : the controller settings
    """

    strategy: str
    label: str
    number: float = None
    target: str = ""
    settings: dict = field(default_factory=dict)

    @property
    def slug(self):
        return re.sub(r"[^A-Za-z0-9_.-]+", "_", self.label).strip("_")


def default_cases(delta_ts=(2, 4, 6, 8, 10), ks=(0, 2, 4, 6, 8)):
    """The paper's strategies: the reference, Clock_DHW and VGrid_var at each delta T
    (relative to 55 degC), MPC12 and MPC24 with the upper comfort bound 60 + k degC."""
    cases = [Case("Reference", "Reference", None, "reference", {})]
    for dt in delta_ts:
        cases.append(Case("Clock_DHW", f"Clock_DHW dT={dt:g}", dt, "clock_dhw", {"delta_T": dt}))
    for dt in delta_ts:
        cases.append(Case("VGrid_var", f"VGrid_var dT={dt:g}", dt, "vgrid_var", {"delta_T": dt}))
    for name, n in (("MPC12", 48), ("MPC24", 96)):
        for k in ks:
            cases.append(Case(name, f"{name} k={k:g}", k, "market_mpc", {"N": n, "T_max": 60.0 + k}))
    return cases


def select_cases(spec, extra_settings=None):
    """Cases from a comma-separated list of families (reference, clock_dhw, vgrid_var, mpc12,
    mpc24) and user targets ("module:Class"); None means all the default cases."""
    cases = default_cases()
    if not spec:
        return cases
    families = {c.strategy.lower(): c.strategy for c in cases}
    chosen = []
    for item in (s.strip() for s in spec.split(",")):
        if not item:
            continue
        if item.lower() in families:
            chosen += [c for c in cases if c.strategy == families[item.lower()]]
        elif ":" in item:
            name = item.rsplit(":", 1)[1]
            chosen.append(Case(name, name, None, item, dict(extra_settings or {})))
        else:
            raise ValueError(f"unknown strategy {item!r}; known: {', '.join(sorted(families))}, "
                             "or a user controller as module:Class")
    return chosen


# --------------------------------------------------------------------------- one run

def run_dir(out, period, case):
    return Path(out) / period / case.slug


def run_one(case, period, out, seed, scenario_dir, weather=None):
    """Run one case (in a worker process).  Returns its summary row; never raises."""
    from . import run as nbh_run
    directory = run_dir(out, period, case)
    directory.mkdir(parents=True, exist_ok=True)
    row = {"strategy": case.strategy, "period": period, "label": case.label, "number": case.number}
    t0 = time.perf_counter()
    try:
        metrics = nbh_run.run_case(case.target, case.settings, period, directory, seed=seed,
                                   scenario_dir=scenario_dir, weather=weather)
        row.update({k: metrics.get(k) for k in METRIC_KEYS})
        row["status"] = "ok"
    except BaseException as e:  # a failed run must not take the others down
        if isinstance(e, KeyboardInterrupt):
            raise
        text = "".join(traceback.format_exception_only(type(e), e)).strip()
        (directory / "error.json").write_text(json.dumps(
            {"error": text, "traceback": traceback.format_exc(), "case": asdict(case), "period": period,
             "seed": seed}, indent=2))
        row["status"] = text.replace("\n", " ")[:500]
    row["wall_s"] = row.get("wall_s") or time.perf_counter() - t0
    return row


def completed_row(case, period, out):
    """The summary row of a run already completed in ``out``, or None."""
    path = run_dir(out, period, case) / "metrics.json"
    if not path.is_file():
        return None
    try:
        metrics = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    row = {"strategy": case.strategy, "period": period, "label": case.label, "number": case.number}
    row.update({k: metrics.get(k) for k in METRIC_KEYS})
    row["status"] = "ok"
    return row


# --------------------------------------------------------------------------- the sweep

def execute(cases, periods, out, seed=0, dask=None, workers=None, progress=True, weather=None):
    """Run every (case, period) not yet done in ``out``; return all summary rows.

    dask : address of a Dask scheduler ("tcp://127.0.0.1:8786"), a distributed.Client,
           or None for a local process pool with ``workers`` processes (default: every core).
    """
    from . import run as nbh_run
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)
    # Scenarios first, once per period, so that workers only read them.
    scenarios = {p: nbh_run.ensure_scenario(p, seed, out / "scenarios", weather) for p in periods}
    rows, todo = [], []
    for period in periods:
        for case in cases:
            done = completed_row(case, period, out)
            (rows if done else todo).append(done or (case, period))
    bar = _Progress(len(todo), len(rows), enabled=progress)
    try:
        if todo:
            rows += list(_dispatch(todo, out, seed, scenarios, dask, workers, bar, weather))
    finally:
        bar.close()
    order = {(c.label, p): i for i, (p, c) in enumerate((p, c) for p in periods for c in cases)}
    rows.sort(key=lambda r: order.get((r["label"], r["period"]), len(order)))
    add_coordinates(rows)
    return rows


def _dispatch(todo, out, seed, scenarios, dask, workers, bar, weather):
    args = [(case, period, str(out), seed, str(scenarios[period]), weather) for case, period in todo]
    if dask is not None:
        from distributed import Client, as_completed
        client = dask if isinstance(dask, Client) else Client(dask)
        try:
            futures = [client.submit(run_one, *a, pure=False) for a in args]
            for fut in as_completed(futures):
                row = fut.result()
                bar.update(row)
                yield row
        finally:
            if client is not dask:
                client.close()
        return
    import concurrent.futures as cf
    import multiprocessing
    workers = workers or os.cpu_count() or 1
    # spawn: each worker starts a clean interpreter, so libpyctrl and numpy
    # never see a forked copy of the parent's state.
    with cf.ProcessPoolExecutor(max_workers=workers, mp_context=multiprocessing.get_context("spawn")) as pool:
        futures = [pool.submit(run_one, *a) for a in args]
        for fut in cf.as_completed(futures):
            row = fut.result()
            bar.update(row)
            yield row


class _Progress:
    """Runs done, runs failed and the time left, on one line (tqdm if available)."""

    def __init__(self, total, skipped, enabled=True):
        self.total, self.done, self.failed = total, 0, 0
        self.t0 = time.perf_counter()
        self.bar = None
        if enabled and total:
            try:
                from tqdm import tqdm
                self.bar = tqdm(total=total, unit="run", desc="sweep", dynamic_ncols=True)
                if skipped:
                    self.bar.write(f"{skipped} runs already done in the output directory, not redone")
            except ImportError:
                pass

    def update(self, row):
        self.done += 1
        self.failed += row.get("status") != "ok"
        if self.bar is not None:
            self.bar.set_postfix(failed=self.failed)
            self.bar.update(1)

    def close(self):
        if self.bar is not None:
            self.bar.close()


def add_coordinates(rows):
    """Add x and y (see the module docstring) to each row, against its period's reference."""
    refs = {r["period"]: r for r in rows if r["strategy"] == "Reference" and r["status"] == "ok"}
    for r in rows:
        ref = refs.get(r["period"])
        r["x"] = r["y"] = None
        if ref is None or r["status"] != "ok":
            continue
        use_ref = ref["consumption_kwh"]
        loss_ref = ref["pv_curtailed_kwh"] + ref["ohmic_loss_kwh"]
        loss = r["pv_curtailed_kwh"] + r["ohmic_loss_kwh"]
        r["x"] = (r["consumption_kwh"] - use_ref) / use_ref
        r["y"] = (loss_ref - loss) / use_ref
    return rows


# --------------------------------------------------------------------------- results

SUMMARY_COLUMNS = ("strategy", "period", "label", "number") + METRIC_KEYS + ("x", "y", "status")


def write_summary(rows, out):
    """summary.csv and summary.md in ``out``."""
    import csv
    out = Path(out)
    with open(out / "summary.csv", "w", newline="") as f:
        w = csv.DictWriter(f, fieldnames=SUMMARY_COLUMNS, extrasaction="ignore")
        w.writeheader()
        for r in rows:
            w.writerow({k: ("" if r.get(k) is None else r.get(k)) for k in SUMMARY_COLUMNS})
    shown = ("period", "label", "consumption_kwh", "pv_curtailed_kwh", "ohmic_loss_kwh", "max_voltage_v",
             "inverter_trips", "dhw_cold_draws", "x", "y", "status")
    lines = ["| " + " | ".join(shown) + " |", "|" + "---|" * len(shown)]
    for r in rows:
        lines.append("| " + " | ".join(_fmt(r.get(k), k) for k in shown) + " |")
    (out / "summary.md").write_text("\n".join(lines) + "\n")


def _fmt(v, key):
    if v is None:
        return ""
    if isinstance(v, float):
        if key in ("x", "y"):
            return f"{100 * v:+.2f} %"
        return f"{v:.2f}" if math.isfinite(v) else str(v)
    return str(v)


COLOURS = {"Reference": "black", "Clock_DHW": "tab:orange", "VGrid_var": "tab:green", "MPC12": "tab:blue",
           "MPC24": "tab:red"}


def plot(rows, out):
    """One loss-benefit PNG per period: OUT/loss_benefit_<period>.png."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    paths = []
    for period in sorted({r["period"] for r in rows}):
        pts = [r for r in rows if r["period"] == period and r.get("x") is not None]
        if not pts:
            continue
        fig, ax = plt.subplots(figsize=(6.5, 5))
        lo = min(0.0, *(100 * r["x"] for r in pts), *(100 * r["y"] for r in pts))
        hi = max(0.5, *(100 * r["x"] for r in pts), *(100 * r["y"] for r in pts))
        pad = 0.05 * (hi - lo)
        ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], color="0.6", lw=1, ls="--", label="status quo")
        seen = set()
        for r in pts:
            colour = COLOURS.get(r["strategy"], "tab:purple")
            lab = r["strategy"] if r["strategy"] not in seen else None
            seen.add(r["strategy"])
            ax.scatter(100 * r["x"], 100 * r["y"], s=60, color=colour, label=lab, zorder=3,
                       edgecolor="white")
            if r.get("number") is not None:
                ax.annotate(f"{r['number']:g}", (100 * r["x"], 100 * r["y"]), textcoords="offset points",
                            xytext=(5, 4), fontsize=8, color=colour)
        ax.set_xlabel("relative increase of electricity use (% of reference use)")
        ax.set_ylabel("relative reduction of curtailment + ohmic losses (% of reference use)")
        ax.set_title(f"Loss-benefit space, {period}")
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
        fig.tight_layout()
        path = Path(out) / f"loss_benefit_{period}.png"
        fig.savefig(path, dpi=110)
        plt.close(fig)
        paths.append(path)
    return paths
