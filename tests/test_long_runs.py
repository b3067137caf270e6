# SPDX-License-Identifier: BSD-3-Clause
"""Long runs of the neighbourhood: the binary profiles file the C plant reads a day at a time,
the scenario written a month at a time, and a result that keeps only the plant's sums and
totals (issue "The neighbourhood, calibrated": memory flat in the length of the period).
The figures (a year's time and memory) are in bench/neighborhood_year.py, not here."""
import json
import shutil
import struct

import numpy as np
import pytest

import pyctrl
from pyctrl import _profiles
from pyctrl.errors import SettingsError, SimulationError
from pyctrl.neighborhood import metrics
from pyctrl.neighborhood import run as nbh_run
from pyctrl.neighborhood import scenario as nbh_scenario

DAY = 86400.0
START = 5097600.0  # 2011-03-01 (day 59)


@pytest.fixture(scope="module")
def two_days(tmp_path_factory):
    """A two-day scenario folder with both files (profiles.bin and profiles.csv)."""
    d = tmp_path_factory.mktemp("long") / "scen"
    s = nbh_scenario.write_scenario(d, "2011-03-01:2011-03-03", seed=5)
    assert (d / "profiles.bin").is_file() and (d / "profiles.csv").is_file()
    return d, s


def _sim(folder, stop=START + 6 * 3600.0, **kw):
    return pyctrl.simulate("neighborhood", "native:dhw_reference", None, start_time=START, stop_time=stop,
                           period=60.0, params={"scenario": str(folder)}, **kw)


def _only(src, dst, name):
    dst.mkdir()
    shutil.copy(src / "scenario.json", dst)
    shutil.copy(src / name, dst)
    return dst


def test_the_plant_reads_the_binary_file_as_it_reads_the_csv(two_days, tmp_path):
    d, _ = two_days
    from_bin = _sim(_only(d, tmp_path / "b", "profiles.bin"), stop=START + 2 * DAY)
    from_csv = _sim(_only(d, tmp_path / "c", "profiles.csv"), stop=START + 2 * DAY)
    # two days span two of the plant's one-day blocks: the second is read during the run
    np.testing.assert_array_equal(from_bin.data, from_csv.data)


def test_the_written_scenario_reads_back_as_generated(two_days):
    d, written = two_days
    again = nbh_scenario.generate("2011-03-01:2011-03-03", seed=5)
    back = nbh_scenario.read_scenario(d)
    assert back.names == again.names == written.names == nbh_scenario.column_names()
    np.testing.assert_array_equal(np.asarray(back.data), again.data)
    names, some = _profiles.read(d, columns=["T_out", "time"])
    assert names == ["T_out", "time"] and np.array_equal(some[:, 1], again["time"])
    # the CSV beside it holds the same doubles
    csv_only = np.loadtxt(d / "profiles.csv", delimiter=",", skiprows=1)
    np.testing.assert_array_equal(csv_only, again.data)


def test_a_long_period_is_rendered_in_chunks_that_match_on_disk_and_in_memory(tmp_path):
    period = "2011-02-01:2011-03-15"  # 42 days: two chunks of CHUNK_DAYS (31) from its start
    written = nbh_scenario.write_scenario(tmp_path / "s", period, seed=5)
    assert not (tmp_path / "s" / "profiles.csv").exists()  # longer than CSV_MAX_DAYS
    in_memory = nbh_scenario.generate(period, seed=5)
    np.testing.assert_array_equal(np.asarray(written.data), in_memory.data)
    t = in_memory["time"]
    assert np.array_equal(np.diff(t), np.full(len(t) - 1, 60.0))
    # the Modelica tables read text: ensure_csv writes it from the binary file, exactly
    path = nbh_scenario.ensure_csv(tmp_path / "s")
    np.testing.assert_array_equal(np.loadtxt(path, delimiter=",", skiprows=1), in_memory.data)


def _corrupt(src, dst, edit):
    dst.mkdir()
    shutil.copy(src / "scenario.json", dst)
    raw = bytearray((src / "profiles.bin").read_bytes())
    edit(raw)
    (dst / "profiles.bin").write_bytes(bytes(raw))
    return dst


def _offset(raw):
    return struct.unpack("<Q", bytes(raw[8:16]))[0]


@pytest.mark.parametrize("case, edit, message", [
    ("magic", lambda raw: raw.__setitem__(slice(0, 8), b"NOTPROFS"), "not a profiles file"),
    ("short", lambda raw: raw.__delitem__(slice(len(raw) - 8, len(raw))), "bytes of rows, expected"),
    ("header", lambda raw: raw.__setitem__(slice(16, 20), b"tim_"), "header column 1"),
    ("negative", lambda raw: raw.__setitem__(
        slice(_offset(raw) + (1500 * 168 + 3) * 8, _offset(raw) + (1500 * 168 + 4) * 8),
        struct.pack("<d", -5.0)), "row 1501, column P_pv_avail[1] is negative"),
    ("nan", lambda raw: raw.__setitem__(
        slice(_offset(raw) + (2000 * 168 + 1) * 8, _offset(raw) + (2000 * 168 + 2) * 8),
        struct.pack("<d", float("nan"))), "row 2001, column T_out is not a finite number"),
    ("time", lambda raw: raw.__setitem__(
        slice(_offset(raw) + 2500 * 168 * 8, _offset(raw) + (2500 * 168 + 1) * 8),
        struct.pack("<d", 1.0)), "row 2501 has time 1"),
])
def test_a_damaged_binary_file_is_refused_before_the_run_naming_the_row(two_days, tmp_path, case, edit, message):
    d, _ = two_days
    bad = _corrupt(d, tmp_path / case, edit)
    with pytest.raises(SimulationError) as e:
        _sim(bad)
    assert message in str(e.value) and "profiles.bin" in str(e.value)
    assert e.value.partial is None  # nothing ran: rows in the second day are checked too


def test_simulate_keeps_only_the_columns_asked_for(two_days):
    d, _ = two_days
    full = _sim(d)
    few = _sim(d, columns=["hp_kwh", "T_top[7]", "time", "hp_kwh"])
    assert few.names == ["time", "hp_kwh", "T_top[7]"]
    np.testing.assert_array_equal(few.data, full.data[:, [full.names.index(n) for n in few.names]])
    with pytest.raises(SimulationError) as e:
        _sim(d, columns=["hp_kwh", "T_top[34]"])
    assert e.value.status == 2 and 'column "T_top[34]"' in str(e.value)


def test_the_metrics_of_the_plants_sums_equal_those_of_the_full_table(two_days):
    d, _ = two_days
    full = _sim(d, stop=START + 2 * DAY)
    sums = _sim(d, stop=START + 2 * DAY, columns=metrics.LONG_RUN_COLUMNS)
    assert len(sums.names) == len(metrics.LONG_RUN_COLUMNS) < len(full.names) / 30
    for window in (None, START + DAY):  # with a warm-up day, the running totals count from its end
        a = metrics.compute(full, None, window_start=window)
        b = metrics.compute(sums, None, window_start=window, n_dwellings=33)
        # the same figures; sums taken in another order may differ in the last digit
        assert a.keys() == b.keys()
        for k in metrics.FULL_TABLE_ONLY:  # the per-mode split needs the rows: known, and None, not wrong
            assert a[k] is not None and b[k] is None, k
        for k in a:
            if k in metrics.FULL_TABLE_ONLY:
                continue
            if a[k] is None or isinstance(a[k], str):
                assert b[k] == a[k], k
            else:
                assert b[k] == pytest.approx(a[k], rel=1e-12, abs=1e-9), k
        assert a["min_voltage_v"] is not None and a["self_consumption"] is not None


def test_the_pv_factor_is_part_of_a_runs_identity_and_of_its_scenario(two_days, tmp_path):
    a = nbh_run.run_identity("reference", None, "2011-03-02:2011-03-03", warmup_days=1)
    b = nbh_run.run_identity("reference", None, "2011-03-02:2011-03-03", warmup_days=1, pv_factor=1.2)
    assert a["pv_factor"] == 1.0 and b["pv_factor"] == 1.2 and nbh_run.run_key(a) != nbh_run.run_key(b)
    assert len(a["plant_library_sha256"]) == 64
    d, _ = two_days
    with pytest.raises(SettingsError, match=r"PV factor 1\.0.*PV factor 1\.2"):
        nbh_run.ensure_scenario("2011-03-01:2011-03-03", 5, d, None, pv_factor=1.2)
    with pytest.raises(SettingsError, match="--pv-factor must be in"):
        nbh_run.run_identity("reference", None, "winter", pv_factor=0)
    meta = json.loads((d / "scenario.json").read_text())
    assert meta["pv_sizing"]["factor"] == 1.0
