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
import sys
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


STAGES = REPO / "tools" / "stages.sh"


def test_every_stage_runs_after_a_failure_and_one_table_ends_the_run(tmp_path):
    """tools/stages.sh, as tools/test.sh uses it: a failing stage does not stop the ones after it
    (was: the first failure ended test.sh silently), the table names each with its result, and the
    status is 1."""
    script = tmp_path / "stages.sh"
    script.write_text(f"""set -euo pipefail
source {STAGES}
failing() {{ return 3; }}
stage "first" true
stage "second fails" failing
stage "third" touch "{tmp_path}/third-ran"
not_run "fourth" "PYCTRL_QUICK=1"
stages_finish
echo AFTER
""")
    proc = subprocess.run(["bash", str(script)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 1, proc.stderr
    assert (tmp_path / "third-ran").exists(), "the stage after the failed one did not run"
    rows = {line.split("  ")[0]: line for line in proc.stdout.splitlines() if line.strip()}
    assert rows["first"].split()[1:] == ["passed", "0:00"], proc.stdout
    assert "FAILED (exit 3)" in rows["second fails"]
    assert rows["third"].split()[1] == "passed" and "not run: PYCTRL_QUICK=1" in rows["fourth"]
    assert "AFTER" not in proc.stdout and "1 of 4 stage(s) FAILED" in proc.stderr


def test_stages_that_all_pass_exit_0(tmp_path):
    script = tmp_path / "stages.sh"
    script.write_text(f"set -euo pipefail\nsource {STAGES}\nstage one true\nstages_finish\necho AFTER\n")
    proc = subprocess.run(["bash", str(script)], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and "AFTER" in proc.stdout, proc.stderr


@pytest.mark.parametrize("script", ["test.sh", "quickstart.sh", "stages.sh"])
def test_tools_are_valid_bash(script):
    subprocess.run(["bash", "-n", str(REPO / "tools" / script)], check=True)


def test_record_result_reaches_the_junit_report_without_a_warning(tmp_path):
    """tests/conftest.py's record_result under the default junit_family (xunit2): was
    record_property, dropped from build/test-reports/openmodelica.xml with a warning."""
    import xml.etree.ElementTree as ET

    (tmp_path / "test_figure.py").write_text("def test_one(record_result):\n    record_result('max_dT_K', 0.25)\n")
    report = tmp_path / "r.xml"
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(REPO / "tests"), os.environ.get("PYTHONPATH", "")]))
    proc = subprocess.run([sys.executable, "-m", "pytest", "-q", "-p", "no:cacheprovider", "-p", "conftest",
                           "-W", "error::pytest.PytestWarning", "-o", "junit_family=xunit2",
                           f"--junitxml={report}", str(tmp_path / "test_figure.py")],
                          cwd=tmp_path, capture_output=True, text=True, env=env, timeout=120)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    assert "warning" not in proc.stdout.lower(), proc.stdout
    props = {p.get("name"): p.get("value") for p in ET.parse(report).getroot().iter("property")}
    assert props == {"test_figure.py::test_one::max_dT_K": "0.25"}, props
