# SPDX-License-Identifier: BSD-3-Clause
"""Shared pytest setup: make the fixture controllers (tests/fixtures) importable everywhere.

They must be found by this process, by subprocesses (``pyctrl`` CLI runs)
and by an interpreter that libpyctrl embeds, so tests/fixtures goes both on
sys.path and on os.environ["PYTHONPATH"].
"""
import os
import sys
from pathlib import Path

import pytest

FIXTURES = str(Path(__file__).resolve().parent / "fixtures")

if FIXTURES not in sys.path:
    sys.path.insert(0, FIXTURES)
_parts = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
if FIXTURES not in _parts:
    os.environ["PYTHONPATH"] = os.pathsep.join([FIXTURES] + _parts)


@pytest.fixture
def fixtures_dir():
    return Path(FIXTURES)


def pytest_configure(config):
    # tools/test.sh runs these in its own "OpenModelica stage" (-m openmodelica).
    config.addinivalue_line("markers", "openmodelica: needs OpenModelica's omc (tests/test_omc.py and the like)")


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


@pytest.fixture
def record_result(request, record_testsuite_property):
    """``record_result(name, value)``: a figure of this test into the JUnit report (tools/test.sh's
    build/test-reports/*.xml), as ``<property name="<test id>::<name>" value="...">`` of its suite.

    ``record_property`` writes per-test properties, which the default ``junit_family=xunit2`` does
    not allow: pytest drops them with a warning.  Suite properties are valid xunit2."""
    def record(name, value):
        record_testsuite_property(f"{request.node.nodeid}::{name}", value)
    return record
