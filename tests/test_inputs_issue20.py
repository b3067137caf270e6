# SPDX-License-Identifier: BSD-3-Clause
"""Issue 20 (red team): inputs that were taken or refused wrongly; one group of tests per defect.

N5  a controller module in the working directory is found by every ``pyctrl`` command, and by
    the processes they start (the console script has no cwd on sys.path, unlike ``python -m``);
N6  the years of ``--period START:END`` count: END after START as typed, at most a year later;
N10 exit 2 for a missing omc in ``neighborhood run --plant modelica`` and for settings a controller
    rejects with TypeError in ``fmu export-controller``, as elsewhere;
N12 a one-hour temperature spike or an impossible irradiance is refused when weather is read.
"""
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from pyctrl import weather as pyctrl_weather
from pyctrl.errors import SettingsError
from weather_edits import DNI_COLUMN, GHI_COLUMN, T_COLUMN, set_field, synthetic_year  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
DAY = "2011-03-18:2011-03-19"
SEED = 5  # the seed other tests size the PV for: its sizing is cached


def entry_point(*args, cwd, env=None, timeout=300):
    """Run ``pyctrl`` as the console script does: no current folder on sys.path (``python -m``
    and ``python -c`` would add one, and hide the defect)."""
    script = Path(sys.executable).with_name("pyctrl")
    if script.is_file():
        cmd = [sys.executable, str(script)]
    elif sys.version_info >= (3, 11):
        cmd = [sys.executable, "-P", "-c", "import sys; from pyctrl.cli import main; sys.exit(main())"]
    else:  # pragma: no cover
        pytest.skip("no pyctrl console script beside this interpreter and no -P (Python < 3.11)")
    env = dict(os.environ if env is None else env)
    # This process's own folder must not be what makes the module importable.
    env["PYTHONPATH"] = os.pathsep.join(p for p in env.get("PYTHONPATH", "").split(os.pathsep)
                                        if p and Path(p).resolve() != Path(cwd).resolve())
    return subprocess.run(cmd + list(args), cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)


def _have(*parts):
    from pyctrl import cli

    problems = cli.info()["problems"]
    return not any(p in problems for p in parts)


needs_sim = pytest.mark.skipif(not _have("libpyctrl", "libpyctrl_sim"), reason="libpyctrl_sim not built")


def _plant_built():
    try:
        import pyctrl

        pyctrl.describe("neighborhood")
        return True
    except Exception:
        return False


needs_plant = pytest.mark.skipif(not _plant_built(), reason="the neighbourhood plant is not built")


# ------------------------------------------------------------------------------------------- N5

ROOM_CONTROLLER = textwrap.dedent('''
    import os

    class AlwaysOn:
        """Heater on; moves to another folder when made, and imports a helper of the first one
        only at its first exchange: the folder on the module path must not follow the chdir."""

        def __init__(self, elsewhere):
            os.chdir(elsewhere)

        def exchange(self, t, u):
            import issue20_helper
            return [issue20_helper.ON]
''')

NEIGHBOURHOOD_CONTROLLER = textwrap.dedent('''
    from pyctrl.controllers.reference import Reference

    class CwdReference(Reference):
        """The reference rule, from a module that lives only in the working directory."""
''')


def test_n5_simulate_finds_a_controller_module_in_the_working_directory(tmp_path):
    if not _have("libpyctrl", "libpyctrl_sim"):
        pytest.skip("libpyctrl_sim not built")
    here = tmp_path / "work"
    here.mkdir()
    (here / "issue20_room.py").write_text(ROOM_CONTROLLER)
    (here / "issue20_helper.py").write_text("ON = 1.0\n")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    r = entry_point("simulate", "room", "-c", "issue20_room:AlwaysOn", "--settings",
                    f'{{"elsewhere": "{elsewhere}"}}', "--period", "900", "--stop-time", "3600",
                    "-o", str(tmp_path / "r.csv"), cwd=here)
    assert r.returncode == 0, r.stderr
    assert len((tmp_path / "r.csv").read_text().splitlines()) == 1 + 5


@needs_plant
def test_n5_neighborhood_run_finds_a_controller_module_in_the_working_directory(tmp_path):
    (tmp_path / "issue20_nbh.py").write_text(NEIGHBOURHOOD_CONTROLLER)
    r = entry_point("neighborhood", "run", "--strategy", "issue20_nbh:CwdReference", "--period", DAY,
                    "--seed", str(SEED), "--warmup-days", "0", "--output", "out", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "out" / "metrics.json").is_file()


@needs_plant
def test_n5_neighborhood_sweep_workers_find_a_controller_module_in_the_working_directory(tmp_path):
    (tmp_path / "issue20_nbh.py").write_text(NEIGHBOURHOOD_CONTROLLER)
    r = entry_point("neighborhood", "sweep", "--periods", DAY, "--strategies", "issue20_nbh:CwdReference",
                    "--seed", str(SEED), "--warmup-days", "0", "--workers", "1", "--no-progress",
                    "--output", "out", cwd=tmp_path)
    assert r.returncode == 0, r.stdout + r.stderr
    assert "0 failed" in r.stdout, r.stdout


def test_n5_fmu_export_controller_finds_and_carries_a_module_of_the_working_directory(tmp_path):
    pytest.importorskip("fmpy", reason="fmpy is needed to export FMUs")
    if shutil.which(os.environ.get("CC", "cc").split()[0]) is None:
        pytest.skip("no C compiler")
    (tmp_path / "issue20_fmu.py").write_text(textwrap.dedent('''
        class Gain:
            def __init__(self, k=2.0):
                self.k = float(k)

            def exchange(self, t, u):
                return [self.k * u[0]]
    '''))
    r = entry_point("fmu", "export-controller", "issue20_fmu:Gain", "--nu", "1", "--ny", "1",
                    "-o", str(tmp_path / "gain.fmu"), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    import zipfile

    with zipfile.ZipFile(tmp_path / "gain.fmu") as z:
        assert "resources/python/issue20_fmu.py" in z.namelist()


def test_n5_the_working_directory_is_pinned_once_and_given_to_children(tmp_path, monkeypatch):
    from pyctrl import cli

    monkeypatch.chdir(tmp_path)
    monkeypatch.setattr(sys, "path", ["", "/somewhere"])
    monkeypatch.setenv("PYTHONPATH", "/first")
    cli._put_working_directory_on_path()
    cwd = os.path.abspath(str(tmp_path))
    # '' would follow a later os.chdir: it becomes the folder itself; installed entries stay first.
    assert sys.path == [cwd, "/somewhere"]
    assert os.environ["PYTHONPATH"].split(os.pathsep) == ["/first", cwd]
    monkeypatch.setattr(sys, "path", ["/somewhere"])
    cli._put_working_directory_on_path()
    assert sys.path == ["/somewhere", cwd]
    assert os.environ["PYTHONPATH"].split(os.pathsep) == ["/first", cwd]  # not twice


# ------------------------------------------------------------------------------------------- N6

@pytest.mark.parametrize("text, says", [
    ("2012-03-18:2011-03-21", "END 2011-03-21 is not after START 2012-03-18"),
    ("2011-03-18:2012-03-21", "END 2012-03-21 is more than one year after START 2011-03-18"),
    ("2011-03-21:2011-03-18", "END 2011-03-18 is not after START 2011-03-21"),
    ("2011-03-18:2011-03-18", "END 2011-03-18 is not after START 2011-03-18"),
    ("2011-01-01:2013-01-01", "more than one year after START"),
    ("2011-12-30:2012-01-02", "runs past 31 December into 2012"),
    ("2011-03-18:2012-03-18", "runs past 31 December into 2012"),
])
def test_n6_the_years_of_a_period_count(text, says):
    from pyctrl.neighborhood.periods import parse_period

    with pytest.raises(SettingsError) as info:
        parse_period(text)
    assert f"period {text!r}" in str(info.value) and says in str(info.value), str(info.value)


def test_n6_periods_that_worked_still_work():
    from pyctrl.neighborhood.periods import DAY_S, parse_period

    winter = parse_period("winter")
    assert parse_period("2011-03-18:2011-03-21") == parse_period("2011-03-18:2011-03-21")
    assert (parse_period("2019-03-18:2019-03-21").start, parse_period("2019-03-18:2019-03-21").stop) == \
        (winter.start, winter.stop)
    assert parse_period("2011-12-31:2012-01-01").stop == 365 * DAY_S
    assert parse_period("2011-12-30:2012-01-01").days == 2
    # The one year apart that fits the typical year: all of it.
    whole = parse_period("2011-01-01:2012-01-01")
    assert (whole.start, whole.stop) == (0.0, 365 * DAY_S)
    assert parse_period("2020-03-01:2020-03-04").days == 3  # a leap year's dates, 29 February left aside


@pytest.mark.parametrize("action", ["scenario", "run", "sweep"])
def test_n6_a_period_with_wrong_years_is_exit_2_naming_it(tmp_path, capsys, action):
    from pyctrl.cli import main

    bad = "2011-03-18:2012-03-21"
    if action == "sweep":
        args = ["neighborhood", "sweep", "--periods", bad, "--strategies", "reference", "--no-progress"]
    elif action == "run":
        args = ["neighborhood", "run", "--strategy", "reference", "--period", bad]
    else:
        args = ["neighborhood", "scenario", "--period", bad]
    assert main(args + ["--output", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"period {bad!r}" in err and "more than one year" in err, err
    assert not (tmp_path / "out").exists()


# ------------------------------------------------------------------------------------------ N10

@needs_plant
@pytest.mark.parametrize("action", ["run", "sweep"])
def test_n10_no_omc_for_the_modelica_plant_is_exit_2_before_any_work(tmp_path, action):
    from pyctrl import _omc

    env = dict(os.environ, **{_omc.OMC_ENV: str(tmp_path / "no-omc-here")})
    if action == "run":
        args = ["neighborhood", "run", "--strategy", "reference", "--period", DAY]
    else:
        args = ["neighborhood", "sweep", "--periods", DAY, "--strategies", "reference", "--no-progress"]
    r = entry_point(*args, "--seed", str(SEED), "--warmup-days", "0", "--plant", "modelica", "--output", "out",
                    cwd=tmp_path, env=env)
    err = r.stderr.strip()
    assert r.returncode == 2 and len(err.splitlines()) == 1 and "omc not found" in err, (r.returncode, err)
    assert not (tmp_path / "out" / "scenario").exists() and not (tmp_path / "out" / "scenarios").exists()


@needs_plant
def test_n10_a_c_controller_on_the_modelica_plant_is_exit_2_in_run_as_in_the_sweep(tmp_path):
    r = entry_point("neighborhood", "run", "--strategy", "native:dhw_reference", "--period", DAY, "--plant",
                    "modelica", "--output", "out", cwd=tmp_path)
    assert r.returncode == 2 and "Python controllers only" in r.stderr, (r.returncode, r.stderr)
    assert not (tmp_path / "out" / "scenario").exists()


TYPEERROR_CONTROLLERS = textwrap.dedent('''
    class Gain:
        def __init__(self, k=2.0):
            self.k = float(k)

        def exchange(self, t, u):
            return [self.k * u[0]]

    class Broken:
        """A TypeError of its own making, inside the constructor: the controller's failure."""

        def __init__(self, k=2.0):
            self.k = k + "1"

        def exchange(self, t, u):
            return [0.0]
''')


@pytest.mark.parametrize("target, settings, status, says", [
    ("issue20_types:Gain", '{"gain": 3}', 2, "got an unexpected keyword argument 'gain'"),
    ("issue20_types:Broken", "{}", 1, "unsupported operand"),
])
def test_n10_fmu_export_controller_classifies_a_constructor_typeerror_as_simulate_does(
        tmp_path, target, settings, status, says):
    (tmp_path / "issue20_types.py").write_text(TYPEERROR_CONTROLLERS)
    r = entry_point("fmu", "export-controller", target, "--nu", "1", "--ny", "1", "--settings", settings,
                    "-o", str(tmp_path / "x.fmu"), cwd=tmp_path)
    assert r.returncode == status and says in r.stderr, r.stderr
    assert len(r.stderr.strip().splitlines()) == 1 and not (tmp_path / "x.fmu").exists()
    if _have("libpyctrl", "libpyctrl_sim"):  # the same controller, the same status in pyctrl simulate
        s = entry_point("simulate", "room", "-c", target, "--settings", settings, "--period", "900",
                        "--stop-time", "1800", "-o", str(tmp_path / "r.csv"), cwd=tmp_path)
        assert s.returncode == status and says in s.stderr, s.stderr


# ------------------------------------------------------------------------------------------ N12

UCCLE = {"epw": pyctrl_weather.bundled("uccle"), "mos": pyctrl_weather.bundled("uccle-mos")}  # shipped


def _synthetic_year(tmp_path, fmt, seed=0):
    """(file, lines before its first data row) of a synthetic year (tests/weather_edits.py)."""
    return synthetic_year(tmp_path, fmt, seed), (4 if fmt == "mos" else 8)


_set = set_field


@pytest.mark.parametrize("fmt", ["epw", "mos"])
def test_n12_a_one_hour_temperature_spike_is_refused_naming_file_line_and_value(tmp_path, fmt):
    from pyctrl import weather

    path, _ = _synthetic_year(tmp_path, fmt)
    line = _set(path, fmt, 2000, T_COLUMN[fmt], "65.0")
    with pytest.raises(SettingsError) as info:
        weather.read(path, check_timing=False)
    text = str(info.value)
    assert f"{path} line {line}: field {T_COLUMN[fmt]} (dry bulb temperature) = 65 degC is a one-hour spike" in text
    assert "15 K" in text, text
    # The same downwards (a sign lost: -20 between two +10s is no weather either).
    path, _ = _synthetic_year(tmp_path, fmt)
    line = _set(path, fmt, 100, T_COLUMN[fmt], "-40.0")
    with pytest.raises(SettingsError, match=rf"line {line}: .* = -40 degC is a one-hour spike, [0-9.]+ K below"):
        weather.read(path, check_timing=False)


@pytest.mark.parametrize("fmt", ["epw", "mos"])
@pytest.mark.parametrize("column", [GHI_COLUMN, DNI_COLUMN], ids=["ghi", "dni"])
def test_n12_an_irradiance_above_the_extraterrestrial_is_refused(tmp_path, fmt, column):
    from pyctrl import weather

    path, _ = _synthetic_year(tmp_path, fmt)
    line = _set(path, fmt, 4500, column[fmt], "1499")
    with pytest.raises(SettingsError) as info:
        weather.read(path, check_timing=False)
    text = str(info.value)
    assert f"{path} line {line}: field {column[fmt]} (" in text and "= 1499 W/m2 is not below 1408 W/m2" in text, text


@pytest.mark.parametrize("fmt", ["epw", "mos"])
def test_n12_a_front_and_a_spike_within_the_limit_are_weather(tmp_path, fmt):
    from pyctrl import weather

    path, _ = _synthetic_year(tmp_path, fmt)
    # A front: 20 K down in an hour, and it stays (four rows).
    for row in range(3000, 3004):
        _set(path, fmt, row, T_COLUMN[fmt], "-15.0")
    _set(path, fmt, 5000, GHI_COLUMN[fmt], "1400")  # high, but below the bound
    weather.read(path, check_timing=False)


def test_n12_the_real_files_and_the_synthetic_years_pass(tmp_path):
    from pyctrl import weather
    from pyctrl.neighborhood import _weather

    for path in UCCLE.values():
        weather.read(path, check_timing=False)
    for seed in range(3):
        for fmt in ("epw", "mos"):
            weather.read(_synthetic_year(tmp_path, fmt, seed)[0], check_timing=False)
    _weather.synthetic()


@pytest.mark.parametrize("action", ["scenario", "sweep"])
def test_n12_a_spiky_weather_file_is_exit_2_before_any_work(tmp_path, capsys, action):
    from pyctrl.cli import main

    path, _ = _synthetic_year(tmp_path, "epw")
    line = _set(path, "epw", 2000, 7, "65.0")
    if action == "sweep":
        args = ["neighborhood", "sweep", "--periods", DAY, "--strategies", "reference", "--no-progress"]
    else:
        args = ["neighborhood", "scenario", "--period", DAY]
    assert main(args + ["--weather", str(path), "--output", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and f"{path} line {line}" in err and "65 degC" in err, err
    assert not (tmp_path / "out").exists()
