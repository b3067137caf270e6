# SPDX-License-Identifier: BSD-3-Clause
"""libpyctrl seen from Python: loaded with ctypes it uses the host's
interpreter; embedded in a C host it uses the environment pyctrl is
installed in, and finds a controller module in the working directory."""
import ctypes
import os
import subprocess
import sys
import threading

import pytest

from pyctrl import _paths
from pyctrl_fixtures.abi import load_libpyctrl

try:
    LIB = _paths.libpyctrl_path()
except FileNotFoundError as e:  # pragma: no cover - only without a build
    pytest.skip(f"libpyctrl not built: {e}", allow_module_level=True)


@pytest.fixture(scope="module")
def lib():
    return load_libpyctrl(LIB)


def test_ctypes_host_interpreter_is_used(lib):
    import pyctrl_fixtures.core as core
    c = lib.pyctrl_new(b"pyctrl_fixtures.core:read_marker", b"", 0, 1)
    assert c, lib.pyctrl_last_error().decode()
    y = (ctypes.c_double * 1)()
    core.MARKER = 42.0
    assert lib.pyctrl_exchange(c, 0.0, None, 0, y, 1) == 0, lib.pyctrl_last_error().decode()
    assert y[0] == 42.0  # the controller sees this interpreter's module state
    lib.pyctrl_free(c)
    assert lib.pyctrl_debug_interpreter_starts() == 0


def test_ctypes_errors_reach_python_intact(lib):
    c = lib.pyctrl_new(b"pyctrl_fixtures.core:RaisesInExchange", b'{"fail_at": 10}', 1, 1)
    assert c
    u = (ctypes.c_double * 1)(0.0)
    y = (ctypes.c_double * 1)()
    assert lib.pyctrl_exchange(c, 20.0, u, 1, y, 1) != 0
    msg = lib.pyctrl_last_error().decode()
    assert "t=20 s" in msg and "controller failed on purpose at 20.0" in msg and "core.py" in msg
    lib.pyctrl_free(c)


def test_ctypes_threads(lib):
    """ctypes releases the GIL; libpyctrl takes it itself in each thread."""
    handles = [lib.pyctrl_new(b"pyctrl_fixtures.core:Counter", b"", 2, 3) for _ in range(8)]
    assert all(handles)
    bad = []

    def work(c):
        u = (ctypes.c_double * 2)(1.0, 2.0)
        y = (ctypes.c_double * 3)()
        for i in range(1, 501):
            if lib.pyctrl_exchange(c, float(i), u, 2, y, 3) != 0 or y[0] != i:
                bad.append((c, i))
                return

    threads = [threading.Thread(target=work, args=(c,)) for c in handles]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    for c in handles:
        lib.pyctrl_free(c)
    assert not bad


CWD_CONTROLLER = '''
import sys
class WhichPython:
    def __init__(self, prefix):
        self.prefix = prefix
    def exchange(self, t, u):
        import numpy  # from the environment pyctrl is installed in
        return [1.0 if sys.prefix == self.prefix else 0.0]
'''


def test_embedded_uses_install_environment_and_cwd(tmp_path):
    """pyctrl-sim (a C host) with no PYTHONPATH or PYTHONHOME set: the embedded
    interpreter is the one pyctrl is installed in, and a controller module in
    the working directory is found."""
    try:
        sim = _paths.sim_executable()
    except FileNotFoundError as e:
        pytest.skip(f"pyctrl-sim not built: {e}")
    (tmp_path / "cwd_controller.py").write_text(CWD_CONTROLLER)
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME", "PYCTRL_PYTHON")}
    out = tmp_path / "r.csv"
    settings = '{"prefix": %s}' % __import__("json").dumps(sys.prefix)
    p = subprocess.run([str(sim), "room", "--controller", "cwd_controller:WhichPython", "--settings", settings,
                        "--period", "900", "--stop-time", "3600", "--output", str(out)],
                       cwd=tmp_path, env=env, capture_output=True, text=True, timeout=120)
    assert p.returncode == 0, p.stderr
    import numpy as np
    data = np.genfromtxt(out, delimiter=",", names=True)
    assert np.all(data["y"][1:] == 1.0), "embedded sys.prefix differs from the install environment's"


# ------------------------------------------------ PYCTRL_PYTHON naming nothing (issue 13)


def _bad_python_cases(tmp_path):
    plain = tmp_path / "not_executable"
    plain.write_text("")
    plain.chmod(0o644)
    return {
        "missing path": (str(tmp_path / "no" / "such" / "python"), "does not exist"),
        "a folder": (str(tmp_path), "is not a file"),
        "not executable": (str(plain), "is not executable"),
        "bare name": ("pyctrl-no-such-python3", "is not found on PATH"),
    }


@pytest.mark.parametrize("case", ["missing path", "a folder", "not executable", "bare name"])
def test_pyctrl_python_that_names_nothing_is_named(tmp_path, case):
    """pyctrl-sim (a C host) with a wrong PYCTRL_PYTHON: the error names the variable and its value.

    PYTHONPATH stays set (python/ and the fixtures are on it in the tests): before,
    a wrong PYCTRL_PYTHON then went unnoticed, and without it the message was a
    misleading "No module named 'pyctrl'"."""
    try:
        sim = _paths.sim_executable()
    except FileNotFoundError as e:
        pytest.skip(f"pyctrl-sim not built: {e}")
    value, why = _bad_python_cases(tmp_path)[case]
    env = dict(os.environ, PYCTRL_PYTHON=value)
    p = subprocess.run([str(sim), "room", "--controller", "hysteresis", "--period", "900", "--stop-time", "3600",
                        "--output", str(tmp_path / "r.csv")], cwd=tmp_path, env=env, capture_output=True,
                       text=True, timeout=60)
    assert p.returncode == 1, (p.returncode, p.stderr)
    assert f"PYCTRL_PYTHON is '{value}', which {why}" in p.stderr, p.stderr
    assert "No module named" not in p.stderr and "Traceback" not in p.stderr


# ------------------------------------------------ libpyctrl's run path (issue 13)

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def _runpath(path):
    """The DT_RUNPATH (or DT_RPATH) entries of an ELF file, read with readelf (binutils)."""
    import re
    import shutil

    readelf = shutil.which("readelf")
    if readelf is None:
        pytest.skip("readelf not found (Debian package binutils)")
    out = subprocess.run([readelf, "-d", path], capture_output=True, text=True, check=True).stdout
    m = re.search(r"Library (?:runpath|rpath): \[(.*)\]", out)
    assert m, f"{path} has no RUNPATH: a Modelica tool's executable would not find libpython"
    return m.group(1).split(":")


@pytest.mark.parametrize("where", ["build", "modelica"])
def test_libpyctrl_runpath_has_no_empty_entry(where):
    """An empty entry in a run path means the current directory to the dynamic loader."""
    path = {"build": str(LIB),
            "modelica": os.path.join(ROOT, "modelica", "PyCtrl", "Resources", "Library", "linux64", "libpyctrl.so")}
    path = path[where]
    if not os.path.isfile(path):
        pytest.skip(f"{path} not built")
    entries = _runpath(path)
    assert "" not in entries, f"{path}: RUNPATH {':'.join(entries)!r} has an empty entry"
    assert "$ORIGIN" in entries, entries
