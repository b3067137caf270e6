# SPDX-License-Identifier: BSD-3-Clause
"""sweep --plant: what the Modelica plant cannot run is refused before any work, naming the
strategy, and the two plants' runs never share a key.  (The Modelica sweep itself runs in the
OpenModelica stage: tests/test_omc_neighbourhood.py::test_sweep_runs_on_the_modelica_plant.)"""
import subprocess
import sys

import pytest

from conftest import pyctrl_child_env
from pyctrl.errors import SettingsError
from pyctrl.neighborhood import run, sweep


def cli(*args, timeout=120):
    return subprocess.run([sys.executable, "-m", "pyctrl.cli", "neighborhood", "sweep", *args], capture_output=True,
                          text=True, timeout=timeout, env=pyctrl_child_env())


def test_native_strategy_refused_before_any_work(tmp_path):
    out = tmp_path / "out"
    p = cli("--plant", "modelica", "--strategies", "reference,native:dhw_reference", "--periods", "winter",
            "-o", str(out))
    assert p.returncode == 2, p.stderr
    assert "'dhw_reference' (native:dhw_reference)" in p.stderr and "Modelica plant" in p.stderr, p.stderr
    assert not out.exists()


def test_the_c_plant_still_takes_native_targets(tmp_path):
    cases = sweep.select_cases("native:dhw_reference")
    sweep.check_plant("c", cases)
    with pytest.raises(SettingsError, match="dhw_reference"):
        sweep.check_plant("modelica", cases)


def test_unknown_plant_and_cut_windows_refused(tmp_path):
    cases = sweep.select_cases("reference")
    with pytest.raises(SettingsError, match="plant 'dymola'"):
        sweep.execute(cases, ["winter"], tmp_path / "a", plant="dymola")
    with pytest.raises(SettingsError, match="Modelica plant only"):
        sweep.execute(cases, ["winter"], tmp_path / "b", plant="c", window_hours=2)
    with pytest.raises(SettingsError, match="has only 72 h"):
        sweep.execute(cases, ["winter"], tmp_path / "c", plant="modelica", window_hours=73)
    assert not any((tmp_path / n).exists() for n in "abc")
    p = cli("--plant", "dymola", "--periods", "winter", "-o", str(tmp_path / "d"))
    assert p.returncode == 2 and "--plant" in p.stderr


def test_modelica_sample_period_refused():
    from pyctrl.neighborhood import modelica_plant

    with pytest.raises(SettingsError, match="'clock_dhw'.*every 60 s, got sample period 30"):
        modelica_plant.check_supported("clock_dhw", 30.0)
    with pytest.raises(SettingsError, match="every 60 s"):
        modelica_plant.run_case("reference", None, "winter", "/nonexistent/never-made", sample_period=30.0)


def test_keys_differ_by_plant_and_window():
    case = sweep.select_cases("reference")[0]
    c = sweep.run_identity(case, "winter", 0)
    m = sweep.run_identity(case, "winter", 0, plant="modelica")
    cut = sweep.run_identity(case, "winter", 0, plant="modelica", window_hours=6)
    assert "plant" not in c and m["plant"] == "modelica" and cut["stop_time"] == m["start"] + 6 * 3600.0
    assert len({run.run_key(c), run.run_key(m), run.run_key(cut)}) == 3
    # the C identity is the one of earlier sweeps: their results are still found
    assert c == run.run_identity(case.target, case.settings, "winter", 0, None)


def test_the_modelica_plant_gets_profiles_csv_where_a_folder_has_only_the_binary(tmp_path):
    """The Modelica table reader needs profiles.csv; a scenario written without it (long periods)
    gets one from profiles.bin before a Modelica run or sweep reads it."""
    from pyctrl.neighborhood.modelica_plant import _ensure_profiles_csv
    from pyctrl.neighborhood.scenario import read_scenario, write_scenario

    folder = tmp_path / "scen"
    write_scenario(folder, "2011-03-18:2011-03-19", 0, None, csv=False)
    assert not (folder / "profiles.csv").exists()
    _ensure_profiles_csv(folder)
    assert (folder / "profiles.csv").is_file()
    import numpy as np

    with_csv = read_scenario(folder)
    (folder / "profiles.bin").unlink()  # read the CSV alone now
    only_csv = read_scenario(folder)
    assert np.array_equal(np.asarray(with_csv.data), np.asarray(only_csv.data))


def test_a_build_waits_for_the_one_under_way_and_takes_its_executable(tmp_path):
    """Runs that start together compile CaseStudy once: a build() that finds the cache folder's
    lock held waits, and then takes the executable the holder finished instead of compiling
    (here omc does not even exist, so compiling would fail)."""
    import fcntl
    import threading

    from pyctrl.neighborhood import modelica_plant

    folder = tmp_path / "cache"
    folder.mkdir()
    got = {}

    def build():
        try:
            got["result"] = modelica_plant.build(omc=tmp_path / "no-omc", folder=folder)
        except Exception as e:  # noqa: BLE001 - reported by the assertion below
            got["error"] = e

    with open(folder / ".build.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        t = threading.Thread(target=build)
        t.start()
        t.join(1.0)
        assert t.is_alive(), f"build() did not wait for the lock: {got}"
        for name in ("CaseStudy", "CaseStudy_init.xml"):
            (folder / name).write_text("")
    t.join(30)
    assert got.get("result") == (folder / "CaseStudy", {}), got


def test_a_run_whose_identity_changed_after_planning_fails_saying_what_changed(tmp_path):
    """The worker recomputes the identity; if the plant changed since the sweep planned the run
    (a rebuilt library), it writes no result under the old key but an error naming the field."""
    import json

    case = sweep.select_cases("reference")[0]
    planned = dict(sweep.run_identity(case, "winter", 0), pyctrl_version="0.0.0-before-the-rebuild")
    key = run.run_key(planned)
    row = sweep.run_one(case, "winter", tmp_path, 0, tmp_path / "scenarios", key=key, planned=planned)
    assert "identity changed after the sweep planned it" in row["status"] and "pyctrl_version" in row["status"]
    err = json.loads((sweep.run_dir(tmp_path, "winter", case, key=key) / "error.json").read_text())
    assert "pyctrl_version 0.0.0-before-the-rebuild ->" in err["error"]
    assert not (sweep.run_dir(tmp_path, "winter", case, key=key) / "run.json").exists()
