# SPDX-License-Identifier: BSD-3-Clause
"""Faulty controllers (tests/fixtures/pyctrl_fixtures/faulty.py) in two hosts.

1. The C ABI loaded with ctypes into a Python process (libpyctrl then uses
   that interpreter).  Each scenario runs in its own child process so that a
   controller which managed to end its host would show as a wrong exit
   status, not as a dead pytest.
2. pyctrl-sim, a C host with the interpreter embedded, on the room model.

After every fault: the host is alive and printed the error, the faulty
handle fails again or works again (never something in between), it can be
freed, and another handle and a new one still exchange correctly.
The C host with threads (GIL held by one handle) is tests/c/test_faulty.c.
"""
import json
import os
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from pyctrl import _paths

try:
    LIB = _paths.libpyctrl_path()
except FileNotFoundError as e:  # pragma: no cover - only without a build
    pytest.skip(f"libpyctrl not built: {e}", allow_module_level=True)

F = "pyctrl_fixtures.faulty:"

# The ctypes host.  argv: target settings n_calls [extra sys.path]; prints one
# JSON object.  Exit status 0 means the host survived to the end.
HOST = textwrap.dedent(r'''
    import ctypes, json, sys
    lib_path, target, settings, n_calls = sys.argv[1], sys.argv[2], sys.argv[3], int(sys.argv[4])
    sys.path[:0] = sys.argv[5:]
    from pyctrl_fixtures.abi import load_libpyctrl
    lib = load_libpyctrl(lib_path)
    err = lambda: lib.pyctrl_last_error().decode("utf-8", "replace")
    u, y = (ctypes.c_double * 1)(19.0), (ctypes.c_double * 1)(-7.0)
    good_u, good_y = (ctypes.c_double * 2)(1.0, 2.0), (ctypes.c_double * 3)()
    out = {"calls": []}
    good = lib.pyctrl_new(b"pyctrl_fixtures.core:Counter", b"", 2, 3)
    h = lib.pyctrl_new(target.encode(), settings.encode(), 1, 1)
    out["created"] = bool(h)
    out["new_error"] = "" if h else err()
    for k in range(n_calls if h else 0):
        y[0] = -7.0
        rc = lib.pyctrl_exchange(h, 60.0 * k, u, 1, y, 1)
        out["calls"].append({"rc": rc, "y": y[0], "error": err() if rc else ""})
        # Between faulty calls another handle must keep working.
        grc = lib.pyctrl_exchange(good, 60.0 * k, good_u, 2, good_y, 3)
        out.setdefault("good", []).append([grc, good_y[0], good_y[2]])
    lib.pyctrl_free(h)
    out["free_error"] = err()
    lib.pyctrl_free(good)
    # A fresh handle in the same interpreter after all of it.
    fresh = lib.pyctrl_new(b"pyctrl_fixtures.core:Counter", b"{\"start\": 10}", 2, 3)
    frc = lib.pyctrl_exchange(fresh, 0.0, good_u, 2, good_y, 3) if fresh else -1
    out["fresh"] = [frc, good_y[0], good_y[2]]
    lib.pyctrl_free(fresh)
    out["live_handles"] = lib.pyctrl_debug_live_handles()
    # A controller may have left a line unfinished on stdout: start a new one.
    print("\nRESULT " + json.dumps(out), flush=True)
''')


def ctypes_host(target, settings="", n_calls=3, extra_paths=(), timeout=120):
    """Run HOST in a child Python; return (CompletedProcess, result dict or None)."""
    p = subprocess.run([sys.executable, "-c", HOST, str(LIB), target, settings, str(n_calls),
                        *map(str, extra_paths)], capture_output=True, text=True, timeout=timeout)
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith("RESULT ")]
    return p, (json.loads(lines[-1][len("RESULT "):]) if lines else None)


def check_host_survived(p, res):
    assert p.returncode == 0, f"the host ended with status {p.returncode}: {p.stderr[-2000:]}"
    assert res is not None, f"the host did not reach its end: {p.stdout[-500:]} {p.stderr[-2000:]}"
    assert all(g == [0, i + 1, 3.0] for i, g in enumerate(res.get("good", []))), res.get("good")
    assert res["fresh"] == [0, 11.0, 3.0], "a new handle works in the same interpreter afterwards"
    assert res["live_handles"] == 0


EXCHANGE_FAULTS = [
    ("KeyboardInterrupts", "KeyboardInterrupt: faulty: KeyboardInterrupt at t="),
    ("SystemExits", "SystemExit: 7"),
    ("CallsSysExit", "SystemExit: faulty: sys.exit called at t="),
    ("Recurses", "RecursionError: maximum recursion depth exceeded"),
    ("RaisesUnprintable", "_Unprintable"),
    ("RaisesHugeMessage", "ValueError: faulty: huge xxxx"),
]


@pytest.mark.parametrize("name,text", EXCHANGE_FAULTS, ids=[n for n, _ in EXCHANGE_FAULTS])
def test_exchange_fault_ctypes_host(name, text):
    """Fails at every call with the same clear message; the host lives on."""
    p, res = ctypes_host(F + name, "", 3)
    check_host_survived(p, res)
    assert res["created"], res["new_error"]
    assert [c["rc"] != 0 for c in res["calls"]] == [True, True, True]
    for k, c in enumerate(res["calls"]):
        assert text in c["error"], c["error"][:3000]
        assert f"controller '{F}{name}' at t={60 * k} s: exchange raised" in c["error"]
        assert c["y"] == -7.0, "outputs untouched on failure"
        assert len(c["error"]) < 20000
    if name == "Recurses":
        # The user's frame is named, the repeated frames collapsed.
        assert "faulty.py" in res["calls"][0]["error"] and "in down" in res["calls"][0]["error"]


@pytest.mark.parametrize("name", ["KeyboardInterrupts", "CallsSysExit", "Recurses"])
def test_handle_recovers_after_fault(name):
    """every=2: calls 2 and 4 fail, 1, 3 and 5 work -- the handle is usable again after a fault."""
    p, res = ctypes_host(F + name, '{"every": 2}', 5)
    check_host_survived(p, res)
    assert [c["rc"] == 0 for c in res["calls"]] == [True, False, True, False, True]
    assert all(c["y"] == 1.0 for c in res["calls"][::2]), "u=19 < 20: the heater is on"


@pytest.mark.parametrize("kind,text", [("KeyboardInterrupt", "KeyboardInterrupt: faulty: KeyboardInterrupt in __init__"),
                                       ("SystemExit", "SystemExit: faulty: sys.exit in __init__"),
                                       ("RecursionError", "RecursionError")])
def test_init_fault_ctypes_host(kind, text):
    p, res = ctypes_host(F + "InitRaises", json.dumps({"kind": kind}), 1)
    check_host_survived(p, res)
    assert not res["created"]
    assert "cannot create controller 'pyctrl_fixtures.faulty:InitRaises'" in res["new_error"]
    assert text in res["new_error"]


@pytest.mark.parametrize("kind", ["OSError", "KeyboardInterrupt", "SystemExit"])
def test_close_fault_ctypes_host(kind):
    p, res = ctypes_host(F + "CloseRaises", json.dumps({"kind": kind}), 2)
    check_host_survived(p, res)
    assert [c["rc"] for c in res["calls"]] == [0, 0]
    assert "CloseRaises': close() raised" in res["free_error"] and f"{kind}: faulty: " in res["free_error"]
    assert "close() raised" in p.stderr and f"{kind}: faulty: " in p.stderr, "a destructor cannot fail: printed"


def test_prints_ctypes_host():
    p, res = ctypes_host(F + "Prints", "", 2)
    check_host_survived(p, res)
    assert [c["rc"] for c in res["calls"]] == [0, 0]
    assert "60.0,19.0,1,2,3,4" in p.stdout and "faulty.Prints to stderr at t=60.0" in p.stderr


SLOW_MODULE = """
import time
time.sleep({seconds})
IMPORTED_AFTER = {seconds}
def control(t, u):
    return [1.0 if u[0] < 20.0 else 0.0]
"""


@pytest.fixture
def slow_module(tmp_path):
    d = tmp_path / "slowmod"
    d.mkdir()
    (d / "faulty_slow_import.py").write_text(SLOW_MODULE.format(seconds=1.5))
    return d


def test_slow_import_ctypes_host(slow_module):
    p, res = ctypes_host("faulty_slow_import:control", "", 2, extra_paths=[slow_module])
    check_host_survived(p, res)
    assert res["created"], res["new_error"]
    assert [(c["rc"], c["y"]) for c in res["calls"]] == [(0, 1.0), (0, 1.0)]


# ------------------------------------------------------------ pyctrl-sim host

try:
    SIM = _paths.sim_executable()
except FileNotFoundError:  # pragma: no cover
    SIM = None

needs_sim = pytest.mark.skipif(SIM is None, reason="pyctrl-sim not built (pip install . or PYCTRL_LIB_DIR)")


def sim(tmp_path, controller, settings="", stop=7200, extra_paths=(), timeout=120):
    """Room, 900 s samples; returns (CompletedProcess, csv path)."""
    out = tmp_path / "r.csv"
    cwd = tmp_path / "cwd"
    cwd.mkdir(exist_ok=True)
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join([*map(str, extra_paths), env.get("PYTHONPATH", "")])
    args = [str(SIM), "room", "--controller", controller, "--period", "900", "--stop-time", str(stop),
            "--output", str(out)]
    if settings:
        args += ["--settings", settings]
    p = subprocess.run(args, cwd=cwd, env=env, capture_output=True, text=True, timeout=timeout)
    assert list(cwd.iterdir()) == [], "nothing written to the working directory"
    return p, out


def read_csv(path):
    text = path.read_text()
    assert text.endswith("\n"), "the file ends with a complete row"
    lines = text.splitlines()
    names = lines[0].split(",")
    rows = [[float(v) for v in ln.split(",")] for ln in lines[1:]]
    assert all(len(r) == len(names) for r in rows)
    return names, np.array(rows).reshape(len(rows), len(names))


@needs_sim
@pytest.mark.parametrize("name,text", EXCHANGE_FAULTS, ids=[n for n, _ in EXCHANGE_FAULTS])
def test_exchange_fault_pyctrl_sim(tmp_path, name, text):
    """Fault from t=3600: exit status 1 (not SystemExit's 7, not a signal), the
    error on stderr, the rows before the fault in the file."""
    p, out = sim(tmp_path, F + name, '{"fail_at": 3600}')
    assert p.returncode == 1, (p.returncode, p.stderr[-3000:])
    assert f"controller {F}{name} failed at t=3600" in p.stderr
    assert text in p.stderr, p.stderr[-3000:]
    names, d = read_csv(out)
    np.testing.assert_array_equal(d[:, 0], [0, 900, 1800, 2700])
    assert names[-1] == "y" and d[0, -1] == 1.0, "the controller ran (18 degC: heater on)"


@needs_sim
@pytest.mark.parametrize("kind", ["OSError", "KeyboardInterrupt", "SystemExit"])
def test_close_fault_pyctrl_sim(tmp_path, kind):
    """close() fails after a complete run: reported on stderr, the results are all there."""
    p, out = sim(tmp_path, F + "CloseRaises", json.dumps({"kind": kind}))
    assert p.returncode == 0, p.stderr
    assert "close() raised" in p.stderr and f"{kind}: faulty: " in p.stderr
    _, d = read_csv(out)
    np.testing.assert_array_equal(d[:, 0], np.arange(0, 7201, 900))


@needs_sim
@pytest.mark.parametrize("kind", ["KeyboardInterrupt", "SystemExit", "RecursionError"])
def test_init_fault_pyctrl_sim(tmp_path, kind):
    p, out = sim(tmp_path, F + "InitRaises", json.dumps({"kind": kind}))
    assert p.returncode == 1, p.stderr
    assert "cannot create controller 'pyctrl_fixtures.faulty:InitRaises'" in p.stderr and kind in p.stderr
    assert not out.exists() or out.read_text().count("\n") <= 1, "no rows without a controller"


@needs_sim
def test_prints_pyctrl_sim(tmp_path):
    """CSV-looking lines on stdout/stderr never reach the result file."""
    p, out = sim(tmp_path, F + "Prints", stop=86400)
    assert p.returncode == 0, p.stderr
    assert "faulty.Prints to stderr at t=900.0" in p.stderr and "partial line without newline" in p.stdout
    p2, out2 = sim(tmp_path / "..", "hysteresis", '{"low": 20, "high": 21}', stop=86400)
    assert p2.returncode == 0, p2.stderr
    assert out.read_bytes() == out2.read_bytes()


@needs_sim
def test_slow_import_and_gil_hold_pyctrl_sim(tmp_path, slow_module):
    p, out = sim(tmp_path, "faulty_slow_import:control", extra_paths=[slow_module])
    assert p.returncode == 0, p.stderr
    _, d = read_csv(out)
    assert d.shape[0] == 9
    p, out = sim(tmp_path, F + "HoldsGIL", '{"seconds": 0.5, "fail_at": 1800}')
    assert p.returncode == 0, p.stderr
    _, d2 = read_csv(out)
    np.testing.assert_array_equal(d2[:, 0], d[:, 0])
