# SPDX-License-Identifier: BSD-3-Clause
"""Scenario folders: periods, the file contract, PV sizing, determinism, real weather, bad weather."""
import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("pvlib")

from pyctrl import weather
from pyctrl.errors import SettingsError
from pyctrl.neighborhood import pv
from pyctrl.neighborhood._weather import hourly, synthetic, synthetic_table
from pyctrl.neighborhood.interface import N_DWELLINGS
from pyctrl.neighborhood.periods import parse_period
from pyctrl.neighborhood.scenario import column_names, read_scenario, write_scenario

from conftest import pyctrl_child_env  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
EPW = weather.bundled("uccle")  # the real Uccle year, shipped with pyctrl
MOS = weather.bundled("uccle-mos")


def test_periods_map_by_day_of_year():
    w = parse_period("winter")
    assert w.start == (31 + 28 + 18 - 1) * 86400 and w.stop - w.start == 3 * 86400
    s = parse_period("summer")
    assert s.start == (31 + 28 + 31 + 30 + 31 + 30 + 22 - 1) * 86400 and s.days == 3
    # Any year's date lands on its 2011 day number (a typical year has none of its own).
    assert parse_period("2019-03-18:2019-03-21") == parse_period("2011-03-18:2011-03-21").__class__(
        "2019-03-18:2019-03-21", w.start, w.stop)
    assert parse_period("2011-12-31:2012-01-01").stop == 365 * 86400
    for bad in ("spring", "2011-03-21:2011-03-18", "2012-02-29:2012-03-02", "2011-13-01:2011-13-02"):
        with pytest.raises(SettingsError):
            parse_period(bad)


@pytest.mark.parametrize("text, says", [
    ("a:b", "START 'a' is not a date written YYYY-MM-DD"),
    ("2011-03-18:b", "END 'b' is not a date written YYYY-MM-DD"),
    ("2011-02-30:2011-03-02", "START '2011-02-30' is no day of the calendar"),
    ("2012-02-29:2012-03-02", "START '2012-02-29' is 29 February"),
    ("spring", "'spring' is not one of the accepted forms"),
])
def test_a_bad_period_names_its_wrong_part_and_the_accepted_forms(text, says):
    with pytest.raises(SettingsError) as info:
        parse_period(text)
    message = str(info.value)
    assert says in message and "'winter', 'summer' or START:END" in message, message
    # Only a 29 February is told about 29 February.
    assert ("29 February" in message) == ("02-29" in text), message


@pytest.fixture(scope="module")
def winter(tmp_path_factory):
    d = tmp_path_factory.mktemp("winter")
    write_scenario(d, "winter", seed=5)
    return d


def test_files_follow_the_contract(winter):
    meta = json.loads((winter / "scenario.json").read_text())
    for key in ("format", "period", "start", "stop", "step", "n_dwellings", "seed", "weather", "latitude",
                "longitude", "pv_kwp", "occupant_type", "persons", "annual_household_kwh"):
        assert key in meta, key
    assert meta["format"] == 1 and meta["step"] == 60 and meta["n_dwellings"] == N_DWELLINGS
    assert meta["start"] == parse_period("winter").start and meta["stop"] == parse_period("winter").stop
    assert meta["weather"] == "synthetic"
    assert len(meta["pv_kwp"]) == len(meta["persons"]) == N_DWELLINGS
    assert set(meta["occupant_type"]) == {1, 2, 3, 4}
    header = (winter / "profiles.csv").read_text().splitlines()[0].split(",")
    assert header == column_names(N_DWELLINGS)
    assert header[:4] == ["time", "T_out", "I_sol_s", "P_pv_avail[1]"] and header[-1] == "Q_int[33]"
    s = read_scenario(winter)
    t = s["time"]
    assert t[0] == meta["start"] and t[-1] == meta["stop"] - 60 and np.all(np.diff(t) == 60)
    assert np.isfinite(s.data).all()
    # Values written with 17 digits read back as the same doubles in any reader.
    first = (winter / "profiles.csv").read_text().splitlines()[1].split(",")
    assert [float(x) for x in first] == list(s.data[0])
    # PV is zero at night and scaled by each dwelling's size.
    pv_block = s.block("P_pv_avail")
    night = (t % 86400) < 3 * 3600
    assert np.all(pv_block[night] == 0) and pv_block.max() > 0
    ratio = pv_block[~night & (pv_block[:, 0] > 0)] / np.array(meta["pv_kwp"])
    assert np.allclose(ratio, ratio[:, :1])


def test_pv_size_covers_yearly_use(winter):
    meta = json.loads((winter / "scenario.json").read_text())
    # The yearly use is the household's plus the plant's heat pump (pyctrl.neighborhood.sizing,
    # tests/test_sizing.py), recorded per dwelling with the ratio it gives.
    use = np.array(meta["annual_household_kwh"]) + np.array(meta["annual_hp_kwh"])
    assert np.allclose(use, meta["annual_use_kwh"])
    produced = np.array(meta["pv_kwp"]) * meta["pv_yield_kwh_per_kwp"]
    assert np.allclose(produced / use, meta["pv_use_ratio"])
    assert meta["pv_sizing"]["factor"] == 1.0 and len(meta["pv_sizing"]["cache_key"]) == 20
    # Whole 230 Wp panels: within half a panel's yield of the yearly use.
    assert np.all(np.abs(produced - use) <= 0.5 * pv.PANEL_KWP * meta["pv_yield_kwh_per_kwp"] + 1e-6)
    assert np.allclose(np.array(meta["pv_kwp"]) / pv.PANEL_KWP, np.rint(np.array(meta["pv_kwp"]) / pv.PANEL_KWP))


def test_same_seed_identical_files_different_seed_differs(winter, tmp_path):
    write_scenario(tmp_path / "again", "winter", seed=5)
    write_scenario(tmp_path / "other", "winter", seed=6)
    for name in ("profiles.csv", "scenario.json"):
        assert (winter / name).read_bytes() == (tmp_path / "again" / name).read_bytes()
    assert (winter / "profiles.csv").read_bytes() != (tmp_path / "other" / "profiles.csv").read_bytes()


def test_daily_totals_of_a_period(winter):
    s = read_scenario(winter)
    meta = s.meta
    days = (meta["stop"] - meta["start"]) / 86400
    persons = np.array(meta["persons"])
    litres_60 = s.block("dhw").sum(axis=0) * 35 / 50 / days / persons
    # Three days are noisy per dwelling; the neighbourhood's mean is near 45 l/person/day.
    assert 30 < litres_60.mean() < 60
    kwh_day = s.block("P_load").sum(axis=0) / 60 / 1000 / days
    # A March day is somewhat above the yearly mean day (longer lighting), within 2500-4500/365 x 2.
    assert 5 < kwh_day.mean() < 25


def test_synthetic_yield_in_the_computed_range():
    y = pv.annual_yield_kwh_per_kwp(pv.hourly(synthetic())["ac_per_kwp"])
    assert 860 <= y <= 1050


def test_real_weather_epw_and_mos_agree_and_feed_the_profiles(tmp_path):
    epw, mos = hourly(weather.read_epw(EPW), str(EPW)), hourly(weather.read_mos(MOS), str(MOS))
    assert abs(epw.latitude - 50.8) < 0.01
    # The .mos lacks EPW's hour 8760 (pyctrl.weather wraps to its row at t = 0 there).
    for name in ("ghi", "dni", "dhi", "wind"):
        assert np.array_equal(getattr(epw, name)[:-1], getattr(mos, name)[:-1])
    assert np.allclose(epw.T_out[:-1], mos.T_out[:-1])
    # On the hourly grid the file's rows come through unchanged.
    raw = weather.read_epw(EPW)
    for name, column in (("T_out", raw.T_dry), ("ghi", raw.ghi), ("dni", raw.dni), ("dhi", raw.dhi),
                         ("wind", raw.wind)):
        assert np.array_equal(getattr(epw, name), column), name
    y = pv.annual_yield_kwh_per_kwp(pv.hourly(epw)["ac_per_kwp"])
    # The reference computed 860-1000 kWh/kWp; this TMYx year is sunnier (GHI ~1113 kWh/m2).
    assert 860 <= y <= 1060
    s = write_scenario(tmp_path / "s", "summer", seed=1, weather=str(EPW))
    assert s.meta["weather"] == str(EPW.resolve())
    t = s["time"]
    # At a whole hour h (EPW hour h ends there) the step's mid-point temperature lies between
    # the file's values of hours h and h+1.
    on_hour = np.flatnonzero(t % 3600 == 0)[:24]
    for i in on_hour:
        h = int(t[i] // 3600)
        lo, hi = sorted((epw.T_out[h - 1], epw.T_out[h]))
        assert lo - 1e-9 <= s["T_out"][i] <= hi + 1e-9
    # Summer irradiance on the south facade peaks in the hundreds of W/m2.
    assert 200 < s["I_sol_s"].max() < 1000


# ------------------------------------------------------------------ weather files the scenario refuses

def _write_epw(path, table):
    """An hourly EPW of a pyctrl.weather.Weather year: the fields the readers use, placeholders elsewhere."""
    days = (31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31)
    header = [f"LOCATION,Test,,,pyctrl,000000,{table.latitude!r},{table.longitude!r},{table.time_zone!r},100.0"]
    header += ["DESIGN CONDITIONS,0", "TYPICAL/EXTREME PERIODS,0", "GROUND TEMPERATURES,0",
               "HOLIDAYS/DAYLIGHT SAVINGS,No,0,0,0", "COMMENTS 1,written by tests/test_scenario.py", "COMMENTS 2,",
               "DATA PERIODS,1,1,Data,Sunday,1/ 1,12/31"]
    rows, k = [], 0
    for month, n in enumerate(days, start=1):
        for day in range(1, n + 1):
            for hour in range(1, 25):
                rows.append(f"2011,{month},{day},{hour},0,?9?9,{float(table.T_dry[k])!r},0.0,80,101325,0,0,300,"
                            f"{float(table.ghi[k])!r},{float(table.dni[k])!r},{float(table.dhi[k])!r},0,0,0,0,180,"
                            f"{float(table.wind[k])!r}")
                k += 1
    path.write_text("\n".join(header + rows) + "\n", encoding="latin-1")
    return header, rows


def _scenario_cli(tmp_path, weather_file):
    env = pyctrl_child_env()
    return subprocess.run([sys.executable, "-m", "pyctrl.cli", "neighborhood", "scenario", "--period", "winter",
                           "--weather", str(weather_file), "--output", str(tmp_path / "out")],
                          capture_output=True, text=True, env=env, timeout=300)


@pytest.fixture(scope="module")
def synthetic_epw(tmp_path_factory):
    path = tmp_path_factory.mktemp("epw") / "synthetic.epw"
    header, rows = _write_epw(path, synthetic_table())
    return path, header, rows


def test_an_epw_of_the_synthetic_year_gives_the_synthetic_scenario(synthetic_epw, winter, tmp_path):
    # The file goes through pyctrl.weather and the resampling onto the hourly grid; the
    # synthetic year skips the file: both must give the same profiles, to the last bit.
    s = write_scenario(tmp_path / "s", "winter", seed=5, weather=str(synthetic_epw[0]))
    ref = read_scenario(winter)
    assert s.names == ref.names
    np.testing.assert_array_equal(s.data, ref.data)
    assert s.meta["pv_kwp"] == ref.meta["pv_kwp"] and s.meta["weather"] == str(synthetic_epw[0].resolve())


@pytest.mark.parametrize("marker", ["99.9", "9999"])
def test_scenario_refuses_an_epw_missing_value_marker_in_the_dry_bulb(synthetic_epw, tmp_path, marker):
    _, header, rows = synthetic_epw
    i = 1000
    fields = rows[i].split(",")
    fields[6] = marker
    bad = tmp_path / "missing.epw"
    bad.write_text("\n".join(header + rows[:i] + [",".join(fields)] + rows[i + 1:]) + "\n", encoding="latin-1")
    proc = _scenario_cli(tmp_path, bad)
    assert proc.returncode != 0
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in proc.stderr, proc.stderr
    assert f"{bad} line {len(header) + i + 1}: field 7 (dry bulb temperature) = {marker} is a missing-value " \
           f"marker" in lines[0], lines[0]
    assert not (tmp_path / "out" / "profiles.csv").exists()


def test_scenario_refuses_a_year_with_a_gap_and_a_table_without_wind(tmp_path):
    w = weather.synthetic(start_day=1, days=30, seed=1)
    short = tmp_path / "month.mos"
    weather.write_mos(short, w)
    with pytest.raises(SettingsError, match=r"month\.mos: 720 rows 3600 s apart cover 30 days"):
        write_scenario(tmp_path / "s", "winter", weather=str(short))
    year = weather.synthetic(seed=1)
    with pytest.raises(SettingsError, match="no wind speed"):
        hourly(year, "synthetic(seed=1)")


def test_the_pv_factor_scales_the_sizing_and_is_recorded(winter, tmp_path):
    """--pv-factor multiplies the plant-based rule (the yearly use is reused from the cache)."""
    base = json.loads((winter / "scenario.json").read_text())
    env = pyctrl_child_env()
    p = subprocess.run([sys.executable, "-m", "pyctrl.cli", "neighborhood", "scenario", "--period", "winter",
                        "--seed", "5", "--pv-factor", "1.2", "--output", str(tmp_path / "f12")],
                       capture_output=True, text=True, env=env, timeout=600)
    assert p.returncode == 0, p.stderr
    meta = json.loads((tmp_path / "f12" / "scenario.json").read_text())
    assert meta["pv_sizing"]["factor"] == 1.2
    # whole 230 Wp panels: the total moves by the factor within a panel per dwelling
    assert sum(meta["pv_kwp"]) == pytest.approx(1.2 * sum(base["pv_kwp"]), abs=0.23 * N_DWELLINGS)
    assert meta["pv_use_ratio_total"] == pytest.approx(1.2 * base["pv_use_ratio_total"], rel=0.03)


@pytest.mark.parametrize("factor", ["0", "-1", "11"])
def test_a_pv_factor_outside_its_range_is_refused_before_any_work(tmp_path, factor):
    env = pyctrl_child_env()
    p = subprocess.run([sys.executable, "-m", "pyctrl.cli", "neighborhood", "scenario", "--period", "winter",
                        "--pv-factor", factor, "--output", str(tmp_path / "out")],
                       capture_output=True, text=True, env=env, timeout=120)
    assert p.returncode == 2, p.stderr
    assert "--pv-factor must be in (0, 10]" in p.stderr and "Traceback" not in p.stderr
    assert not (tmp_path / "out" / "scenario.json").exists()
