# SPDX-License-Identifier: BSD-3-Clause
"""Shared pytest setup: make the fixture controllers (tests/fixtures) importable everywhere.

They must be found by this process, by subprocesses (``pyctrl`` CLI runs)
and by an interpreter that libpyctrl embeds, so tests/fixtures goes both on
sys.path and on os.environ["PYTHONPATH"].
"""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import pytest

FIXTURES = str(Path(__file__).resolve().parent / "fixtures")
REPO = Path(__file__).resolve().parents[1]

if FIXTURES not in sys.path:
    sys.path.insert(0, FIXTURES)
_parts = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
if FIXTURES not in _parts:
    os.environ["PYTHONPATH"] = os.pathsep.join([FIXTURES] + _parts)


@pytest.fixture
def fixtures_dir():
    return Path(FIXTURES)


# The modules that take more than about 20 s each (CI's JUnit times, 2 cores): tools/test.sh runs them
# on the main Python; tools/test_pythons.sh leaves them out (-m "not slow") on every other version,
# so that each version's quick stage stays at a few minutes.
SLOW_MODULES = frozenset({
    "test_bench_coupling", "test_building_models", "test_comfort_axes", "test_identification",
    "test_identification_excite", "test_inputs_issue20", "test_long_runs", "test_neighborhood_run", "test_scenario", "test_sim_cli",
    "test_sizing", "test_stats", "test_sweep", "test_sweep_issue20", "test_sweep_reliability",
})


def pytest_configure(config):
    # tools/test.sh runs these in its own "OpenModelica stage" (-m openmodelica).
    config.addinivalue_line("markers", "openmodelica: needs OpenModelica's omc (tests/test_omc.py and the like)")
    config.addinivalue_line("markers", "slow: a module of SLOW_MODULES in tests/conftest.py (left out by "
                                       "tools/test_pythons.sh)")


# Tests that are quick in the whole suite only, where an earlier slow module has filled a cache
# they use (PV sizing; the identification week, for all of test_identification_excite, above):
# without it they took 165-330 s each.
SLOW_TESTS = frozenset({
    "test_windows.py::test_a_sweep_on_peak_spring_runs",
})


def pytest_collection_modifyitems(config, items):
    for item in items:
        path = Path(str(item.fspath))
        if path.stem in SLOW_MODULES or f"{path.name}::{item.name}" in SLOW_TESTS:
            item.add_marker(pytest.mark.slow)


@pytest.fixture(scope="session")
def omc_msl():
    """omc that can load the Modelica Standard Library 4.1.0 (the examples that read tables need it).

    Skips with the reason when there is none, or fails where the run demands OpenModelica
    (PYCTRL_REQUIRE_OPENMODELICA=1)."""
    from pyctrl import _omc

    path = _omc.find_omc()
    msg = _omc.not_found_message() if path is None else None
    if path is not None and not _omc.has_library(path, "Modelica", "4.1.0"):
        msg = (f"{path} cannot load the Modelica Standard Library 4.1.0 (set OPENMODELICALIBRARY "
               f"to the folder holding 'Modelica 4.1.0')")
    if msg is not None:
        if _omc.required():
            pytest.fail(f"{msg} ({_omc.REQUIRE_ENV}=1)")
        pytest.skip(msg)
    return path


def pyctrl_child_env(**extra):
    """Environment for a child ``python -m pyctrl...``: the pyctrl this session imports.

    Prepending the source tree's python/ instead would make the child import a
    pyctrl without its built libraries (``_lib``) whenever the tests run against
    an installed package, as in CI.
    """
    from pyctrl.bench.methods import child_env
    env = child_env()
    env.update(extra)
    return env


FMUSIM_ENV = "PYCTRL_FMUSIM"
REQUIRE_FMUSIM_ENV = "PYCTRL_REQUIRE_FMUSIM"
FMUSIM_INSTALLER = REPO.parent / "shared" / "tools" / "fmusim" / "install.sh"


def _find_fmusim():
    """(path, None) or (None, why not): $PYCTRL_FMUSIM, fmusim on PATH, or the shared installer.

    The installer (../shared/tools/fmusim/install.sh, beside the clone) unpacks fmusim 0.0.39 into
    build/fmusim; it may apt-get the few Debian libraries fmusim needs."""
    given = os.environ.get(FMUSIM_ENV)
    if given:
        if os.path.isfile(given) and os.access(given, os.X_OK):
            return given, None
        return None, f"{FMUSIM_ENV}={given} is not an executable file"
    on_path = shutil.which("fmusim")
    if on_path:
        return on_path, None
    if not FMUSIM_INSTALLER.is_file():
        return None, (f"no fmusim: set {FMUSIM_ENV} to it, put it on PATH, or have the installer at "
                      f"{FMUSIM_INSTALLER}")
    try:
        proc = subprocess.run(["bash", str(FMUSIM_INSTALLER), str(REPO / "build" / "fmusim")],
                              capture_output=True, text=True, timeout=900)
    except subprocess.TimeoutExpired:
        return None, f"{FMUSIM_INSTALLER} did not finish in 900 s"
    lines = proc.stdout.strip().splitlines()
    if proc.returncode != 0 or not lines:
        tail = " | ".join(proc.stderr.strip().splitlines()[-3:])
        return None, f"{FMUSIM_INSTALLER} failed (exit {proc.returncode}): {tail}"
    exe = Path(lines[-1]) / "bin" / "fmusim"
    if not os.access(exe, os.X_OK):
        return None, f"{FMUSIM_INSTALLER} printed the prefix {lines[-1]}, which has no bin/fmusim"
    return str(exe), None


@pytest.fixture(scope="session")
def fmusim():
    """The path of fmusim, the FMI reference importer (tests/test_fmusim.py).

    Skips with the reason when there is none, or fails where the run demands it
    (PYCTRL_REQUIRE_FMUSIM=1, as CI sets)."""
    path, why = _find_fmusim()
    if path is None:
        if os.environ.get(REQUIRE_FMUSIM_ENV) == "1":
            pytest.fail(f"{why} ({REQUIRE_FMUSIM_ENV}=1)")
        pytest.skip(why)
    return path


@pytest.fixture
def record_result(request, record_testsuite_property):
    """``record_result(name, value)``: a figure of this test into the JUnit report (tools/test.sh's
    build/test-reports/*.xml), as ``<property name="<test id>::<name>" value="...">`` of its suite.

    ``record_property`` writes per-test properties, which the default ``junit_family=xunit2`` does
    not allow: pytest drops them with a warning.  Suite properties are valid xunit2."""
    def record(name, value):
        record_testsuite_property(f"{request.node.nodeid}::{name}", value)
    return record
