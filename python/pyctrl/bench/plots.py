# SPDX-License-Identifier: BSD-3-Clause
"""Plots of ``pyctrl bench coupling``: the paper's Figures 3/4 (time vs step) and Figure 1 (response).

matplotlib with the non-interactive Agg backend, imported only when a plot is drawn.
"""
from __future__ import annotations

from pathlib import Path

from .. import _atomic

STYLE = {
    "native": dict(color="tab:blue", marker="o"),
    "pyctrl": dict(color="tab:green", marker="s"),
    "pyctrl_inprocess": dict(color="tab:olive", marker="s", linestyle="--"),
    "spawn": dict(color="tab:red", marker="^"),
    "fmu": dict(color="tab:purple", marker="D"),
    "restart": dict(color="tab:brown", marker="v"),
    # OpenModelica: dashed, the same colours as their pyctrl-sim counterparts.
    "omc_native": dict(color="tab:blue", marker="o", linestyle="--", markerfacecolor="white"),
    "omc_pyctrl": dict(color="tab:green", marker="s", linestyle="--", markerfacecolor="white"),
    "omc_buildings": dict(color="tab:pink", marker="P", linestyle="--"),
}


def _pyplot():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def coupling_plots(report: dict, folder: Path, prefix: str = "coupling_") -> list:
    """``<prefix><model>.png`` for every model of the report; returns the paths written."""
    plt = _pyplot()
    cfg = report["config"]
    labels = report["labels"]
    paths = []
    for model in cfg["models"]:
        rows = [r for r in report["results"] if r["model"] == model]
        if not rows:
            continue
        fig, ax = plt.subplots(figsize=(7.5, 5.0))
        any_extrapolated = False
        for method in cfg["methods"]:
            mine = sorted((r for r in rows if r["method"] == method), key=lambda r: r["step_s"])
            if not mine:
                continue
            steps = [r["step_s"] for r in mine]
            walls = [r["wall_s"] for r in mine]
            style = dict(STYLE.get(method, {}))
            ax.plot(steps, walls, label=labels.get(method, method), **style)
            # Extrapolated points: hollow markers over the line.
            ext = [(s, w) for s, w, r in zip(steps, walls, mine) if r["extrapolated"]]
            if ext:
                any_extrapolated = True
                ax.plot([s for s, _ in ext], [w for _, w in ext], linestyle="none", marker=style.get("marker", "o"),
                        markersize=11, markerfacecolor="none", markeredgecolor=style.get("color", "k"))
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("communication step (s)")
        ax.set_ylabel(f"wall time for {cfg['days']:g} days (s)")
        states = rows[0]["states"]
        ax.set_title(f"{model} ({states} states): median of {cfg['repeat']} run(s)")
        ax.set_xticks(sorted({r["step_s"] for r in rows}))
        ax.get_xaxis().set_major_formatter(plt.matplotlib.ticker.ScalarFormatter())
        ax.grid(True, which="both", alpha=0.3)
        ax.legend(fontsize=8, loc="best")
        if any_extrapolated:
            fig.text(0.01, 0.01, f"hollow markers: measured over at most {cfg['max_calls']} exchanges and "
                                 f"extrapolated linearly to {cfg['days']:g} days", fontsize=7)
        fig.tight_layout(rect=(0, 0.03, 1, 1))
        path = Path(folder) / f"{prefix}{model}.png"
        _atomic.savefig(fig, path, dpi=120)
        plt.close(fig)
        paths.append(path)
    return paths


def figure1(data: dict, path: Path, days: float) -> Path:
    """Zone temperatures (top) and total heat input (bottom) against time in days, one colour per model.

    ``data`` maps a model name to columns time, T_out, T1..T3, Q1..Q3 (as
    read from a pyctrl-sim result).
    """
    plt = _pyplot()
    colours = {"building": "tab:green", "hydronic": "tab:red"}
    fig, (ax_t, ax_q) = plt.subplots(2, 1, figsize=(9, 6), sharex=True)
    outdoor_drawn = False
    for model, cols in data.items():
        c = colours.get(model, None)
        d = cols["time"] / 86400.0
        ax_t.plot(d, cols["T1"], color=c, lw=1.0, label=f"{model}: zone 1")
        ax_t.plot(d, cols["T3"], color=c, lw=0.6, alpha=0.6, linestyle=":", label=f"{model}: zone 3")
        q = (cols["Q1"] + cols["Q2"] + cols["Q3"]) / 1000.0
        if model == "building":
            # Ideal heaters: the heat is the held command times the rating.
            ax_q.step(d, q, where="post", color=c, lw=0.8, label=model)
        else:
            # Radiators: a continuous output, sampled every step.
            ax_q.plot(d, q, color=c, lw=0.8, label=f"{model} (radiators, at the samples)")
        if not outdoor_drawn:
            ax_t.plot(d, cols["T_out"], color="0.5", lw=0.6, label="outdoor")
            outdoor_drawn = True
    ax_t.axhline(20.0, color="k", lw=0.5, linestyle="--")
    ax_t.axhline(21.0, color="k", lw=0.5, linestyle="--")
    ax_t.set_ylabel("temperature (degC)")
    ax_t.legend(fontsize=7, ncol=3, loc="lower right")
    ax_t.set_title("Hysteresis 20/21 degC in Python, 900 s communication step")
    ax_q.set_ylabel("heat input, 3 zones (kW)")
    ax_q.set_xlabel("time (days)")
    ax_q.set_xlim(0, days)
    ax_q.legend(fontsize=7, loc="upper right")
    fig.tight_layout()
    _atomic.savefig(fig, path, dpi=120)
    plt.close(fig)
    return Path(path)


def report_from_csv(path: Path, days: float = 7.0, run: str = "") -> dict:
    """A report dict (enough for :func:`coupling_plots`) from a ``coupling.csv``.

    Lets the figures be redrawn from a CSV that merges several runs (docs/coupling.csv, whose
    column ``run`` names the run): where a (model, method, step) appears more than once, the
    first row counts.
    """
    import csv

    with open(path, newline="", encoding="ascii") as f:
        rows = list(csv.DictReader(f))
    if run:
        rows = [r for r in rows if r.get("run") == run]
        if not rows:
            raise ValueError(f"no rows with run = {run!r}")
    seen = set()
    first = []
    for r in rows:
        key = (r["model"], r["method"], float(r["step_s"]))
        if key not in seen:
            seen.add(key)
            first.append(r)
    rows = first
    results, models, methods = [], [], []
    for r in rows:
        results.append({"model": r["model"], "method": r["method"], "step_s": float(r["step_s"]),
                        "wall_s": float(r["wall_s"]), "states": int(r["states"]), "runs": int(r["runs"]),
                        "extrapolated": r["extrapolated"] == "true"})
        if r["model"] not in models:
            models.append(r["model"])
        if r["method"] not in methods:
            methods.append(r["method"])
    from . import methods as M

    order = [m for m in M.METHODS if m in methods] + [m for m in methods if m not in M.METHODS]
    max_calls = min((int(r["calls"]) for r in rows if r["extrapolated"] == "true"), default=0)
    runs = sorted({x["runs"] for x in results})
    return {"config": {"models": models, "methods": order, "days": days,
                       "repeat": runs[0] if len(runs) == 1 else f"{runs[0]}-{runs[-1]}", "max_calls": max_calls},
            "results": results, "labels": {n: M.METHODS[n].label for n in order if n in M.METHODS}}


def _main(argv=None) -> int:
    import argparse
    import sys

    ap = argparse.ArgumentParser(prog="python -m pyctrl.bench.plots",
                                 description="Redraw coupling_<model>.png from a coupling.csv.")
    ap.add_argument("csv", help="a coupling.csv (pyctrl bench coupling, or several runs merged)")
    ap.add_argument("--days", type=float, default=7.0, help="simulated days of the runs (default 7)")
    ap.add_argument("--run", default="", help="only the rows whose column 'run' has this value")
    ap.add_argument("--prefix", default="coupling_", help="file names <prefix><model>.png (default coupling_)")
    ap.add_argument("--output", "-o", required=True, help="folder for the PNG files")
    args = ap.parse_args(argv)
    try:
        report = report_from_csv(Path(args.csv), args.days, args.run)
    except (OSError, KeyError, ValueError) as e:
        print(f"python -m pyctrl.bench.plots: {args.csv}: {e}", file=sys.stderr)
        return 1
    try:
        Path(args.output).mkdir(parents=True, exist_ok=True)
        paths = coupling_plots(report, Path(args.output), args.prefix)
    except OSError as e:
        print(f"python -m pyctrl.bench.plots: --output {args.output}: {e}", file=sys.stderr)
        return 1
    for p in paths:
        print(p)
    return 0


if __name__ == "__main__":
    raise SystemExit(_main())
