# SPDX-License-Identifier: BSD-3-Clause
"""The pyctrl command line: help, info, simulate, the pyctrl-sim launcher, and the path lookup behind them."""
import json
import re
import os
import subprocess
import sys
from pathlib import Path

import pytest

from pyctrl import _paths, cli

PYCTRL = [sys.executable, "-m", "pyctrl.cli"]
INFO_KEYS = {"version", "package", "libpyctrl", "libpyctrl_sim", "pyctrl_sim", "include_dir",
             "modelica_package", "python_executable", "python_prefix", "python_version",
             "pyctrl_python_override", "problems"}


def pyctrl(*args, env=None, cwd=None):
    return subprocess.run(PYCTRL + list(args), capture_output=True, text=True, env=env, cwd=cwd, timeout=300)


def _missing_parts():
    return cli.info()["problems"]


def _needs(*parts):
    missing = [p for p in (parts or _missing_parts()) if p in _missing_parts()]
    return pytest.mark.skipif(
        bool(missing), reason=f"not built/installed: {', '.join(missing)} "
                              "(pip install . or set PYCTRL_LIB_DIR etc.; see pyctrl info)")


needs_build = _needs()
needs_sim = _needs("libpyctrl", "libpyctrl_sim")
needs_sim_exe = _needs("libpyctrl", "pyctrl_sim")


def test_help_lists_every_command():
    r = pyctrl("--help")
    assert r.returncode == 0, r.stderr
    assert "usage: pyctrl" in r.stdout
    for spec in cli.COMMANDS:
        # argparse puts a long command name on a line of its own
        assert re.search(rf"\n    {re.escape(cli._load_command(spec).name)}\s", r.stdout)


def test_commands_registry_is_well_formed():
    commands = [cli._load_command(spec) for spec in cli.COMMANDS]
    assert all(isinstance(c, cli.Command) for c in commands)
    names = [c.name for c in commands]
    assert len(set(names)) == len(names)
    assert {"info", "simulate"} <= set(names)


def test_no_command_prints_help_and_fails():
    r = pyctrl()
    assert r.returncode == 2
    assert "info" in r.stderr and "simulate" in r.stderr


def test_version():
    r = pyctrl("--version")
    assert r.returncode == 0 and r.stdout.strip() == "pyctrl 0.1.0"


def test_console_scripts_when_installed():
    bindir = Path(sys.executable).parent
    exe = bindir / "pyctrl"
    if not exe.exists():
        pytest.skip(f"console script {exe} not installed (running from PYTHONPATH)")
    r = subprocess.run([str(exe), "--help"], capture_output=True, text=True, timeout=60)
    assert r.returncode == 0 and "simulate" in r.stdout
    assert (bindir / "pyctrl-sim").exists()


def test_info_reports_the_interpreter_and_override():
    env = dict(os.environ, PYCTRL_PYTHON="/opt/some/python3")
    r = pyctrl("info", env=env)
    facts = json.loads(r.stdout)
    assert INFO_KEYS <= set(facts)
    assert facts["version"] == "0.1.0"
    assert facts["python_executable"] == sys.executable
    assert facts["python_prefix"] == sys.prefix
    assert facts["pyctrl_python_override"] == "/opt/some/python3"
    # Exit status tells whether every part was found; stderr says what is missing.
    assert r.returncode == (1 if facts["problems"] else 0)
    for key, message in facts["problems"].items():
        assert facts[key] is None and message in r.stderr


def test_info_override_absent_is_null():
    env = {k: v for k, v in os.environ.items() if k != "PYCTRL_PYTHON"}
    assert json.loads(pyctrl("info", env=env).stdout)["pyctrl_python_override"] is None


@needs_build
def test_info_paths_exist():
    r = pyctrl("info")
    assert r.returncode == 0, r.stderr
    facts = json.loads(r.stdout)
    assert facts["problems"] == {}
    assert Path(facts["libpyctrl"]).is_file() and Path(facts["libpyctrl"]).name == "libpyctrl.so"
    assert Path(facts["libpyctrl_sim"]).is_file()
    assert os.access(facts["pyctrl_sim"], os.X_OK)
    assert (Path(facts["include_dir"]) / "pyctrl.h").is_file()
    assert Path(facts["modelica_package"]).name == "package.mo"
    assert "package PyCtrl" in Path(facts["modelica_package"]).read_text()


# ------------------------------------------------------------------ _paths

def test_lib_dir_override_missing_file_names_what_and_how(monkeypatch, tmp_path):
    monkeypatch.setenv("PYCTRL_LIB_DIR", str(tmp_path))
    assert _paths.lib_dir() == tmp_path.resolve()
    for locate, filename in [(_paths.libpyctrl_path, "libpyctrl.so"),
                             (_paths.libpyctrl_sim_path, "libpyctrl_sim.so"),
                             (_paths.sim_executable, "pyctrl-sim")]:
        with pytest.raises(FileNotFoundError) as info:
            locate()
        text = str(info.value)
        assert filename in text and str(tmp_path.resolve()) in text and "PYCTRL_LIB_DIR" in text


def test_lib_dir_override_searches_each_folder_in_order(monkeypatch, tmp_path):
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    (b / "libpyctrl.so").write_bytes(b"")
    (b / "libpyctrl_sim.so").write_bytes(b"")
    (a / "libpyctrl_sim.so").write_bytes(b"")
    monkeypatch.setenv("PYCTRL_LIB_DIR", os.pathsep.join([str(a), str(b)]))
    assert _paths.libpyctrl_path() == (b / "libpyctrl.so").resolve()
    assert _paths.libpyctrl_sim_path() == (a / "libpyctrl_sim.so").resolve()


def test_default_lib_dir_is_inside_the_package(monkeypatch):
    monkeypatch.delenv("PYCTRL_LIB_DIR", raising=False)
    assert _paths.lib_dir() == _paths.PACKAGE_DIR / "_lib"


def test_include_and_modelica_overrides(monkeypatch, tmp_path):
    monkeypatch.setenv("PYCTRL_INCLUDE_DIR", str(tmp_path))
    monkeypatch.setenv("PYCTRL_MODELICA_DIR", str(tmp_path))
    with pytest.raises(FileNotFoundError, match="pyctrl.h.*PYCTRL_INCLUDE_DIR"):
        _paths.include_dir()
    with pytest.raises(FileNotFoundError, match="package.mo.*PYCTRL_MODELICA_DIR"):
        _paths.modelica_package()
    (tmp_path / "pyctrl.h").write_text("/* */\n")
    (tmp_path / "package.mo").write_text("package PyCtrl end PyCtrl;\n")
    assert _paths.include_dir() == tmp_path.resolve()
    assert _paths.modelica_package() == (tmp_path / "package.mo").resolve()
    monkeypatch.setenv("PYCTRL_MODELICA_DIR", str(tmp_path / "package.mo"))
    assert _paths.modelica_package() == (tmp_path / "package.mo").resolve()


# ---------------------------------------------------------- pyctrl simulate

def test_simulate_requires_its_options():
    r = pyctrl("simulate", "room")
    assert r.returncode == 2
    assert "--controller" in r.stderr and "--period" in r.stderr and "--output" in r.stderr


def test_simulate_rejects_bad_settings_json_before_running(tmp_path):
    r = pyctrl("simulate", "room", "--controller", "hysteresis", "--settings", "{low: 1}",
               "--period", "900", "--stop-time", "3600", "--output", str(tmp_path / "x.csv"))
    assert r.returncode == 2 and "--settings" in r.stderr and "not valid JSON" in r.stderr
    r = pyctrl("simulate", "room", "--controller", "hysteresis", "--param", "Q_h",
               "--period", "900", "--stop-time", "3600", "--output", str(tmp_path / "x.csv"))
    assert r.returncode == 2 and "expected NAME=VALUE" in r.stderr
    assert list(tmp_path.iterdir()) == []


def _read_csv(path):
    lines = Path(path).read_text().splitlines()
    return lines[0].split(","), [[float(v) for v in line.split(",")] for line in lines[1:]]


@needs_sim
def test_simulate_writes_csv_with_a_python_controller(tmp_path):
    out = tmp_path / "week.csv"
    r = pyctrl("simulate", "room", "--controller", "pyctrl.controllers:Hysteresis",
               "--settings", '{"low": 20, "high": 21}', "--period", "900", "--stop-time", "86400",
               "--param", "Q_h=3500", "--output", str(out), cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    names, rows = _read_csv(out)
    assert names[0] == "time" and "T_a" in names and "y" in names
    times = [row[0] for row in rows]
    assert times == [900.0 * k for k in range(97)]
    q = [row[names.index("Q")] for row in rows]
    assert set(q) <= {0.0, 3500.0} and 3500.0 in q


@needs_sim
def test_simulate_to_stdout_and_controller_error_exit_status(tmp_path):
    r = pyctrl("simulate", "room", "-c", "native:hysteresis", "--period", "900", "--stop-time", "1800",
               "-o", "-", cwd=tmp_path)
    assert r.returncode == 0, r.stderr
    lines = r.stdout.splitlines()
    assert lines[0].startswith("time,") and len(lines) == 1 + 3
    r = pyctrl("simulate", "room", "-c", "pyctrl_fixtures.basic:Raising", "--settings", '{"at": 900}',
               "--period", "900", "--stop-time", "3600", "-o", str(tmp_path / "x.csv"), cwd=tmp_path)
    assert r.returncode == 1
    assert r.stderr.startswith("pyctrl simulate: ") and "RaisingError" in r.stderr


# ------------------------------------------------------------- pyctrl-sim

def test_sim_main_without_the_program_says_where_it_looked(monkeypatch, tmp_path, capsys):
    monkeypatch.setenv("PYCTRL_LIB_DIR", str(tmp_path))
    assert cli.sim_main(["--help"]) == 127
    err = capsys.readouterr().err
    assert "pyctrl-sim" in err and str(tmp_path.resolve()) in err


@needs_sim_exe
def test_sim_main_execs_the_c_program(tmp_path):
    out = tmp_path / "native.csv"
    code = "import sys; from pyctrl.cli import sim_main; sys.exit(sim_main())"
    r = subprocess.run([sys.executable, "-c", code, "room", "--controller", "native:hysteresis",
                        "--period", "900", "--stop-time", "3600", "--output", str(out)],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode == 0, r.stderr
    names, rows = _read_csv(out)
    assert names[0] == "time" and [row[0] for row in rows] == [0.0, 900.0, 1800.0, 2700.0, 3600.0]
