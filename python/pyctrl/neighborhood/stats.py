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

Two readings of every loss claim: the paper's "cuts curtailment + ohmic losses by more
than 7 %" is judged once on the paper's axis, y = (L_R - L) / E_use(R) (the same denominator
as x, so that y - x is a net saving), and once as the cut of the reference's own losses,
(L_R - L) / L_R; two claim rows, each with its own verdict and its ``reading``.  They differ by
the factor E_use(R) / L_R (10-30 in the case study), so one can hold while the other does not.

Comfort in every claim: beside each test, the paired difference of the unmet DHW energy
(``dhw_unmet_kwh``, kWh short of 45 degC) and of the cold draws between the strategy and what
it is compared with (the rival strategy, or the reference for claims on one strategy's x or
y), and the claim restated at equal comfort ("... at no more unmet DHW energy than B").  The
rule (``with_comfort``): a claim **holds with comfort held** only if it holds and the
strategy's unmet DHW energy is not distinguishably higher than B's, i.e. the paired t-test
(same alpha) of unmet_A - unmet_B does not give "holds" for "> 0".  A claim that holds while
its unmet DHW energy is distinguishably higher "holds, but at more unmet DHW energy"; a claim
that does not hold or is not distinguishable keeps that verdict (comfort cannot rescue it);
without unmet DHW figures it says so.

Stored heat beside every claim on x: the same test with x uncorrected (``verdict_uncorrected``)
and with the single-COP correction (``verdict_mean_cop``), and the size of the correction,
x - x_uncorrected of the tested difference in percentage points with its t-interval over
seeds (``correction_pp``, ``correction_lo``, ``correction_hi``); ``correction_flips`` is true
where the verdict with x uncorrected differs.  The members compared ("best" rule, "best"
MPC24) are those chosen on the corrected means in every variant, so only the x differs.

MPC24 against every rule (:func:`holm`, :func:`holm_family`): "MPC24 outperforms all
rule-based strategies" is a statement about every rule, so it is tested against every rule
present in the period (each Clock_DHW and VGrid_var member, merged runs once), not only against
the best one: the best rule is picked on the same seeds that then test it, which favours the
rule least likely to lose by chance and so makes "MPC24 beats the best rule" optimistic as a
test of "beats them all" (it ignores the other m - 1 comparisons).  For each rule the paired
t-test of net_MPC24 - net_rule (the same quantity and test as above) gives a **two-sided**
p-value, the same two-sided test the verdicts above rest on (p < alpha exactly when the 95 %
interval excludes 0); the m p-values are adjusted by the Holm-Bonferroni step-down method,
p_holm_(i) = max_{j <= i} min(1, (m - j + 1) p_(j)) over the p-values sorted ascending, which
holds the family-wise error rate at alpha without assuming the comparisons independent (they
are not: they share MPC24's seeds).  A rule is *beaten* when its Holm p < alpha and the mean
difference is > 0, *better* when its Holm p < alpha and the mean is < 0 (the direction of a
two-sided rejection, as :func:`verdict` reads the side of the interval).  The claim

- **holds** when every rule is beaten;
- **does not hold** when any rule is better than MPC24;
- **not distinguishable** otherwise.

The row names the number of rules tested, the worst (closest) rival, the rule with the weakest
evidence that MPC24 beats it (the largest one-sided p, i.e. the lowest t statistic of the
difference; it is the rule whose Holm p decides the verdict), its raw and Holm-adjusted p and,
in ``holm_family``, every rule's test.  There is no standard Holm-adjusted interval: the
mean, lo and hi shown are the worst rival's **unadjusted** 95 % interval, and only the p-values
are adjusted.  The earlier test, MPC24 against the best rule alone, stays as its own row,
labelled "against the best rule, picked on the same seeds: optimistic".  MPC24's own member is
still the best on the means of the same seeds (as before): that selection favours MPC24 and is
not corrected here.  The stored-heat variants of the row (x uncorrected, mean COP) are the
same Holm family on that x; the correction's size is that of the worst rival's difference; its
comfort comparison is against the worst rival.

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
#: The paper's season a window chosen from the weather stands for (periods.WINDOW_NAMES): the
#: spring window holds the paper's March period, the summer window its July one, so their
#: claims are the paper's claims of that season.
SEASON_OF = {"winter": "winter", "summer": "summer", "peak-spring": "winter", "peak-summer": "summer"}


def season(period):
    """"winter" or "summer" for a period whose claims are the paper's of that season
    ("winter", "summer", "peak-spring@...", "peak-summer@..."), else None."""
    name = str(period).strip().partition("@")[0]
    return SEASON_OF.get(name)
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


def holm(pvalues):
    """Holm-Bonferroni step-down adjusted p-values, in the order given.

    Sorted ascending, p_(1) <= ... <= p_(m): p_holm_(i) = max_{j <= i} min(1, (m - j + 1) p_(j)).
    The running maximum makes the adjusted values monotone in the raw ones, so "p_holm < alpha"
    rejects exactly the hypotheses the step-down procedure rejects at alpha (it stops at the
    first p_(j) > alpha / (m - j + 1), and everything after it stays).  Ties give equal values
    whatever their order (the running maximum carries the first one's)."""
    p = [float(v) for v in pvalues]
    if any(not (0.0 <= v <= 1.0) for v in p):  # also refuses NaN
        raise ValueError(f"holm: p-values must lie in [0, 1], got {p}")
    m = len(p)
    out = [0.0] * m
    running = 0.0
    for rank, i in enumerate(sorted(range(m), key=lambda k: p[k])):  # rank = j - 1
        running = max(running, min(1.0, (m - rank) * p[i]))
        out[i] = running
    return out


def _p_two_sided(test):
    """The two-sided p of a paired test, for :func:`holm`: 1 when the test cannot tell (the
    same run, or fewer than 2 seeds: no evidence either way), 0 when every difference is the
    same non-zero number (zero spread: the interval is that point, and :func:`verdict` decides
    on it; paired_test leaves p undefined there)."""
    if test["identical"] or test["lo"] is None:
        return 1.0
    return test["p"] if test["p"] is not None else 0.0


def holm_family(tests, alpha=ALPHA):
    """"A beats every rule", from ``tests`` {rule: paired_test of A - rule} (module docstring).

    Returns {"m", "verdict", "worst", "rivals"}: rivals, one dict per rule in the order given,
    with label, mean, lo, hi (the unadjusted interval), n, p (raw two-sided), p_holm, p_one_sided
    (of "A - rule > 0") and decision ("MPC24 better", "rule better", "not distinguishable");
    worst, the label of the closest rival (largest one-sided p, then smallest mean)."""
    labels = list(tests)
    raw = [_p_two_sided(tests[lab]) for lab in labels]
    adj = holm(raw)
    rivals = []
    for lab, p, ph in zip(labels, raw, adj):
        t = tests[lab]
        mean = t["mean"]
        if mean is None:
            one = 0.5  # no seed in common: no evidence either way, like an identical run
        else:
            # One-sided p of "difference > 0" from the two-sided one and the side: it orders the
            # rivals by how weak the evidence is that A beats them (same df: by t statistic).
            one = p / 2.0 if mean > 0 else (1.0 - p / 2.0 if mean < 0 else 0.5)
        if ph < alpha and mean is not None and mean > 0:
            decision = "MPC24 better"
        elif ph < alpha and mean is not None and mean < 0:
            decision = "rule better"
        else:
            decision = "not distinguishable"
        rivals.append({"label": lab, "mean": mean, "lo": t["lo"], "hi": t["hi"], "n": t["n"], "p": p,
                       "p_holm": ph, "p_one_sided": one, "decision": decision})
    if not rivals:
        return {"m": 0, "verdict": "not distinguishable", "worst": None, "rivals": []}
    if any(r["decision"] == "rule better" for r in rivals):
        v = "does not hold"
    elif all(r["decision"] == "MPC24 better" for r in rivals):
        v = "holds"
    else:
        v = "not distinguishable"
    worst = min(rivals, key=lambda r: (-r["p_one_sided"], math.inf if r["mean"] is None else r["mean"],
                                       r["label"]))
    return {"m": len(rivals), "verdict": v, "worst": worst["label"], "rivals": rivals}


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


#: Per-run figures :func:`summarise` gives a mean and a t-interval of (fractions of the
#: reference's use, except y_loss_share: of its losses; the comfort figures in kWh and draws).
INTERVAL_KEYS = ("x", "y", "net", "x_uncorrected", "x_mean_cop", "x_correction", "y_loss_share",
                 "dhw_cold_draws", "dhw_unmet_kwh")


def _value(r, name):
    if name == "net":
        return r["y"] - r["x"]
    v = r.get(name)
    return v if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def summarise(rows, level=LEVEL):
    """One entry per distinct run and period: strategy, label (merged), members, number, n
    seeds, and mean/half-width (``NAME``, ``NAME_half``) of every :data:`INTERVAL_KEYS`: x, y,
    net (= y - x), x_uncorrected, x_mean_cop, x_correction (x - x_uncorrected), all fractions
    of the reference's use; y_loss_share, a fraction of the reference's losses; cold draws and
    unmet DHW energy (kWh), and ``dhw_unmet_vs_ref`` (unmet DHW energy minus the reference's,
    paired over the seeds); plus the mean of some diagnostics.  Identical runs are merged
    (:func:`merge_identical`)."""
    table = per_seed(rows)
    out = []
    for period, groups in merge_identical(rows).items():
        by_label = {lab: table[(period, lab)] for g in groups for lab in g}
        ref = next((runs for runs in by_label.values() if next(iter(runs.values())).get("reference")), None)
        for g in groups:
            runs = by_label[g[0]]
            first = next(iter(runs.values()))
            seeds = sorted(runs)
            e = {"period": period, "strategy": first["strategy"], "label": merged_label(g, by_label),
                 "members": list(g), "number": first.get("number"), "reference": bool(first.get("reference")),
                 "n": len(seeds), "seeds": seeds}
            for name in INTERVAL_KEYS:
                m, h, _ = t_interval([_value(runs[s], name) for s in seeds], level)
                e[name], e[name + "_half"] = m, h
            t = paired_test(*_pair(runs, ref, "dhw_unmet_kwh"), level) if ref is not None else None
            e["dhw_unmet_vs_ref"] = None if t is None else t["mean"]
            e["dhw_unmet_vs_ref_half"] = None if t is None else t["half"]
            for k in ("consumption_kwh", "pv_curtailed_kwh", "ohmic_loss_kwh",
                      "mpc_upper_bound_plans", "mpc_fallbacks", "mpc_bias_mean_k",
                      "mpc_delivered_over_cleared"):
                vals = [runs[s].get(k) for s in seeds if isinstance(runs[s].get(k), (int, float))]
                e[k] = sum(vals) / len(vals) if vals else None
                if k == "mpc_upper_bound_plans" and vals:
                    e["mpc_upper_bound_plans_max"] = max(vals)
            out.append(e)
    return out


def _pair(a, b, name):
    """({seed: a's name}, {seed: b's name}) over the seeds where both have a number."""
    va = {s: _value(r, name) for s, r in a.items()}
    vb = {s: _value(r, name) for s, r in (b or {}).items()}
    seeds = [s for s in va if va[s] is not None and vb.get(s) is not None]
    return {s: va[s] for s in seeds}, {s: vb[s] for s in seeds}


# --------------------------------------------------------------------------- claims

#: Which x each variant of a claim on x reads (sweep.add_coordinates).
X_BASES = {"corrected": "x", "uncorrected": "x_uncorrected", "mean COP": "x_mean_cop"}


def _net(runs, x="x"):
    return {s: r["y"] - r[x] for s, r in runs.items() if r.get(x) is not None}


def _x(runs, x="x"):
    return {s: r[x] for s, r in runs.items() if r.get(x) is not None}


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


#: A claim row's keys (claims.csv's columns), every row has them all.
CLAIM_KEYS = ("claim", "reading", "period", "compared", "verdict", "mean", "lo", "hi", "n", "p", "unit",
              "verdict_uncorrected", "verdict_mean_cop", "correction_pp", "correction_lo", "correction_hi",
              "correction_flips", "comfort_against", "unmet_diff_kwh", "unmet_lo", "unmet_hi", "unmet_p",
              "unmet_higher", "cold_draws_diff", "cold_draws_lo", "cold_draws_hi", "with_comfort",
              "claim_with_comfort", "selection", "rules_tested", "worst_rival", "p_holm", "holm_family")
#: ``selection`` of the two rows of "MPC24 outperforms all rule-based strategies".
SELECTION_HOLM = "every rule, Holm-adjusted"
SELECTION_BEST = "against the best rule, picked on the same seeds: optimistic"
READING_USE = "% of reference use"
READING_AXIS = "y on the paper's axis: % of reference use"
READING_SHARE = "share of reference losses: (L_R - L) / L_R"


def comfort_verdict(claim_verdict, unmet_test):
    """The claim "at no more unmet DHW energy than B" (module docstring): "holds with comfort
    held" only when ``claim_verdict`` is "holds" and the paired test of unmet_A - unmet_B does
    not put it distinguishably above 0; ``unmet_test`` None: no unmet DHW figures."""
    if claim_verdict != "holds":
        return claim_verdict
    if unmet_test is None or unmet_test["n"] == 0:
        return "holds; comfort unknown (no unmet DHW energy)"
    if verdict(unmet_test, 0.0, above=True) == "holds":
        return "holds, but at more unmet DHW energy (not with comfort held)"
    return "holds with comfort held"


def claims(rows, level=LEVEL):
    """The paper's claims (the README's list), each with its test, verdict, comfort and the
    stored-heat correction beside it (the module docstring; :data:`CLAIM_KEYS`).

    "Best" members of a family are picked on the mean net saving over seeds, then compared on
    paired differences over the same seeds.  Returns a list of dicts: claim, reading, period,
    compared, verdict, and the test's mean, lo, hi (in % of the reference's use, or % of the
    reference's losses for the share reading), n, p; then the verdicts with x uncorrected and
    at the mean COP, the correction in pp, and the comfort comparison (unmet DHW energy in
    kWh and cold draws, strategy minus ``comfort_against``) with ``with_comfort``.

    "MPC24 outperforms all rule-based strategies" gives two rows per period (``selection``):
    MPC24 against every rule with Holm-adjusted p-values (:func:`holm_family`; ``rules_tested``,
    ``worst_rival``, its raw ``p`` and ``p_holm``, every rule's test in ``holm_family``; mean,
    lo, hi: the worst rival's unadjusted 95 % interval), then against the best rule alone,
    picked on the same seeds (optimistic, kept for comparison with earlier versions).
    """
    raw = per_seed(rows)
    table = {}  # identical runs once, under their merged label
    for period, groups in merge_identical(rows).items():
        by_label = {lab: raw[(period, lab)] for g in groups for lab in g}
        for g in groups:
            table[(period, merged_label(g, by_label))] = raw[(period, g[0])]
    periods = list(dict.fromkeys(p for p, _ in table))
    out = []

    def scaled(v, scale):
        return None if v is None else scale * v

    def add(claim, period, compared, test, v, a_runs, b_runs, b_name, unit=READING_USE, scale=100.0,
            reading=READING_USE, variants=None, extra=None):
        """``variants``: basis -> (test, verdict) of the same claim on another x; the
        correction is the corrected minus the uncorrected tested difference's x part.
        ``extra``: further CLAIM_KEYS of the row (the Holm family's)."""
        row = dict.fromkeys(CLAIM_KEYS)
        row.update({"claim": claim, "reading": reading, "period": period, "compared": compared, "verdict": v,
                    "mean": scaled(test["mean"], scale), "lo": scaled(test["lo"], scale),
                    "hi": scaled(test["hi"], scale), "n": test["n"], "p": test["p"], "unit": unit})
        if variants:
            row["verdict_uncorrected"] = variants["uncorrected"][1]
            row["verdict_mean_cop"] = variants["mean COP"][1]
            corr = variants["correction"]
            row.update({"correction_pp": scaled(corr["mean"], 100.0), "correction_lo": scaled(corr["lo"], 100.0),
                        "correction_hi": scaled(corr["hi"], 100.0),
                        "correction_flips": (variants["uncorrected"][1] is not None
                                             and variants["uncorrected"][1] != v)})
        ua, ub = _pair(a_runs, b_runs, "dhw_unmet_kwh")
        ut = paired_test(ua, ub, level) if ua else None
        ca, cb = _pair(a_runs, b_runs, "dhw_cold_draws")
        ct = paired_test(ca, cb, level) if ca else None
        row["comfort_against"] = b_name
        if ut is not None:
            row.update({"unmet_diff_kwh": ut["mean"], "unmet_lo": ut["lo"], "unmet_hi": ut["hi"], "unmet_p": ut["p"],
                        "unmet_higher": verdict(ut, 0.0, above=True)})
        if ct is not None:
            row.update({"cold_draws_diff": ct["mean"], "cold_draws_lo": ct["lo"], "cold_draws_hi": ct["hi"]})
        row["with_comfort"] = comfort_verdict(v, ut)
        row["claim_with_comfort"] = f"{claim}, at no more unmet DHW energy than {b_name}"
        row.update(extra or {})
        out.append(row)

    def x_claim(a_runs, b_runs, quantity, threshold=0.0, above=True):
        """(test, verdict, variants) of "quantity(A) - quantity(B) vs threshold" for every x
        basis (quantity is _net or _x; b_runs None: against 0)."""
        res = {}
        for basis, x in X_BASES.items():
            qa = quantity(a_runs, x)
            qb = quantity(b_runs, x) if b_runs is not None else {s: 0.0 for s in qa}
            t = paired_test(qa, qb, level)
            res[basis] = (t, verdict(t, threshold, above) if qa else None)
        # x - x_uncorrected of A (minus B's): what the correction moved the tested x by.
        da = {s: r["x"] - r["x_uncorrected"] for s, r in a_runs.items() if r.get("x_uncorrected") is not None}
        db = ({s: r["x"] - r["x_uncorrected"] for s, r in b_runs.items() if r.get("x_uncorrected") is not None}
              if b_runs is not None else {s: 0.0 for s in da})
        res["correction"] = paired_test(da, db, level) if da else dict.fromkeys(("mean", "lo", "hi"))
        if res["uncorrected"][1] is None:
            res["uncorrected"] = (None, None)
        if res["mean COP"][1] is None:
            res["mean COP"] = (None, None)
        t, v = res.pop("corrected")
        return t, v, res

    for period in periods:
        mpc24, mpc12 = _family(table, period, "MPC24"), _family(table, period, "MPC12")
        rules = {**_family(table, period, "Clock_DHW"), **_family(table, period, "VGrid_var")}
        ref = _family(table, period, "Reference")
        refruns = next(iter(ref.values())) if ref else None
        b24, b12, brule = _best(mpc24), _best(mpc12), _best(rules)
        if b24 and rules:
            # Every rule, Holm-adjusted (module docstring), on each x basis; the verdict on the
            # corrected x is the claim's, the other two sit beside it as for every claim on x.
            fams = {}
            for basis, x in X_BASES.items():
                qa = _net(mpc24[b24], x)
                fams[basis] = (holm_family({lab: paired_test(qa, _net(runs, x), level)
                                            for lab, runs in rules.items()}) if qa else None)
            fam = fams["corrected"]
            worst = fam["worst"]
            w = next(r for r in fam["rivals"] if r["label"] == worst)
            # The worst rival's own test gives the row's (unadjusted) interval and the size of
            # the stored-heat correction; its single-test verdicts are replaced by the family's.
            t, _, var = x_claim(mpc24[b24], rules[worst], _net)
            for basis in ("uncorrected", "mean COP"):
                var[basis] = (None, None if fams[basis] is None else fams[basis]["verdict"])
            family = "; ".join(
                f"{r['label']}: {_iv(_pct(r['mean']), _pct(r['lo']), _pct(r['hi']))} pp, p {_p(r['p'])}, "
                f"Holm p {_p(r['p_holm'])}, {r['decision']}" for r in fam["rivals"])
            add(f"MPC24 outperforms all rule-based strategies (net saving y - x; {SELECTION_HOLM})", period,
                f"{b24} - each of {fam['m']} rules (Holm); closest: {worst}", t, fam["verdict"], mpc24[b24],
                rules[worst], worst, variants=var,
                extra={"selection": SELECTION_HOLM, "rules_tested": fam["m"], "worst_rival": worst, "p": w["p"],
                       "p_holm": w["p_holm"], "holm_family": family})
        if b24 and brule:
            t, v, var = x_claim(mpc24[b24], rules[brule], _net)
            add(f"MPC24 outperforms all rule-based strategies (net saving y - x; {SELECTION_BEST})", period,
                f"{b24} - {brule} (best rule)", t, v, mpc24[b24], rules[brule], brule, variants=var,
                extra={"selection": SELECTION_BEST, "rules_tested": 1, "worst_rival": brule})
        if season(period) == "summer" and brule:
            for lab in sorted(mpc24, key=lambda L: next(iter(mpc24[L].values())).get("number") or 0):
                t, v, var = x_claim(mpc24[lab], rules[brule], _net)
                add("in summer only MPC24 k=8 outperforms every rule", period, f"{lab} - {brule}", t, v,
                    mpc24[lab], rules[brule], brule, variants=var)
        if b24:
            t, v, var = x_claim(mpc24[b24], None, _x, BARELY_PCT / 100.0, above=False)
            add(f"MPC24 barely increases consumption (x < +{BARELY_PCT:g} %)", period, f"{b24}: x", t, v,
                mpc24[b24], refruns, "the reference", variants=var)
        thr = LOSS_CUT_PCT.get(season(period))
        if b24 and refruns and thr is not None:
            # Reading 1: the cut as a share of the reference's own losses (what the verdict
            # "holds" of earlier versions rested on).
            cut = {s: (loss_kwh(refruns[s]) - loss_kwh(r)) / loss_kwh(refruns[s])
                   for s, r in mpc24[b24].items() if s in refruns and loss_kwh(refruns[s]) > 0}
            t = paired_test(cut, {s: 0.0 for s in cut}, level)
            add(f"MPC24 cuts curtailment + ohmic losses by more than {thr:g} % of the reference's losses",
                period, f"{b24}: (L_R - L) / L_R", t, verdict(t, thr / 100.0), mpc24[b24], refruns,
                "the reference", unit="% of reference losses", reading=READING_SHARE)
            # Reading 2: y on the paper's loss-benefit axis, the same denominator as x.
            y = {s: r["y"] for s, r in mpc24[b24].items()}
            t = paired_test(y, {s: 0.0 for s in y}, level)
            add(f"MPC24 cuts curtailment + ohmic losses by more than {thr:g} % on the paper's axis "
                "(y, % of the reference's use)", period, f"{b24}: y = (L_R - L) / E_use,R", t,
                verdict(t, thr / 100.0), mpc24[b24], refruns, "the reference", reading=READING_AXIS)
        if b24 and b12:
            t, v, var = x_claim(mpc24[b24], mpc12[b12], _net)
            add("MPC12 is worse than MPC24 (net saving)", period, f"{b24} - {b12}", t, v, mpc24[b24], mpc12[b12],
                b12, variants=var)
    return out


# --------------------------------------------------------------------------- text

def _pm(m, h, scale=100.0, fmt="+.2f"):
    if m is None:
        return ""
    if h is None:
        return f"{scale * m:{fmt}}"
    return f"{scale * m:{fmt}} ± {scale * h:.2f}"


def _iv(m, lo, hi, fmt="+.2f"):
    if m is None:
        return ""
    return f"{m:{fmt}}" + ("" if lo is None else f" [{lo:{fmt}}, {hi:{fmt}}]")


def _p(p):
    return "" if p is None else (f"{p:.3f}" if p >= 1e-3 else f"{p:.1e}")


def stats_markdown(summary, claim_rows, seeds, level=LEVEL):
    """The statistics and claims as Markdown (what stats.md holds)."""
    n = len(seeds)
    lines = [f"Seeds: {', '.join(map(str, seeds))} ({n}). Each value is the mean over seeds ± the half-width "
             f"of its {100 * level:g} % t-interval (Student's t, n - 1 = {n - 1} degrees of freedom). "
             "x, y and net = y - x are in % of the reference's electricity use of the same seed (y: the paper's "
             "axis); the loss cut is the same reduction as a share of the reference's own losses, a different "
             "reading. x is corrected for the stored heat per mode (tanks at the run's DHW COP, zones and slabs "
             "at its floor-heating COP); the correction column is x - x uncorrected, in percentage points. "
             "Unmet DHW: kWh the draws lacked at 45 degC, all dwellings; 'vs ref.' is the paired difference "
             "with the reference.", ""]
    lines += ["| period | strategy | x (%) | x uncorrected (%) | correction (pp) | y (% of ref. use) | "
              "loss cut (% of ref. losses) | net (%) | cold draws | unmet DHW (kWh) | unmet DHW vs ref. (kWh) | "
              "upper bound binds (plans) |",
              "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for e in summary:
        ub = e.get("mpc_upper_bound_plans_max")
        g = e.get
        lines.append(f"| {e['period']} | {e['label']} | {_pm(e['x'], e['x_half'])} | "
                     f"{_pm(g('x_uncorrected'), g('x_uncorrected_half'))} | "
                     f"{_pm(g('x_correction'), g('x_correction_half'))} | {_pm(e['y'], e['y_half'])} | "
                     f"{_pm(g('y_loss_share'), g('y_loss_share_half'), fmt='+.1f')} | "
                     f"{_pm(e['net'], e['net_half'])} | "
                     f"{_pm(g('dhw_cold_draws'), g('dhw_cold_draws_half'), 1.0, '.1f')} | "
                     f"{_pm(g('dhw_unmet_kwh'), g('dhw_unmet_kwh_half'), 1.0, '.2f')} | "
                     f"{'' if e['reference'] else _pm(g('dhw_unmet_vs_ref'), g('dhw_unmet_vs_ref_half'), 1.0)} | "
                     f"{'' if ub is None else f'max {ub:g}'} |")
    merged = [e for e in summary if len(e["members"]) > 1]
    if merged:
        lines += ["", "Merged (the same command sequence in every seed, so the same run): "
                  + "; ".join(f"{e['period']}: {', '.join(e['members'])}" for e in merged) + "."]
    lines += ["", f"Claims: paired differences over the same seeds; two-sided paired t-test at "
              f"alpha = {ALPHA:.2f} (the {100 * level:g} % interval of the mean difference). holds: the "
              "interval lies on the claimed side of the threshold; does not hold: on the other side; "
              "not distinguishable: it contains it. Each loss claim is judged twice, once per reading. "
              "Stored heat: the verdict with x uncorrected and the correction (x - x uncorrected of the "
              "tested difference, pp, 95 % interval), marked FLIPS where the two verdicts differ. Comfort: "
              "unmet DHW energy and cold draws, strategy minus the one it is compared with; a claim holds "
              "with comfort held only if it holds and its unmet DHW energy is not distinguishably higher "
              "(paired t-test, same alpha). \"MPC24 outperforms all rule-based strategies\" is tested twice: "
              "against every rule, the two-sided p-values Holm-adjusted over the rules (holds only if every "
              "rule is beaten at family-wise alpha; does not hold if any rule is distinguishably better), "
              "with the closest rival's unadjusted interval, its raw p and, in brackets, its Holm p; and "
              f"{SELECTION_BEST}.", "",
              "| claim | reading | period | compared | mean difference [95 % interval] | p | verdict | "
              "x uncorrected: verdict; correction (pp) | unmet DHW vs comparator (kWh) | cold draws vs "
              "comparator | with comfort held |",
              "|---|---|---|---|---|---|---|---|---|---|---|"]
    for c in claim_rows:
        iv = "" if c["mean"] is None else _iv(c["mean"], c["lo"], c["hi"]) + f" {c['unit']}"
        p = _p(c["p"])
        if c.get("p_holm") is not None:
            p += f" (Holm {_p(c['p_holm'])}, {c['rules_tested']} rules)"
        corr = ""
        if c.get("verdict_uncorrected") is not None or c.get("correction_pp") is not None:
            corr = (f"{c.get('verdict_uncorrected') or '?'}; {_iv(c.get('correction_pp'), c.get('correction_lo'), c.get('correction_hi'))}"
                    + (" **FLIPS**" if c.get("correction_flips") else ""))
        against = c.get("comfort_against") or ""
        unmet = _iv(c.get("unmet_diff_kwh"), c.get("unmet_lo"), c.get("unmet_hi"))
        draws = _iv(c.get("cold_draws_diff"), c.get("cold_draws_lo"), c.get("cold_draws_hi"), "+.1f")
        lines.append(f"| {c['claim']} | {c.get('reading') or ''} | {c['period']} | {c['compared']} | {iv} | {p} | "
                     f"**{c['verdict']}** | {corr} | {unmet + (f' (vs {against})' if unmet else '')} | {draws} | "
                     f"{c.get('with_comfort') or ''} |")
    fam = [c for c in claim_rows if c.get("holm_family")]
    if fam:
        lines += ["", "MPC24 against every rule (net saving, MPC24 minus the rule, pp, unadjusted 95 % "
                  "interval; two-sided p, Holm-adjusted over the rules of the period):", ""]
        lines += [f"- {c['period']} ({c['rules_tested']} rules, verdict **{c['verdict']}**): {c['holm_family']}"
                  for c in fam]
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
           "comfort_verdict", "holm", "holm_family", "write_stats", "stats_markdown", "CLAIM_KEYS", "INTERVAL_KEYS"]
