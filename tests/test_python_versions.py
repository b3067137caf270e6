# SPDX-License-Identifier: BSD-3-Clause
"""The supported Python versions are said once, in pyproject.toml, and every other place agrees.

requires-python is the floor and the "Programming Language :: Python :: 3.Y" classifiers are the
versions tools/test_pythons.sh builds and tests. CMake reads the floor from pyproject.toml (and
refuses an older interpreter); the README states the range.
"""
import re
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

try:
    import tomllib
except ImportError:  # before Python 3.11 (the test extra tomli)
    import tomli as tomllib

REPO = Path(__file__).resolve().parents[1]


def _project():
    return tomllib.loads((REPO / "pyproject.toml").read_text())["project"]


def _floor():
    m = re.fullmatch(r">=(3)\.(\d+)", _project()["requires-python"])
    assert m, f"requires-python must read '>=3.Y', got {_project()['requires-python']!r}"
    return (3, int(m.group(2)))


def _classified():
    found = []
    for c in _project()["classifiers"]:
        m = re.fullmatch(r"Programming Language :: Python :: 3\.(\d+)", c)
        if m:
            found.append((3, int(m.group(1))))
    return found


def _text(v):
    return "%d.%d" % v


def test_the_classifiers_start_at_the_floor_and_leave_no_gap():
    versions = _classified()
    assert versions, "pyproject.toml lists no 'Programming Language :: Python :: 3.Y' classifier"
    assert versions[0] == _floor()
    assert versions == [(3, m) for m in range(versions[0][1], versions[-1][1] + 1)], versions


def test_this_interpreter_is_supported():
    assert _floor() <= sys.version_info[:2] <= _classified()[-1], sys.version


def test_the_readme_states_the_same_range():
    text = (REPO / "README.md").read_text()
    said = re.findall(r"supports CPython (3\.\d+) to (3\.\d+)", text)
    assert said == [(_text(_floor()), _text(_classified()[-1]))], said


def test_test_pythons_sh_tests_the_classified_versions():
    proc = subprocess.run(["bash", str(REPO / "tools" / "test_pythons.sh"), "--list"], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert [line.split()[0] for line in proc.stdout.splitlines()] == [_text(v) for v in _classified()]


def test_cmake_has_no_version_of_its_own():
    text = (REPO / "CMakeLists.txt").read_text()
    calls = re.findall(r"find_package\(\s*Python\b[^)]*\)", text)
    assert calls == ["find_package(Python ${PYCTRL_PYTHON_MIN} REQUIRED COMPONENTS Interpreter Development.Embed)"]


def _configure(tmp_path, python):
    return subprocess.run(["cmake", "-S", str(REPO), "-B", str(tmp_path / "build"), f"-DPython_EXECUTABLE={python}",
                           "-DPYCTRL_TESTS=OFF"], capture_output=True, text=True, timeout=300)


@pytest.mark.skipif(shutil.which("cmake") is None, reason="no cmake")
def test_cmake_reads_the_floor_from_pyproject(tmp_path):
    proc = _configure(tmp_path, sys.executable)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert f"pyctrl: Python >= {_text(_floor())} (requires-python in pyproject.toml)" in proc.stdout


def _older_python():
    """An interpreter one minor version below the floor, if this machine has one (pyenv or PATH)."""
    below = _text((3, _floor()[1] - 1))
    for cand in sorted((Path.home() / ".pyenv" / "versions").glob(f"{below}.*/bin/python{below}"), reverse=True):
        return str(cand)
    return shutil.which(f"python{below}")


@pytest.mark.skipif(shutil.which("cmake") is None, reason="no cmake")
def test_cmake_refuses_a_python_below_the_floor(tmp_path):
    old = _older_python()
    if old is None:
        pytest.skip(f"no Python {_text((3, _floor()[1] - 1))} on this machine to try")
    proc = _configure(tmp_path, old)
    assert proc.returncode != 0
    assert f'required is at least "{_text(_floor())}"' in " ".join(proc.stderr.split()), proc.stderr
