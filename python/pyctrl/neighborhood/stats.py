# SPDX-License-Identifier: BSD-3-Clause
"""Statistics over occupant seeds: each strategy's x, y and net saving as a mean with a 95 %
interval, identical runs merged, and the paper's claims tested on paired differences.

Every seed is its own scenario (occupants, their draws and the PV sized on them), and every
strategy runs on every seed, so two strategies are compared on the *same* seeds: the paired
difference d_s = net_A(s) - net_B(s) removes what the seed does to both.

Interval (:func:`t_interval`): mean +- t_{0.975, n-1} * s / sqrt(n), Student's t with n - 1
degrees of freedom and s the sample standard deviation (ddof = 1).  With one seed there is no
interval (half-width None).

Claims (:func:`claims`): each is a one-sided statement ("A nets more than B", "x stays
below 1 %"), decided from the paired differences by a two-sided paired t-test at
:data:`ALPHA` = 0.05 (equivalently: the 95 % t-interval of the mean difference):

- **holds**: the interval lies entirely on the claimed side;
- **does not hold**: it lies entirely on the other side;
- **not distinguishable**: it contains the threshold (or fewer than 2 seeds, or every
  difference is exactly 0: the two are the same run).

Merging (:func:`merge_identical`): cases of one family whose runs issued the same command
sequence (``mpc.commands_sha256`` in metrics.json, a hash of every command vector the MPC
returned in the window) in every seed of a period are the same run of a deterministic plant
on the same scenario, so they are shown once, labelled with every member ("MPC24 k=0,2,4,6,8").
The MPC's ``upper_bound_plans`` (plans whose predicted temperature reaches T_max) says why:
when the bound never binds, a larger T_max does not change a convex QP's optimum.
"""
import math
import re

from ..errors import SettingsError

LEVEL = 0.95
ALPHA = 1.0 - LEVEL
#: Claim thresholds, in % of the reference's use unless said otherwise.
BARELY_PCT = 1.0          #: "barely increases consumption": x below +1 %
LOSS_CUT_PCT = {"winter": 7.0, "summer": 9.0}   #: "more than 7 %" / "almost 10 %" (taken as >= 9 %)
SEED_MAX = 10 ** 6


def parse_seeds(text):
    """"0-9", "0,3,5-7", "4" -> a sorted list of distinct seeds; a :class:`SettingsError` naming
    the bad part otherwise."""
    if isinstance(text, int) and not isinstance(text, bool):
        text = str(text)
    if not isinstance(text, str) or not text.strip():
        raise SettingsError(f"--seeds {text!r} names no seed; give e.g. 0-9 or 0,3,5-7")
    seeds = set()
    for part in text.split(","):
        part = part.strip()
        m = re.fullmatch(r"(\d+)(?:\s*-\s*(\d+))?", part)
        if not m:
            raise SettingsError(f"--seeds {text!r}: {part!r} is not a seed (a whole number 0 or more) "
                                "or a range A-B")
        a = int(m.group(1))
        b = int(m.group(2)) if m.group(2) is not None else a
        if b < a:
            raise SettingsError(f"--seeds {text!r}: range {part!r} runs backwards; write {b}-{a}")
        if b - a >= SEED_MAX:
            raise SettingsError(f"--seeds {text!r}: range {part!r} has more than {SEED_MAX} seeds")
        seeds.update(range(a, b + 1))
    return sorted(seeds)


def t_quantile(n, level=LEVEL):
    """t_{(1+level)/2, n-1}; None for n < 2."""
    if n < 2:
        return None
    from scipy.stats import t

    return float(t.ppf(0.5 + level / 2.0, n - 1))


def t_interval(values, level=LEVEL):
    """(mean, half-width, n) of ``values`` (None entries dropped); half-width None for n < 2."""
    v = [float(x) for x in values if x is not None and math.isfinite(float(x))]
    n = len(v)
    if n == 0:
        return None, None, 0
    mean = sum(v) / n
    if n < 2:
        return mean, None, n
    s = math.sqrt(sum((x - mean) ** 2 for x in v) / (n - 1))
    return mean, t_quantile(n, level) * s / math.sqrt(n), n


def paired_test(a, b, level=LEVEL):
    """Paired t-test of a - b over seeds (dicts seed -> value; only seeds in both count).

    Returns {"n", "mean", "half", "lo", "hi", "p", "identical"}: the mean difference with its
    t-interval, the two-sided p-value (None when undefined), and whether every difference is 0.
    """
    seeds = sorted(s for s in a if s in b and a[s] is not None and b[s] is not None)
    d = [float(a[s]) - float(b[s]) for s in seeds]
    mean, half, n = t_interval(d, level)
    out = {"n": n, "mean": mean, "half": half, "lo": None, "hi": None, "p": None,
           "identical": n > 0 and all(x == 0.0 for x in d), "seeds": seeds}
    if half is not None:
        out["lo"], out["hi"] = mean - half, mean + half
        sd = half / t_quantile(n, level) * math.sqrt(n)
        if sd > 0:
            from scipy.stats import t

            out["p"] = float(2.0 * t.sf(abs(mean) / (sd / math.sqrt(n)), n - 1))
    return out


def verdict(test, threshold=0.0, above=True):
    """"holds", "does not hold" or "not distinguishable" for the claim "mean difference >
    threshold" (``above``) or "< threshold" (not ``above``), from the test's interval."""
    if test["identical"] or test["lo"] is None:
        return "not distinguishable"
    lo, hi = test["lo"], test["hi"]
    if lo > threshold:
        return "holds" if above else "does not hold"
    if hi < threshold:
        return "does not hold" if above else "holds"
    return "not distinguishable"


# --------------------------------------------------------------------------- rows

def loss_kwh(r):
    return r["pv_curtailed_kwh"] + r["ohmic_loss_kwh"]


def _ok(r):
    return r.get("status") == "ok" and r.get("x") is not None and r.get("y") is not None


def per_seed(rows):
    """{(period, label): {seed: row}} of the finished rows with coordinates."""
    table = {}
    for r in rows:
        if _ok(r):
            table.setdefault((r["period"], r["label"]), {})[int(r.get("seed") or 0)] = r
    return table


def merge_identical(rows):
    """Groups of labels per period that are the same run in every seed (see the module
    docstring).  Returns {period: [[label, ...], ...]}, one list per distinct run, in row order;
    only families whose rows carry a command hash can merge."""
    table = per_seed(rows)
    groups = {}
    order = []
    for r in rows:
        key = (r["period"], r["label"])
        if key not in order and key in table:
            order.append(key)
    for period in dict.fromkeys(p for p, _ in order):
        labels = [lab for p, lab in order if p == period]
        done, out = set(), []
        for lab in labels:
            if lab in done:
                continue
            group = [lab]
            a = table[(period, lab)]
            for other in labels:
                if other == lab or other in done:
                    continue
                b = table[(period, other)]
                fam_a = next(iter(a.values()))["strategy"]
                fam_b = next(iter(b.values()))["strategy"]
                if fam_a != fam_b or set(a) != set(b):
                    continue
                if all(a[s].get("mpc_commands_sha256") and
                       a[s].get("mpc_commands_sha256") == b[s].get("mpc_commands_sha256") for s in a):
                    group.append(other)
            done.update(group)
            out.append(group)
        groups[period] = out
    return groups


def merged_label(group, rows_by_label):
    """"MPC24 k=0,2,4" for a group of labels of one family; the label itself for one."""
    if len(group) == 1:
        return group[0]
    first = next(iter(rows_by_label[group[0]].values()))
    nums = [next(iter(rows_by_label[g].values())).get("number") for g in group]
    if all(n is not None for n in nums):
        name = "k" if first["strategy"].startswith("MPC") else "dT"
        return f"{first['strategy']} {name}={','.join(f'{n:g}' for n in nums)}"
    return " = ".join(group)


def summarise(rows, level=LEVEL):
    """One entry per distinct run and period: strategy, label (merged), members, number, n
    seeds, and mean/half-width of x, y, net (= y - x), all as fractions of the reference's use,
    plus the mean of some diagnostics.  Identical runs are merged (:func:`merge_identical`)."""
    table = per_seed(rows)
    out = []
    for period, groups in merge_identical(rows).items():
        by_label = {lab: table[(period, lab)] for g in groups for lab in g}
        for g in groups:
            runs = by_label[g[0]]
            first = next(iter(runs.values()))
            seeds = sorted(runs)
            e = {"period": period, "strategy": first["strategy"], "label": merged_label(g, by_label),
                 "members": list(g), "number": first.get("number"), "reference": bool(first.get("reference")),
                 "n": len(seeds), "seeds": seeds}
            for name, f in (("x", lambda r: r["x"]), ("y", lambda r: r["y"]),
                            ("net", lambda r: r["y"] - r["x"]), ("x_uncorrected", lambda r: r.get("x_uncorrected"))):
                m, h, _ = t_interval([f(runs[s]) for s in seeds], level)
                e[name], e[name + "_half"] = m, h
            for k in ("consumption_kwh", "pv_curtailed_kwh", "ohmic_loss_kwh", "dhw_cold_draws",
                      "mpc_upper_bound_plans", "mpc_fallbacks", "mpc_bias_mean_k",
                      "mpc_delivered_over_cleared"):
                vals = [runs[s].get(k) for s in seeds if isinstance(runs[s].get(k), (int, float))]
                e[k] = sum(vals) / len(vals) if vals else None
                if k == "mpc_upper_bound_plans" and vals:
                    e["mpc_upper_bound_plans_max"] = max(vals)
            out.append(e)
    return out


# --------------------------------------------------------------------------- claims

def _net(runs):
    return {s: r["y"] - r["x"] for s, r in runs.items()}


def _family(table, period, strategy):
    """{label: {seed: row}} of one family in one period."""
    return {lab: runs for (p, lab), runs in table.items()
            if p == period and next(iter(runs.values()))["strategy"] == strategy}


def _best(fam):
    """The label of the family member with the highest mean net saving over seeds (chosen on
    the means, before any test), or None."""
    best, val = None, -math.inf
    for lab, runs in fam.items():
        m, _, _ = t_interval(_net(runs).values())
        if m is not None and m > val:
            best, val = lab, m
    return best


def _pct(v):
    return None if v is None else 100.0 * v


def claims(rows, level=LEVEL):
    """The paper's claims (the README's list), each with its test and verdict.

    "Best" members of a family are picked on the mean net saving over seeds, then compared on
    paired differences over the same seeds.  Returns a list of dicts: claim, period, compared,
    verdict, and the test's mean, lo, hi (in % of the reference's use, or % of the reference's
    losses for the loss cut), n, p.
    """
    raw = per_seed(rows)
    table = {}  # identical runs once, under their merged label
    for period, groups in merge_identical(rows).items():
        by_label = {lab: raw[(period, lab)] for g in groups for lab in g}
        for g in groups:
            table[(period, merged_label(g, by_label))] = raw[(period, g[0])]
    periods = list(dict.fromkeys(p for p, _ in table))
    out = []

    def add(claim, period, compared, test, v, unit="% of reference use", scale=100.0):
        out.append({"claim": claim, "period": period, "compared": compared, "verdict": v,
                    "mean": None if test["mean"] is None else scale * test["mean"],
                    "lo": None if test["lo"] is None else scale * test["lo"],
                    "hi": None if test["hi"] is None else scale * test["hi"],
                    "n": test["n"], "p": test["p"], "unit": unit})

    for period in periods:
        mpc24, mpc12 = _family(table, period, "MPC24"), _family(table, period, "MPC12")
        rules = {**_family(table, period, "Clock_DHW"), **_family(table, period, "VGrid_var")}
        ref = _family(table, period, "Reference")
        b24, b12, brule = _best(mpc24), _best(mpc12), _best(rules)
        if b24 and brule:
            t = paired_test(_net(mpc24[b24]), _net(rules[brule]), level)
            add("MPC24 outperforms all rule-based strategies (net saving y - x)", period,
                f"{b24} - {brule} (best rule)", t, verdict(t))
        if period == "summer" and brule:
            for lab in sorted(mpc24, key=lambda L: next(iter(mpc24[L].values())).get("number") or 0):
                t = paired_test(_net(mpc24[lab]), _net(rules[brule]), level)
                add("in summer only MPC24 k=8 outperforms every rule", period, f"{lab} - {brule}", t,
                    verdict(t))
        if b24:
            x = {s: r["x"] for s, r in mpc24[b24].items()}
            t = paired_test(x, {s: 0.0 for s in x}, level)
            add(f"MPC24 barely increases consumption (x < +{BARELY_PCT:g} %)", period, f"{b24}: x", t,
                verdict(t, BARELY_PCT / 100.0, above=False))
        if b24 and ref:
            refruns = next(iter(ref.values()))
            cut = {s: (loss_kwh(refruns[s]) - loss_kwh(r)) / loss_kwh(refruns[s])
                   for s, r in mpc24[b24].items() if s in refruns and loss_kwh(refruns[s]) > 0}
            t = paired_test(cut, {s: 0.0 for s in cut}, level)
            thr = LOSS_CUT_PCT.get(period)
            if thr is not None:
                add(f"MPC24 cuts curtailment + ohmic losses by more than {thr:g} % of the reference's",
                    period, f"{b24}: (L_R - L) / L_R", t, verdict(t, thr / 100.0), unit="% of reference losses")
        if b24 and b12:
            t = paired_test(_net(mpc24[b24]), _net(mpc12[b12]), level)
            add("MPC12 is worse than MPC24 (net saving)", period, f"{b24} - {b12}", t, verdict(t))
    return out


# --------------------------------------------------------------------------- text

def _pm(m, h, scale=100.0, fmt="+.2f"):
    if m is None:
        return ""
    if h is None:
        return f"{scale * m:{fmt}}"
    return f"{scale * m:{fmt}} ± {scale * h:.2f}"


def stats_markdown(summary, claim_rows, seeds, level=LEVEL):
    """The statistics and claims as Markdown (what stats.md holds)."""
    n = len(seeds)
    lines = [f"Seeds: {', '.join(map(str, seeds))} ({n}). Each value is the mean over seeds ± the half-width "
             f"of its {100 * level:g} % t-interval (Student's t, n - 1 = {n - 1} degrees of freedom), "
             "in % of the reference's electricity use of the same seed. net = y - x.", ""]
    lines += ["| period | strategy | x (%) | y (%) | net (%) | cold draws | upper bound binds (plans) |",
              "|---|---|---|---|---|---|---|"]
    for e in summary:
        ub = e.get("mpc_upper_bound_plans_max")
        lines.append(f"| {e['period']} | {e['label']} | {_pm(e['x'], e['x_half'])} | {_pm(e['y'], e['y_half'])} | "
                     f"{_pm(e['net'], e['net_half'])} | "
                     f"{'' if e['dhw_cold_draws'] is None else format(e['dhw_cold_draws'], '.1f')} | "
                     f"{'' if ub is None else f'max {ub:g}'} |")
    merged = [e for e in summary if len(e["members"]) > 1]
    if merged:
        lines += ["", "Merged (the same command sequence in every seed, so the same run): "
                  + "; ".join(f"{e['period']}: {', '.join(e['members'])}" for e in merged) + "."]
    lines += ["", f"Claims: paired differences over the same seeds; two-sided paired t-test at "
              f"alpha = {ALPHA:.2f} (the {100 * level:g} % interval of the mean difference). holds: the "
              "interval lies on the claimed side of the threshold; does not hold: on the other side; "
              "not distinguishable: it contains it.", "",
              "| claim | period | compared | mean difference [95 % interval] | p | verdict |",
              "|---|---|---|---|---|---|"]
    for c in claim_rows:
        iv = "" if c["mean"] is None else (f"{c['mean']:+.2f}" + (
            f" [{c['lo']:+.2f}, {c['hi']:+.2f}]" if c["lo"] is not None else "") + f" {c['unit']}")
        p = "" if c["p"] is None else (f"{c['p']:.3f}" if c["p"] >= 1e-3 else f"{c['p']:.1e}")
        lines.append(f"| {c['claim']} | {c['period']} | {c['compared']} | {iv} | {p} | **{c['verdict']}** |")
    return "\n".join(lines) + "\n"


def write_stats(rows, out, seeds):
    """stats.md, stats.csv and claims.csv in ``out``; returns (summary, claims)."""
    import csv
    import io
    from pathlib import Path

    from .. import _atomic

    out = Path(out)
    summary = summarise(rows)
    claim_rows = claims(rows)
    _atomic.write_text(out / "stats.md", stats_markdown(summary, claim_rows, seeds))
    for name, items in (("stats.csv", summary), ("claims.csv", claim_rows)):
        buf = io.StringIO(newline="")
        if items:
            cols = [k for k in items[0] if k not in ("seeds",)]
            w = csv.DictWriter(buf, fieldnames=cols, extrasaction="ignore")
            w.writeheader()
            for it in items:
                w.writerow({k: (" ".join(it[k]) if isinstance(it[k], list) else ("" if it[k] is None else it[k]))
                            for k in cols})
        _atomic.write_text(out / name, buf.getvalue())
    return summary, claim_rows


__all__ = ["parse_seeds", "t_interval", "paired_test", "verdict", "summarise", "merge_identical", "claims",
           "write_stats", "stats_markdown"]
