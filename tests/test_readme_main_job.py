# SPDX-License-Identifier: BSD-3-Clause
"""The README's quick start says what the main job (tools/quickstart.sh) runs and writes; this
checks each of those statements against what defines them: the sweep options in
tools/quickstart.sh, the strategies pyctrl.neighborhood.sweep.default_cases makes of them, and the
file names the sweep and the script write (issue 25: the README said "21 strategies x 2 periods"
while the job ran 15 x 2 = 30 runs, and omitted neighbourhood_day.png)."""
import re
from pathlib import Path

import pytest

from pyctrl.neighborhood import sweep

REPO = Path(__file__).resolve().parents[1]
QUICKSTART = (REPO / "tools" / "quickstart.sh").read_text()
README = (REPO / "README.md").read_text()


def _section(text, title):
    start = text.index(f"## {title}")
    end = text.find("\n## ", start + 1)
    return text[start:end if end > 0 else len(text)]


QUICK = " ".join(_section(README, "Quick start").split())  # the quick start, its line breaks as spaces


def _one(pattern, text=QUICKSTART):
    found = re.findall(pattern, text)
    assert len(found) == 1, f"tools/quickstart.sh: {pattern!r} found {len(found)} times"
    return found[0]


def _numbers(text):
    return [float(x) for x in text.split(",")]


def _listed(values):
    """2, 6 and 10 (as the README lists values)."""
    v = [f"{x:g}" for x in values]
    return v[0] if len(v) == 1 else ", ".join(v[:-1]) + " and " + v[-1]


DELTA_TS = _numbers(_one(r"--delta-ts (\S+)"))
KS = _numbers(_one(r"--ks (\S+)"))
PERIODS = _one(r"periods=\$\{PYCTRL_PERIODS:-([^}]+)\}").split(",")
CASES = sweep.default_cases(tuple(DELTA_TS), tuple(KS))
RUNS = len(CASES) * len(PERIODS)


def test_the_quickstart_runs_what_its_sweep_options_make():
    assert "--seed 0 " in QUICKSTART and '--periods "$periods"' in QUICKSTART
    assert RUNS == len(CASES) * len(PERIODS) > 0


def test_readme_counts_the_strategies_and_runs_of_the_main_job():
    assert f"{len(CASES)} strategies" in QUICK, f"the README's quick start should say {len(CASES)} strategies"
    assert f"{RUNS} runs" in QUICK, f"the README's quick start should say {RUNS} runs"
    assert f"{RUNS} runs" in QUICKSTART, "tools/quickstart.sh's own header should say the run count"


def test_readme_names_the_families_values_and_windows_of_the_main_job():
    for family in dict.fromkeys(c.strategy for c in CASES):
        assert family.lower() in QUICK.lower(), family
    assert f"ΔT = {_listed(DELTA_TS)} K" in QUICK
    assert f"k = {_listed(KS)}" in QUICK
    for p in PERIODS:
        assert f"`{p}`" in QUICK, p
    assert "seed 0" in QUICK


@pytest.mark.parametrize("name", [
    sweep.SUMMARY_CSV, sweep.SUMMARY_MD, sweep.LOSS_BENEFIT_PNG.format(period="<window>"),
    _one(r'plot-day "\$day_run" --output "\$out/case_study/([^"]+)"'),
    _one(r'--plot "\$out/([^"]+)"'),
])
def test_readme_lists_every_output_of_the_main_job(name):
    assert f"`{name}`" in QUICK or f"`out/{name}`" in QUICK or f"`out/case_study/{name}`" in QUICK, name


def test_the_day_plot_is_of_the_window_and_day_the_readme_says():
    window = _one(r'ls -d "\$out"/case_study/([a-z-]+)\*/Reference')
    assert window in PERIODS
    call = _one(r'pyctrl neighborhood plot-day [^\n]*')
    assert "--day" not in call  # plot_day's default day: the one of the highest voltage
    import inspect

    from pyctrl.neighborhood.plots import plot_day
    assert inspect.signature(plot_day).parameters["day"].default is None
    assert "None = the day of the highest voltage" in plot_day.__doc__
    assert re.search(rf"`neighbourhood_day\.png` \(the day of the highest voltage of the reference's run in "
                     rf"`{window}`", QUICK), "the README should say which day neighbourhood_day.png shows"
