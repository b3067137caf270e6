# SPDX-License-Identifier: BSD-3-Clause
"""Weather: the Python readers (pyctrl.weather) on the real Uccle files, the C reader
(csrc/models/weather.c) against them through the building model's outputs, the synthetic
default (seeded), the .mos writer read back by C, and the errors of both readers.

The real files are the Uccle TMYx year shipped in python/pyctrl/data/weather/.
"""
from pathlib import Path

import numpy as np
import pytest

import pyctrl
from pyctrl import weather
from pyctrl.errors import SettingsError, SimulationError

EPW = weather.bundled("uccle")  # the real Uccle year, shipped with pyctrl (python/pyctrl/data/weather)
MOS = weather.bundled("uccle-mos")


def _through_c(path, start_day=100, days=3, period=900.0):
    """T_out, GHI, DNI, DHI as the C reader gives them to the building model."""
    start = (start_day - 1) * 86400.0
    r = pyctrl.simulate("building", "native:hysteresis", period=period, start_time=start,
                        stop_time=start + days * 86400.0, params={"weather": str(path)})
    return r.time, {k: r[c] for k, c in (("T_dry", "T_out"), ("ghi", "GHI"), ("dni", "DNI"), ("dhi", "DHI"))}


def test_uccle_files_have_sane_yearly_values():
    for w in (weather.read_epw(EPW), weather.read_mos(MOS)):
        assert len(w.time) == 8760 and w.step == 3600.0
        assert w.latitude == pytest.approx(50.797, abs=1e-3) and w.longitude == pytest.approx(4.358, abs=1e-3)
        assert w.time_zone == 1.0
        assert 9.5 < w.T_dry.mean() < 12.0          # Uccle: about 10-11 degC
        assert 950 < w.ghi.sum() / 1000 < 1200      # kWh/m2 per year (hourly means in W/m2)
        assert w.T_dry.min() < -3 and w.T_dry.max() > 28
        # Night has no sun; and GHI is about DNI*cos(z) + DHI, so DHI <= GHI where it is not noise.
        assert np.all(w.ghi[w.dhi > 0] + 1 >= w.dhi[w.dhi > 0])


def test_epw_and_mos_give_the_same_weather_at_interior_instants():
    e, m = weather.read_epw(EPW), weather.read_mos(MOS)
    # The .mos drops EPW's hour 8760 and repeats hour 1 at t=0, so compare away from New Year.
    t = np.arange(2 * 3600.0, 8758 * 3600.0, 977.0)
    a, b = e.at(t), m.at(t)
    for k in a:
        np.testing.assert_allclose(a[k], b[k], atol=1e-9, err_msg=k)


@pytest.mark.parametrize("path", [EPW, MOS], ids=["epw", "mos"])
def test_c_and_python_readers_agree(path):
    t, c = _through_c(path)
    p = weather.read(path).at(t)
    for k in c:
        np.testing.assert_allclose(c[k], p[k], atol=1e-9, rtol=0, err_msg=k)
    assert c["ghi"].max() > 100  # a spring day with sun: the comparison is not all zeros


def test_year_wraps_in_c_and_python():
    # From December 31 into January 1: both interpolate from the last row to the first.
    start = 364 * 86400.0 + 20 * 3600.0
    r = pyctrl.simulate("building", "native:hysteresis", period=600.0, start_time=start,
                        stop_time=start + 8 * 3600.0, params={"weather": str(EPW)})
    p = weather.read_epw(EPW).at(r.time)
    np.testing.assert_allclose(r["T_out"], p["T_dry"], atol=1e-9)
    assert r.time[-1] > 365 * 86400.0


def test_c_south_facade_irradiance_matches_pvlib_isotropic(tmp_path):
    pvlib = pytest.importorskip("pvlib")
    import pandas as pd
    w = weather.synthetic(start_day=60, days=5, seed=3)
    path = tmp_path / "w.mos"
    weather.write_mos(path, w)
    start = 59 * 86400.0
    r = pyctrl.simulate("building", "native:hysteresis", period=300.0, start_time=start,
                        stop_time=start + 5 * 86400.0 - 3600.0, params={"weather": str(path)})
    at = w.at(r.time)
    stamps = pd.Timestamp("2019-01-01", tz="Etc/GMT-1") + pd.to_timedelta(r.time, unit="s")
    sun = pvlib.location.Location(w.latitude, w.longitude, tz="Etc/GMT-1").get_solarposition(stamps)
    poa = pvlib.irradiance.get_total_irradiance(90, 180, sun["apparent_zenith"], sun["azimuth"], at["dni"],
                                                at["ghi"], at["dhi"], albedo=0.2, model="isotropic")
    ref = np.nan_to_num(poa["poa_global"].to_numpy())
    # Daily totals on the south facade within 3 % (Spencer's sun position against pvlib's).
    total_c, total_ref = np.trapezoid(r["I_south"], r.time), np.trapezoid(ref, r.time)
    assert total_ref > 1e6
    assert total_c == pytest.approx(total_ref, rel=0.03)
    assert np.corrcoef(r["I_south"], ref)[0, 1] > 0.99


def test_synthetic_is_reproducible_per_seed_and_differs_across_seeds():
    a, b, c = weather.synthetic(1, 14, seed=7), weather.synthetic(1, 14, seed=7), weather.synthetic(1, 14, seed=8)
    for k in ("T_dry", "ghi", "dni", "dhi"):
        np.testing.assert_array_equal(getattr(a, k), getattr(b, k))
    assert np.abs(a.T_dry - c.T_dry).max() > 0.5
    assert np.abs(a.ghi - c.ghi).max() > 20


def test_synthetic_year_is_plausible_for_uccle():
    w = weather.synthetic(seed=0)
    assert len(w.time) == 8760 and w.time[0] == 3600.0
    assert 9.0 < w.T_dry.mean() < 12.0
    assert 800 < w.ghi.sum() / 1000 < 1250
    winter, summer = w.T_dry[: 31 * 24].mean(), w.T_dry[181 * 24: 212 * 24].mean()
    assert winter < 6 < 15 < summer
    night = w.ghi[(np.arange(8760) % 24) < 4]  # hours ending 01:00-04:00
    assert np.all(night == 0)
    assert np.all(w.dhi <= w.ghi + 1e-9)


def test_write_mos_round_trip_and_c_reads_it(tmp_path):
    w = weather.synthetic(start_day=20, days=4, seed=1)
    path = tmp_path / "syn.mos"
    weather.write_mos(path, w)
    back = weather.read_mos(path)
    for k in ("time", "T_dry", "ghi", "dni", "dhi"):
        np.testing.assert_array_equal(getattr(back, k), getattr(w, k))
    t, c = _through_c(path, start_day=20, days=3, period=1800.0)
    p = w.at(t)
    for k in c:
        np.testing.assert_allclose(c[k], p[k], atol=1e-9, err_msg=k)


def test_default_weather_without_file_runs_and_is_winter_in_january():
    r = pyctrl.simulate("building", "native:hysteresis", period=900.0, stop_time=2 * 86400.0)
    assert -5 < r["T_out"].mean() < 8
    assert r["GHI"].max() > 100 and r["GHI"].min() == 0.0


def test_readers_name_file_line_and_field(tmp_path):
    text = MOS.read_text()
    bad = tmp_path / "bad.mos"
    lines = ["#1", "double tab1(3,30)", "#LOCATION,X,,,s,0,50.0,4.0,1.0,0",
             "\t".join(["0"] + ["1"] * 29), "\t".join(["3600", "1", "1", "1", "1", "1", "1", "1", "abc"] + ["1"] * 21),
             "\t".join(["7200"] + ["1"] * 29)]
    bad.write_text("\n".join(lines) + "\n")
    with pytest.raises(SettingsError, match=r"bad\.mos line 5"):
        weather.read_mos(bad)
    with pytest.raises(SimulationError, match=r"bad\.mos line 5: field 9"):
        pyctrl.simulate("building", "native:hysteresis", period=900, stop_time=900, params={"weather": str(bad)})
    missing = tmp_path / "nope.epw"
    with pytest.raises(SimulationError, match=r"nope\.epw: cannot open"):
        pyctrl.simulate("building", "native:hysteresis", period=900, stop_time=900, params={"weather": str(missing)})
    hot = tmp_path / "hot.epw"
    if text is not None:
        src = EPW.read_text(encoding="latin-1").splitlines()
        fields = src[20].split(",")
        fields[6] = "99.9"  # EPW's "missing" dry bulb
        src[20] = ",".join(fields)
        hot.write_text("\n".join(src) + "\n", encoding="latin-1")
        with pytest.raises(SettingsError, match=r"hot\.epw line 21: field 7 \(dry bulb temperature\)"):
            weather.read_epw(hot)
        with pytest.raises(SimulationError, match=r"hot\.epw line 21: field 7 \(dry bulb temperature\)"):
            pyctrl.simulate("building", "native:hysteresis", period=900, stop_time=900, params={"weather": str(hot)})


def _tiny_mos(path, value, column):
    """A three-row hourly .mos (enough for both readers) with ``value`` in ``column`` (1-based) of row 2."""
    rows = []
    for k in range(3):
        row = [str(3600.0 * k), "5.0"] + ["1"] * 28
        if k == 1:
            row[column - 1] = value
        rows.append("\t".join(row))
    path.write_text("\n".join(["#1", "double tab1(3,30)", "#LOCATION,X,,,s,0,50.0,4.0,1.0,0"] + rows) + "\n")


@pytest.mark.parametrize("column", [2, 9, 5], ids=["dry-bulb", "ghi", "unused-column"])
def test_nan_in_a_mos_is_not_a_value_in_c_and_python(tmp_path, column):
    path = tmp_path / "nan.mos"
    _tiny_mos(path, "NaN", column)
    expected = rf"nan\.mos line 5, field {column}: NaN is not a value"
    with pytest.raises(SettingsError, match=expected):
        weather.read_mos(path)
    with pytest.raises(SimulationError, match=expected):
        pyctrl.simulate("building", "native:hysteresis", period=900, stop_time=900, params={"weather": str(path)})
    _tiny_mos(path, "2.0", column)  # the same file with a number there reads
    assert len(weather.read_mos(path).time) == 3


@pytest.mark.parametrize("value, marker", [("99.9", True), ("9999", True), ("85", False)])
def test_a_missing_value_marker_is_named_as_such_by_both_readers(tmp_path, value, marker):
    path = tmp_path / "gap.mos"
    _tiny_mos(path, value, 2)
    what = "is a missing-value marker, not data" if marker else r"is outside \[-70, 70\]"
    expected = rf"gap\.mos line 5: field 2 \(dry bulb temperature\) = {value} {what}"
    with pytest.raises(SettingsError, match=expected):
        weather.read_mos(path)
    with pytest.raises(SimulationError, match=expected):
        pyctrl.simulate("building", "native:hysteresis", period=900, stop_time=900, params={"weather": str(path)})


def test_wind_is_read_checked_and_optional(tmp_path):
    path = tmp_path / "w.mos"
    _tiny_mos(path, "4.5", 17)
    w = weather.read_mos(path)
    assert list(w.wind) == [1.0, 4.5, 1.0] and w.at([3600.0])["wind"][0] == 4.5
    _tiny_mos(path, "999", 17)
    with pytest.raises(SettingsError, match=r"line 5: field 17 \(wind speed\) = 999 is a missing-value marker"):
        weather.read_mos(path)
    short = tmp_path / "short.mos"
    rows = ["\t".join([str(3600.0 * k), "5.0"] + ["1"] * 9) for k in range(3)]
    short.write_text("\n".join(["#1", "double tab1(3,11)", "#LOCATION,X,,,s,0,50.0,4.0,1.0,0"] + rows) + "\n")
    w = weather.read_mos(short)
    assert w.wind is None and "wind" not in w.at([0.0])


def test_read_picks_the_format_by_content_like_c_and_names_unreadable_files(tmp_path):
    path = tmp_path / "table.txt"
    _tiny_mos(path, "2.0", 2)
    assert len(weather.read(path).time) == 3
    other = tmp_path / "other.txt"
    other.write_text("hello\n")
    with pytest.raises(SettingsError, match=r"other\.txt: neither EPW"):
        weather.read(other)
    with pytest.raises(SettingsError, match=r"nope\.epw: cannot open"):
        weather.read(tmp_path / "nope.epw")


# ------------------------------------------------------------------ radiation timing against the sun

def _moved(w, hours):
    """The table with its radiation rows moved ``hours`` later (a file whose clock slipped)."""
    roll = lambda a: np.roll(a, hours)  # noqa: E731
    return weather.Weather(w.time, w.T_dry, roll(w.ghi), roll(w.dni), roll(w.dhi), w.latitude, w.longitude,
                           w.time_zone, wind=np.full(len(w.time), 3.0))


def test_solar_noon_of_the_check_is_pvlibs():
    pvlib = pytest.importorskip("pvlib")
    import pandas as pd

    # Uccle, 1 February and 3 November (the equation of time's extremes, about -14 and +16 min).
    for doy in (32, 307):
        day = pd.Timestamp("2019-01-01", tz="UTC") + pd.Timedelta(days=doy - 1)
        noon = pvlib.solarposition.sun_rise_set_transit_spa(pd.DatetimeIndex([day]), 50.8, 4.36)["transit"].iloc[0]
        utc_s = (noon - day).total_seconds()
        assert weather.solar_noon(doy, 4.36, 1.0) - 3600.0 == pytest.approx(utc_s, abs=60)


def test_the_timing_check_passes_an_on_time_year_and_catches_a_slipped_one(tmp_path):
    pytest.importorskip("pvlib")
    w = weather.synthetic(seed=3)  # clear sky evaluated at mid-hour: on time by construction
    t = weather.radiation_timing(w)
    assert t.clear_days >= 10 and abs(t.offset_s) < 300 and not t.off, t
    ok = tmp_path / "ok.mos"
    weather.write_mos(ok, w)
    import warnings

    with warnings.catch_warnings():
        warnings.simplefilter("error", weather.RadiationTimingWarning)
        weather.read(ok)
    late = _moved(w, 1)
    t = weather.radiation_timing(late)
    assert 50 * 60 < t.offset_s < 70 * 60 and t.off, t
    path = tmp_path / "late.mos"
    weather.write_mos(path, late)
    with pytest.warns(weather.RadiationTimingWarning, match=r"late\.mos: the clear-day radiation centroid is 6\d min "
                                                            r"after solar noon"):
        weather.read(path)
    # The neighbourhood tries the half-hour placements only: an hour's slip is used as read, said so.
    from pyctrl.neighborhood._weather import load_weather

    with pytest.warns(weather.RadiationTimingWarning, match="no half-hour placement fixes it"):
        hw = load_weather(path)
    assert hw.notes["radiation_shift_s"] == 0.0
    # Half an hour early (the rows' means centred on their stamps) is recognised and placed at the stamps.
    half = tmp_path / "half.mos"
    weather.write_mos(half, weather.Weather(w.time, w.T_dry, w.at(w.time)["ghi"],
                                            w.at(w.time)["dni"], w.at(w.time)["dhi"], w.latitude, w.longitude,
                                            w.time_zone, wind=np.full(len(w.time), 3.0)))
    with pytest.warns(weather.RadiationTimingWarning, match="placed 30 min later"):
        hw = load_weather(half)
    assert hw.notes["radiation_shift_s"] == 1800.0 and abs(hw.notes["radiation_centroid_s"]) < 300


@pytest.mark.parametrize("path", [EPW, MOS], ids=["epw", "mos"])
def test_uccle_radiation_is_half_an_hour_early_and_on_time_at_its_stamps(path):
    # Read as EPW/TMY3 define it (means over the hour ending at the stamp), the TMYx year's
    # clear days peak about 30 min before solar noon: the check says so.
    with pytest.warns(weather.RadiationTimingWarning, match=r"centroid is (2\d|3\d) min before solar noon"):
        w = weather.read(path)
    as_read = weather.radiation_timing(w)
    assert as_read.off and -40 * 60 < as_read.offset_s < -20 * 60 and as_read.clear_days >= 30
    # Each mean centred on its own stamp, the centroid is at solar noon within 10 min; the
    # neighbourhood reads the file so (and records it in its scenarios).
    assert abs(weather.radiation_timing(w.shifted(1800.0)).offset_s) <= 600
    pytest.importorskip("pvlib")
    from pyctrl.neighborhood._weather import load_weather

    with pytest.warns(weather.RadiationTimingWarning, match="placed 30 min later"):
        hw = load_weather(path)
    assert hw.notes["radiation_shift_s"] == 1800.0
    assert abs(hw.notes["radiation_centroid_s"]) <= 600
    assert hw.notes["radiation_centroid_as_read_s"] == pytest.approx(as_read.offset_s)
    # The shift moves the radiation only: the C reader (no shift) and pyctrl.weather (shift 0)
    # still agree, the temperature is untouched and each hour's mean is the mean of the two
    # rows around it.
    s = w.shifted(1800.0)
    t = np.arange(5 * 3600.0, 8000 * 3600.0, 3600.0)
    np.testing.assert_array_equal(s.at(t)["T_dry"], w.at(t)["T_dry"])
    k = np.searchsorted(w.time, t)  # the row stamped at t (the hour ending there)
    assert np.array_equal(w.time[k], t)
    np.testing.assert_allclose(s.at(t - 1800.0)["ghi"], 0.5 * (w.ghi[k] + w.ghi[k - 1]), atol=1e-9)
