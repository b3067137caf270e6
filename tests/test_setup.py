# SPDX-License-Identifier: BSD-3-Clause
"""tools/setup.sh: its dry run tells the decisions and changes nothing; a bad base Python is named.

The real thing, from a bare Debian 12 with nothing but apt, was tried in a debootstrap chroot
(see the commit of tools/setup.sh); these tests keep its decision logic honest on any machine
without installing anything.
"""
import os
import re
import shutil
import subprocess
from pathlib import Path

import pytest

REPO = Path(__file__).resolve().parents[1]
SETUP = REPO / "tools" / "setup.sh"


def _run(tmp_path, **env):
    full = dict(os.environ, PYCTRL_SETUP_DRY_RUN="1", PYCTRL_VENV=str(tmp_path / "venv"), **env)
    proc = subprocess.run(["bash", str(SETUP)], capture_output=True, text=True, env=full, timeout=120)
    return proc, re.sub(r"\x1b\[[0-9;]*m", "", proc.stderr)


def test_setup_is_valid_bash():
    subprocess.run(["bash", "-n", str(SETUP)], check=True)
    if shutil.which("shellcheck"):
        proc = subprocess.run(["shellcheck", str(SETUP)], capture_output=True, text=True)
        assert proc.returncode == 0, proc.stdout


def test_dry_run_tells_each_check_and_changes_nothing(tmp_path):
    proc, err = _run(tmp_path)
    assert proc.returncode == 0, err
    for what in ("cmake", "C compiler and make", "SUNDIALS headers", "ensurepip", "Python.h"):
        assert what in err, (what, err)
    # The venv it would make is not made, and nothing is built.
    assert "would create the virtual environment" in err and not (tmp_path / "venv").exists()
    assert "would pip install" in err


def test_dry_run_without_python_installs_it_first_and_probes_it_after(tmp_path):
    # A versioned name that no machine has: the same path as a bare Debian without python3.
    proc, err = _run(tmp_path, PYCTRL_BASE_PYTHON="python3.99")
    assert proc.returncode == 0, err
    lines = err.splitlines()
    first = next(i for i, line in enumerate(lines) if "would apt-get install python3.99" in line)
    probe = next(i for i, line in enumerate(lines) if "after installing python3.99" in line)
    assert first < probe, err
    assert "ensurepip and Python.h are probed with it" in lines[probe]


@pytest.mark.parametrize("python", ["/nonexistent/python3", "pypy-nosuch"])
def test_a_missing_base_python_that_apt_cannot_give_is_named(tmp_path, python):
    proc, err = _run(tmp_path, PYCTRL_BASE_PYTHON=python)
    assert proc.returncode == 1
    assert f"PYCTRL_BASE_PYTHON={python} not found" in err and len(err.strip().splitlines()) == 1, err
