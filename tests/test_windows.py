# SPDX-License-Identifier: BSD-3-Clause
"""The windows chosen from the weather (pyctrl.neighborhood.windows): the rule on the shipped
Uccle year and on the synthetic year, checked against an independent computation of the
criterion; the labelled period NAME@START:END; the commands' resolution (exit 2 for an
unknown name or a label that names other days); a sweep on peak-spring."""
import csv
import datetime as dt
import functools

import numpy as np
import pytest

from pyctrl.cli import main
from pyctrl.errors import SettingsError
from pyctrl.neighborhood import pv, windows
from pyctrl.neighborhood._weather import load_weather
from pyctrl.neighborhood.periods import DAY_S, parse_period
from pyctrl.weather import bundled

UCCLE = str(bundled("uccle"))
#: What the rule gives on each weather (pinned: a change of the PV model or of the weather moves them).
EXPECTED = {
    "uccle": {"peak-spring": "2011-05-05:2011-05-08", "peak-summer": "2011-06-26:2011-06-29"},
    "synthetic": {"peak-spring": "2011-04-29:2011-05-02", "peak-summer": "2011-06-11:2011-06-14"},
}
SEASON = {"peak-spring": (dt.date(2011, 2, 1), dt.date(2011, 5, 31)),
          "peak-summer": (dt.date(2011, 6, 1), dt.date(2011, 8, 31))}


def _weather(name):
    return UCCLE if name == "uccle" else None


@functools.lru_cache(maxsize=None)
def _ac(weather):
    """The plant's hourly AC power per kWp on ``weather`` (W/kWp), once per weather."""
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return pv.hourly(load_weather(weather))["ac_per_kwp"]


def _best_by_hand(weather, name):
    """The criterion computed apart from the module: every 72-hour sum of the plant's AC power
    per kWp starting at a midnight with all three days in the season, by a cumulative sum."""
    ac = _ac(weather)
    c = np.concatenate(([0.0], np.cumsum(ac) / 1000.0))
    first, last = SEASON[name]
    d0 = (first - dt.date(2011, 1, 1)).days
    d1 = (last - dt.date(2011, 1, 1)).days  # inclusive
    starts = np.arange(d0, d1 - 1)  # the window's last day d1 at the latest
    sums = c[(starts + 3) * 24] - c[starts * 24]
    i = int(np.argmax(sums))  # the first of equal maxima: the earlier window
    return int(starts[i]), float(sums[i]), sums


@pytest.fixture(scope="module", params=["uccle", "synthetic"])
def chosen(request):
    return request.param, windows.choose(_weather(request.param))


@pytest.mark.parametrize("name", ["peak-spring", "peak-summer"])
def test_window_is_the_argmax_of_the_criterion_within_its_season(chosen, name):
    weather_name, ws = chosen
    w = ws[name]
    start, value, sums = _best_by_hand(_weather(weather_name), name)
    assert w.start_day == start and w.days == 3
    assert w.value == pytest.approx(value, rel=1e-9)
    assert value > np.sort(sums)[-2] or value == np.sort(sums)[-2]  # the maximum
    assert w.dates == EXPECTED[weather_name][name]
    p = parse_period(w.period)
    assert p.start % DAY_S == 0 and p.stop - p.start == 3 * DAY_S  # midnight to midnight, 3 days
    first, last = SEASON[name]
    begin = dt.date(2011, 1, 1) + dt.timedelta(days=p.start / DAY_S)
    end = dt.date(2011, 1, 1) + dt.timedelta(days=p.stop / DAY_S - 1)
    assert first <= begin and end <= last


def test_the_rule_is_deterministic_and_knows_no_seed(chosen):
    weather_name, ws = chosen
    again = windows.choose(_weather(weather_name))
    assert again == ws
    import inspect

    # The windows are the same for every occupant seed: nothing of the occupants enters.
    assert "seed" not in inspect.signature(windows.choose).parameters


def test_the_labelled_period_is_its_dates_with_the_name():
    p = parse_period("peak-spring@2011-05-05:2011-05-08")
    q = parse_period("2011-05-05:2011-05-08")
    assert (p.start, p.stop) == (q.start, q.stop) and p.name == "peak-spring@2011-05-05:2011-05-08"
    with pytest.raises(SettingsError, match="chosen from the weather"):
        parse_period("peak-spring")
    for bad in ("peak-autumn@2011-05-05:2011-05-08", "peak-spring@winter", "peak-spring@2011-05-05",
                "peak-spring@2011-05-08:2011-05-05"):
        with pytest.raises(SettingsError):
            parse_period(bad)


def test_resolution_and_an_honest_key():
    from pyctrl.neighborhood import sweep

    periods, used = windows.resolve_periods(["winter", "peak-spring", "2011-04-01:2011-04-02", "peak-spring"], UCCLE)
    assert periods == ["winter", "peak-spring@2011-05-05:2011-05-08", "2011-04-01:2011-04-02",
                       "peak-spring@2011-05-05:2011-05-08"]
    assert [w.name for w in used] == ["peak-spring"]
    # A labelled period is accepted only with this weather's dates.
    assert windows.resolve_period("peak-spring@2011-05-05:2011-05-08", UCCLE)[0] == periods[1]
    with pytest.raises(SettingsError, match="on this weather peak-spring is 2011-05-05:2011-05-08"):
        windows.resolve_period("peak-spring@2011-04-29:2011-05-02", UCCLE)
    # Two weathers with other dates: other period texts, so other folders and summary groups,
    # and other run keys.
    synthetic, _ = windows.resolve_period("peak-spring", None)
    assert synthetic != periods[1]
    ref = sweep.select_cases("reference")[0]
    assert sweep.run_dir("/o", synthetic, ref, weather=None) != sweep.run_dir("/o", periods[1], ref, weather=UCCLE)
    assert sweep.run_dir("/o", synthetic, ref).parent.name == "peak-spring_2011-04-29:2011-05-02"


@pytest.mark.parametrize("action", ["scenario", "run", "sweep"])
def test_an_unknown_window_is_bad_input(action, tmp_path, capsys):
    flag = "--periods" if action == "sweep" else "--period"
    extra = ["--strategy", "reference"] if action == "run" else []
    assert main(["neighborhood", action, flag, "peak-autumn", *extra, "--output", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert "'peak-autumn' is not one of the accepted forms" in err and "'peak-spring' or 'peak-summer'" in err
    assert main(["neighborhood", action, flag, "peak-spring@2011-05-01:2011-05-04", *extra, "--weather", "uccle",
                 "--output", str(tmp_path / "o")]) == 2
    assert "on this weather peak-spring is 2011-05-05:2011-05-08" in capsys.readouterr().err
    assert not (tmp_path / "o").exists()  # refused before any work


def test_windows_command_prints_the_rule_windows_and_candidates(capsys):
    assert main(["neighborhood", "windows", "--weather", "uccle"]) == 0
    out = capsys.readouterr().out
    assert "rule: each window is the 3 consecutive whole days" in out
    assert "peak-spring = 2011-05-05:2011-05-08" in out and "peak-summer = 2011-06-26:2011-06-29" in out
    assert out.count("kWh/kWp  (days:") == 2 * windows.TOP_CANDIDATES
    assert main(["neighborhood", "windows", "--weather", "/no/such/file.epw"]) == 2


def test_a_sweep_on_peak_spring_runs(tmp_path, capsys):
    try:
        import pyctrl

        pyctrl.describe("neighborhood")
    except Exception as e:  # pragma: no cover - only without a build
        pytest.skip(f"the neighbourhood plant is not built: {e}")
    out = tmp_path / "sweep"
    # Synthetic weather, seed 5 (its PV sizing is cached by the other tests), no warm-up: the
    # smallest run of a 3-day window.
    assert main(["neighborhood", "sweep", "--periods", "peak-spring", "--strategies", "reference", "--seed", "5",
                 "--warmup-days", "0", "--workers", "1", "--no-progress", "--output", str(out)]) == 0
    err = capsys.readouterr().err
    assert "peak-spring = 2011-04-29:2011-05-02" in err and "period peak-spring@2011-04-29:2011-05-02" in err
    with open(out / "summary.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [r["period"] for r in rows] == ["peak-spring@2011-04-29:2011-05-02"]
    assert float(rows[0]["pv_produced_kwh"]) > 0
    assert (out / "peak-spring_2011-04-29:2011-05-02").is_dir()
