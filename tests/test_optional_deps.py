# SPDX-License-Identifier: BSD-3-Clause
"""Commands that need an extra (fmpy, distributed) say which one to install, in one line, before any work.

Each child runs ``pyctrl.cli.main`` with the package blocked (``sys.modules[name] = None``, which
makes every import of it fail as if it were not installed), so the installed fmpy of the test
environment does not hide the message.
"""
import subprocess
import sys

import pytest

from conftest import pyctrl_child_env

BLOCKED_MAIN = ("import sys\n"
                "for name in sys.argv[1].split(','):\n"
                "    sys.modules[name] = None\n"
                "from pyctrl.cli import main\n"
                "sys.exit(main(sys.argv[2:]))\n")


def pyctrl_without(packages, *args, cwd=None, timeout=120):
    return subprocess.run([sys.executable, "-c", BLOCKED_MAIN, packages, *map(str, args)], capture_output=True,
                          text=True, env=pyctrl_child_env(), cwd=cwd, timeout=timeout)


def one_line_naming(p, package, extra):
    err = p.stderr.strip()
    assert "Traceback" not in p.stderr, p.stderr
    assert len(err.splitlines()) == 1, err
    assert f"needs the Python package {package}" in err and f"pip install 'pyctrl[{extra}]'" in err, err
    return err


def test_bench_coupling_fmu_method_without_fmpy_names_the_extra_before_any_work(tmp_path):
    out = tmp_path / "bc"
    p = pyctrl_without("fmpy", "bench", "coupling", "--methods", "native,fmu", "--days", "1", "--steps", "3600",
                       "--output", out)
    assert p.returncode == 2
    err = one_line_naming(p, "fmpy", "fmu")
    assert "method fmu" in err and "leave fmu out of --methods" in err
    assert not out.exists()  # nothing was started


def test_bench_coupling_without_the_fmu_method_does_not_need_fmpy(tmp_path):
    p = pyctrl_without("fmpy", "bench", "coupling", "--methods", "native", "--models", "room", "--days", "1",
                       "--steps", "3600", "--output", tmp_path / "bc", "--quiet")
    assert p.returncode == 0, p.stderr
    assert "room" in p.stdout and (tmp_path / "bc" / "coupling.csv").is_file()


def test_bench_micro_without_fmpy_names_the_extra(tmp_path):
    p = pyctrl_without("fmpy", "bench", "micro", "--output", tmp_path / "m.json")
    assert p.returncode == 2
    one_line_naming(p, "fmpy", "fmu")
    assert not (tmp_path / "m.json").exists()


@pytest.mark.parametrize("command", [["fmu", "export", "room"],
                                     ["fmu", "export-controller", "hysteresis", "--nu", "1", "--ny", "1"]])
def test_fmu_export_without_fmpy_names_the_extra(tmp_path, command):
    p = pyctrl_without("fmpy", *command, "--output", tmp_path / "x.fmu")
    assert p.returncode == 1
    err = one_line_naming(p, "fmpy", "fmu")
    assert "PYCTRL_FMI_INCLUDE_DIR" in err
    assert not (tmp_path / "x.fmu").exists()


def test_sweep_dask_without_distributed_names_the_extra_before_any_scenario(tmp_path):
    out = tmp_path / "sw"
    p = pyctrl_without("distributed", "neighborhood", "sweep", "--strategies", "reference", "--periods", "winter",
                       "--dask", "127.0.0.1:1", "--output", out)
    assert p.returncode == 2
    one_line_naming(p, "distributed", "dask")
    assert not (out / "scenarios").exists()


def test_a_late_import_of_an_extra_is_one_line_too(monkeypatch, capsys):
    """The entry point's backstop, for a command that does not check for its extra itself."""
    import argparse

    from pyctrl import cli

    def needs_fmpy(args):
        raise ModuleNotFoundError("No module named 'fmpy'", name="fmpy")

    def parser():
        p = argparse.ArgumentParser()
        p.set_defaults(_run=needs_fmpy)
        return p

    monkeypatch.setattr(cli, "build_parser", parser)
    assert cli.main([]) == 1
    err = capsys.readouterr().err
    assert "needs the Python package fmpy" in err and "pip install 'pyctrl[fmu]'" in err

    def needs_a_bug(args):
        raise ModuleNotFoundError("No module named 'nosuch_internal'", name="nosuch_internal")

    p = argparse.ArgumentParser()
    p.set_defaults(_run=needs_a_bug)
    monkeypatch.setattr(cli, "build_parser", lambda: p)
    with pytest.raises(ModuleNotFoundError):  # not an extra: a bug, shown as one
        cli.main([])


def test_the_extras_named_in_messages_are_the_ones_pyproject_declares():
    """pyproject.toml is where the extras are defined; the messages must name what it installs."""
    from pathlib import Path

    try:
        import tomllib
    except ImportError:  # before Python 3.11: the same parser, as the test extra tomli
        import tomli as tomllib

    from pyctrl import _optional

    pyproject = Path(__file__).resolve().parents[1] / "pyproject.toml"
    extras = tomllib.loads(pyproject.read_text())["project"]["optional-dependencies"]
    for package, extra in _optional.EXTRAS.items():
        assert any(req.split(">")[0].split("=")[0].strip() == package for req in extras[extra]), (package, extra)
