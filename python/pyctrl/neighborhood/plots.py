# SPDX-License-Identifier: BSD-3-Clause
"""A day of the neighbourhood, as a picture: feeder voltages, PV and tank temperatures.

``pyctrl neighborhood plot-day RUN_DIR [--day N] --output FILE.png`` draws it from a run
directory written by ``pyctrl neighborhood run`` (its timeseries.npz and scenario).
"""
from pathlib import Path

import numpy as np

V_TRIP = 253.0


def _block(result, name):
    k = 1
    cols = []
    while f"{name}[{k}]" in result:
        cols.append(result[f"{name}[{k}]"])
        k += 1
    return np.column_stack(cols)


def plot_day(run_dir, output, day=None, title=None):
    """Draw day ``day`` (0 = the first simulated day; None = the day of the highest voltage)
    of the run in ``run_dir`` to ``output``."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .run import load_timeseries
    from .scenario import read_scenario
    import json

    run_dir = Path(run_dir)
    r = load_timeseries(run_dir)
    record = json.loads((run_dir / "run.json").read_text())
    if "T_top[1]" not in r:
        raise ValueError(f"{run_dir}: a long run keeps only the neighbourhood's sums and totals "
                         "(run.json: \"columns\": \"long-run\"), not the dwellings' rows this plot draws; "
                         "run the days you want to see as their own period")
    scenario = read_scenario(record["scenario"])
    t = r["time"]
    if day is None:  # the day the feeder's voltage peaks: where curtailment happens
        vmax = _block(r, "V").max(axis=1)
        day = int((t[int(np.argmax(vmax))] - t[0]) // 86400.0)
    t0 = t[0] + 86400.0 * day
    sel = (t >= t0) & (t <= t0 + 86400.0)
    if not sel.any():
        raise ValueError(f"day {day} is outside the run ({(t[-1] - t[0]) / 86400:.1f} days)")
    hours = (t[sel] - t0) / 3600.0
    V = _block(r, "V")[sel]
    P_pv = _block(r, "P_pv")[sel].sum(axis=1) / 1e3
    st = scenario["time"]
    idx = np.clip(np.searchsorted(st, t[sel] + 1e-6, side="right") - 1, 0, len(st) - 1)
    P_avail = scenario.block("P_pv_avail")[idx].sum(axis=1) / 1e3
    P_use = (_block(r, "P_hp")[sel].sum(axis=1) + _block(r, "P_load")[sel].sum(axis=1)) / 1e3
    T_top = _block(r, "T_top")[sel]
    on = _block(r, "pv_on")[sel]

    fig, ax = plt.subplots(3, 1, sharex=True, figsize=(9, 8))
    ax[0].fill_between(hours, V.min(axis=1), V.max(axis=1), color="tab:blue", alpha=0.25,
                       label="all 33 connections (min-max)")
    ax[0].plot(hours, V[:, -1], color="tab:blue", lw=1, label="dwelling 33 (node 34)")
    far = V.max(axis=0).argmax()
    ax[0].plot(hours, V[:, far], color="tab:purple", lw=1, label=f"dwelling {far + 1} (highest)")
    ax[0].axhline(V_TRIP, color="tab:red", ls="--", lw=1, label="253 V: inverters trip")
    ax[0].set_ylabel("voltage (V)")
    ax[0].legend(fontsize=7, loc="lower left", ncol=2)
    ax[1].plot(hours, P_avail, color="tab:orange", lw=1, ls="--", label="PV available")
    ax[1].plot(hours, P_pv, color="tab:orange", lw=1.5, label="PV injected")
    ax[1].plot(hours, P_use, color="tab:gray", lw=1, label="heat pumps + households")
    tripped = (on < 0.5).sum(axis=1)
    if tripped.max() > 0:
        ax2 = ax[1].twinx()
        ax2.step(hours, tripped, where="post", color="tab:red", lw=0.8, alpha=0.7)
        ax2.set_ylabel("inverters tripped", color="tab:red")
        ax2.set_ylim(0, int(tripped.max()) * 1.1)
        from matplotlib.ticker import MaxNLocator

        ax2.yaxis.set_major_locator(MaxNLocator(integer=True))  # a count of inverters: no fractions
    else:  # no axis of zeros: the legend says it
        ax[1].plot([], [], " ", label="no inverter tripped this day")
    ax[1].set_ylabel("power, all dwellings (kW)")
    ax[1].legend(fontsize=7, loc="upper left")
    ax[2].plot(hours, T_top, color="tab:green", lw=0.5, alpha=0.5)
    ax[2].plot(hours, T_top.mean(axis=1), color="black", lw=1.5, label="mean of the 33 tanks")
    ax[2].axhspan(53, 55, color="0.85", label="reference band 53-55 degC")
    ax[2].set_ylabel("tank top temperature (degC)")
    ax[2].set_xlabel("hour of the day")
    ax[2].legend(fontsize=7, loc="lower left")
    ax[2].set_xlim(0, 24)
    import datetime as _dt

    from .periods import CALENDAR_YEAR

    date = _dt.date(CALENDAR_YEAR, 1, 1) + _dt.timedelta(days=int(t0 // 86400.0))
    fig.suptitle(title or f"{record['strategy']}, {record['period']}, day {day + 1} "
                          f"({date.day} {date.strftime('%B')} of the typical year)")
    fig.tight_layout()
    from .._atomic import savefig
    try:
        savefig(fig, output, dpi=100)
    finally:
        plt.close(fig)
    return Path(output)


_COLOURS = {"Reference": "black", "Clock_DHW": "tab:orange", "VGrid_var": "tab:green", "MPC12": "tab:blue",
            "MPC24": "tab:red"}


def _pm_text(m, h, scale, fmt):
    if m is None:
        return "?"
    return f"{scale * m:{fmt}}" + ("" if h is None else f" ± {scale * h:.1f}")


def plot_loss_benefit_stats(summary, out, seeds, suffix=""):
    """One PNG per period, OUT/loss_benefit_<period><suffix>.png, from
    :func:`pyctrl.neighborhood.stats.summarise`: left, the loss-benefit space with each
    strategy's mean over seeds and its 95 % t-interval in x and in y as error bars, y on the
    paper's axis (% of the reference's use) and, beside each point, the same cut as a share
    of the reference's losses (the other reading: it is not y); middle, the net saving y - x
    with its interval, strategy by strategy (merged identical runs once); right, comfort:
    each strategy's unmet DHW energy minus the reference's (kWh below 45 degC, paired over
    seeds, 95 % interval) with its mean cold draws."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from .._atomic import savefig

    paths = []
    for period in dict.fromkeys(e["period"] for e in summary):
        pts = [e for e in summary if e["period"] == period and e["x"] is not None]
        if not pts:
            continue
        fig, (ax, bx, cx) = plt.subplots(1, 3, figsize=(17, 5.4), gridspec_kw={"width_ratios": [1.15, 1, 0.9]})
        vals = [100 * e[k] for e in pts for k in ("x", "y")]
        lo, hi = min(0.0, *vals), max(0.5, *vals)
        pad = 0.08 * (hi - lo)
        ax.plot([lo - pad, hi + pad], [lo - pad, hi + pad], color="0.6", lw=1, ls="--", label="status quo")
        seen = {}
        labels = []
        for e in pts:
            c = "black" if e["reference"] else _COLOURS.get(e["strategy"], "tab:purple")
            lab = e["strategy"] if e["strategy"] not in seen else None
            # The members of a family often lie within a marker of each other: the first is a
            # filled dot, each next one a ring 2.5 pt wider, drawn under it, so that points on
            # top of each other show as concentric rings (none hides another; none is moved).
            i = seen[e["strategy"]] = seen.get(e["strategy"], -1) + 1
            xe = None if e["x_half"] is None else 100 * e["x_half"]
            ye = None if e["y_half"] is None else 100 * e["y_half"]
            ax.errorbar(100 * e["x"], 100 * e["y"], xerr=xe, yerr=ye, fmt="o", ms=5 + 2.5 * i, color=c, ecolor=c,
                        mfc=c if i == 0 else "none", mew=1.0, elinewidth=0.8, capsize=2, alpha=0.9, label=lab,
                        zorder=5 if e["reference"] else 4 - 0.1 * i)
            text = ""
            if e.get("number") is not None and not e["reference"]:
                text = e["label"].split(" ", 1)[1].split("=", 1)[1] if len(e["members"]) > 1 else f"{e['number']:g}"
            if e.get("y_loss_share") is not None and not e["reference"]:
                # the second reading, labelled as such so that it is never read off the y axis
                text += f" [{100 * e['y_loss_share']:+.0f} % of losses]"
            if text:
                labels.append((100 * e["x"], 100 * e["y"], text.strip(), c))
        ax.set_xlabel("x: relative increase of electricity use (% of reference use)")
        ax.set_ylabel("y: reduction of curtailment + ohmic losses (% of ref. use)")
        ax.set_title(f"{period}: mean over {len(seeds)} seeds, 95 % t-intervals; a family's members as dot and\n"
                     "wider rings (lowest dT or k the dot); [...]: the cut as a share of the reference's losses, not y",
                     fontsize=9)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=8, loc="best")
        rest = [e for e in pts if not e["reference"]]
        ypos = list(range(len(rest)))[::-1]
        for yp, e in zip(ypos, rest):
            c = _COLOURS.get(e["strategy"], "tab:purple")
            err = None if e["net_half"] is None else 100 * e["net_half"]
            bx.errorbar(100 * e["net"], yp, xerr=err, fmt="o", color=c, ecolor=c, capsize=3)
            d = e.get("dhw_unmet_vs_ref")
            if d is not None:
                h = e.get("dhw_unmet_vs_ref_half")
                cx.errorbar(d, yp, xerr=h, fmt="s", color=c, ecolor=c, capsize=3)
                draws = e.get("dhw_cold_draws")
                cx.annotate("" if draws is None else f"{draws:.0f} cold draws", (d, yp), textcoords="offset points",
                            xytext=(4, 4), fontsize=6, color=c)
        bx.axvline(0.0, color="0.6", ls="--", lw=1)
        bx.set_yticks(ypos)
        bx.set_yticklabels([e["label"] for e in rest], fontsize=7)
        bx.set_xlabel("net saving y - x (% of reference use), mean ± 95 % interval")
        bx.grid(alpha=0.3, axis="x")
        ref = next((e for e in pts if e["reference"]), None)
        cx.axvline(0.0, color="0.6", ls="--", lw=1)
        cx.set_yticks(ypos)
        cx.set_yticklabels([])
        cx.set_ylim(bx.get_ylim())
        ref_text = "" if ref is None or ref.get("dhw_unmet_kwh") is None else (
            f"\nreference: {_pm_text(ref['dhw_unmet_kwh'], ref.get('dhw_unmet_kwh_half'), 1.0, '.1f')} kWh, "
            f"{_pm_text(ref.get('dhw_cold_draws'), ref.get('dhw_cold_draws_half'), 1.0, '.0f')} cold draws")
        cx.set_xlabel("unmet DHW minus the reference's (kWh < 45 degC)")
        cx.set_title("comfort: > 0 is colder than the reference" + ref_text, fontsize=8)
        cx.grid(alpha=0.3, axis="x")
        fig.tight_layout()
        from .sweep import place_labels

        place_labels(ax, labels, 7)
        path = Path(out) / f"loss_benefit_{period}{suffix}.png"
        try:
            savefig(fig, path, dpi=100)
        finally:
            plt.close(fig)
        paths.append(path)
    return paths
