# SPDX-License-Identifier: BSD-3-Clause
"""Reliability beyond single faults: libpyctrl in a Python of another version,
Ctrl-C during pyctrl.simulate (the run stops cleanly, nothing lost).

Other Pythons are looked for on this machine only: $PYCTRL_OTHER_PYTHONS
(paths separated by ':'), python3.N on PATH and pyenv's versions.  Without
one of another minor version the version tests skip and say so.
"""
import glob
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

from children import default_signals
from pyctrl import _paths

try:
    LIB = _paths.libpyctrl_path()
except FileNotFoundError as e:  # pragma: no cover
    pytest.skip(f"libpyctrl not built: {e}", allow_module_level=True)

MINE = f"{sys.version_info.major}.{sys.version_info.minor}"


def other_pythons(limit=3):
    """Executables of Python 3 versions other than this one, one per minor version."""
    candidates = [p for p in os.environ.get("PYCTRL_OTHER_PYTHONS", "").split(":") if p]
    candidates += [shutil.which(f"python3.{n}") or "" for n in range(6, 16)]
    candidates += sorted(glob.glob(os.path.expanduser("~/.pyenv/versions/3.*/bin/python3")))
    found = {}
    for exe in candidates:
        if not exe or not os.access(exe, os.X_OK):
            continue
        try:
            v = subprocess.run([exe, "-c", "import sys; print('%d.%d' % sys.version_info[:2])"],
                               capture_output=True, text=True, timeout=30).stdout.strip()
        except (OSError, subprocess.SubprocessError):
            continue
        if v and v != MINE and v not in found:
            found[v] = exe
    return list(found.items())[:limit]


OTHERS = other_pythons()
needs_other = pytest.mark.skipif(not OTHERS, reason=f"no Python 3.x other than {MINE} on this machine "
                                 "(set PYCTRL_OTHER_PYTHONS to one)")

LOAD = textwrap.dedent('''
    import ctypes, sys
    lib = ctypes.CDLL(sys.argv[1])
    lib.pyctrl_new.restype = ctypes.c_void_p
    lib.pyctrl_last_error.restype = ctypes.c_char_p
    lib.pyctrl_exchange.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.c_void_p, ctypes.c_int,
                                    ctypes.c_void_p, ctypes.c_int]
    for i in range(3):
        h = lib.pyctrl_new(b"hysteresis", b"", 1, 1)
        print("HANDLE", h)
        print("ERROR", lib.pyctrl_last_error().decode())
    print("EXCHANGE", lib.pyctrl_exchange(None, 0.0, None, 0, None, 0))
''')


@needs_other
@pytest.mark.parametrize("version,exe", OTHERS, ids=[v for v, _ in OTHERS])
def test_loaded_into_another_python_version_refuses(version, exe):
    """ctypes in Python X.Y != the build's: pyctrl_new returns NULL with a message saying both versions."""
    p = subprocess.run([exe, "-c", LOAD, str(LIB)], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, f"the {version} host died: {p.returncode} {p.stderr[-2000:]}"
    lines = p.stdout.splitlines()
    assert lines.count("HANDLE None") == 3, p.stdout
    want = f"libpyctrl was built for Python {MINE} but is loaded into Python {version}."
    errors = [ln for ln in lines if ln.startswith("ERROR")]
    assert len(errors) == 3 and all(want in ln and "rebuild pyctrl with that Python" in ln for ln in errors), \
        p.stdout
    assert "EXCHANGE -1" in lines


@needs_other
def test_c_host_pointed_at_another_python_fails_cleanly(tmp_path):
    """pyctrl-sim with PYCTRL_PYTHON naming another version's executable: an error, not a crash."""
    try:
        sim = _paths.sim_executable()
    except FileNotFoundError as e:
        pytest.skip(f"pyctrl-sim not built: {e}")
    env = {k: v for k, v in os.environ.items() if k not in ("PYTHONPATH", "PYTHONHOME")}
    env["PYCTRL_PYTHON"] = OTHERS[0][1]
    p = subprocess.run([str(sim), "room", "--controller", "hysteresis", "--period", "900", "--stop-time", "3600",
                        "--output", str(tmp_path / "r.csv")], cwd=tmp_path, env=env, capture_output=True,
                       text=True, timeout=60)
    assert p.returncode == 1, (p.returncode, p.stderr)
    assert "pyctrl_new(\"hysteresis\") failed" in p.stderr and "PYCTRL_PYTHON" in p.stderr


# ---------------------------------------------------- Ctrl-C in pyctrl.simulate

INTERRUPT = textwrap.dedent('''
    import os, signal, sys, threading, time
    import pyctrl
    out, controller, settings, period, seconds = sys.argv[1], sys.argv[2], sys.argv[3] or None, float(sys.argv[4]), float(sys.argv[5])
    # Loaded before the clock starts: on a busy machine, loading the library and its declarations
    # took more than the 1 s below, and the signal then came before the run it is meant to stop.
    pyctrl.simulate("room", "native:hysteresis", period=900, stop_time=900)
    threading.Timer(seconds, lambda: os.kill(os.getpid(), signal.SIGINT)).start()
    try:
        pyctrl.simulate("room", controller, settings, period=period, stop_time=365 * 86400, output=out)
        print("COMPLETED")
    except KeyboardInterrupt as e:
        p = e.partial
        print("INTERRUPTED", -1 if p is None else len(p), flush=True)
        if p is not None:
            import numpy as np
            np.save(out + ".time.npy", p.time)
    # The stop request must not outlive the run: the next one runs to its end.
    r = pyctrl.simulate("room", "native:hysteresis", period=900, stop_time=7200)
    print("NEXT", len(r))
''')


@pytest.mark.parametrize("controller,settings,period", [
    ("native:hysteresis", "", 60.0),
    ("pyctrl_fixtures.faulty:Slow", '{"seconds": 0.002}', 900.0),
], ids=["native", "python"])
def test_ctrl_c_stops_simulate_cleanly(tmp_path, controller, settings, period):
    """A year that would take long; SIGINT after 1 s: KeyboardInterrupt with the rows
    so far, the CSV holding exactly those rows, and the next simulate unaffected."""
    try:
        _paths.libpyctrl_sim_path()
    except FileNotFoundError as e:
        pytest.skip(f"libpyctrl_sim not built: {e}")
    out = tmp_path / "year.csv"
    p = subprocess.run([sys.executable, "-c", INTERRUPT, str(out), controller, settings, str(period), "1.0"],
                       cwd=tmp_path, capture_output=True, text=True, timeout=120, preexec_fn=default_signals)
    assert p.returncode == 0, p.stderr[-3000:]
    lines = p.stdout.split("\n")
    got = [ln for ln in lines if ln.startswith(("INTERRUPTED", "COMPLETED"))]
    assert got and got[0].startswith("INTERRUPTED"), p.stdout[-1000:]
    n = int(got[0].split()[1])
    total = int(365 * 86400 / period) + 1
    assert 5 < n < total, f"{n} rows of {total}: stopped early, with rows"
    t = np.load(str(out) + ".time.npy")
    np.testing.assert_array_equal(t, np.arange(n) * period)
    text = out.read_text()
    assert text.endswith("\n") and text.count("\n") == n + 1, "the file holds exactly the rows returned"
    assert "NEXT 9" in lines
    assert "exchange raised" not in p.stderr, "the controller never sees the KeyboardInterrupt"


# ------------------------------------------ bad Python targets via pyctrl-sim

# Bad settings are bad input (exit 2, as the README says), a bad target a failing controller (1).
SIM_BAD = [
    ("nocolon_not_registered", "", 1, "is neither 'package.module:Name' (no colon) nor a registered name"),
    ("pyctrl_fixtures.core:", "", 1, "must be 'package.module:Name'"),
    (":Counter", "", 1, "must be 'package.module:Name'"),
    ("pyctrl_no_such_package.sub:Thing", "", 1, "module 'pyctrl_no_such_package.sub' not found"),
    ("hysteresis", "[1, 2]", 2, "settings must be a JSON object"),
    ("hysteresis", "{\"low\": ", 2, "settings are not valid JSON"),
    ("hysteresis", "{\"pyctrl_bogus\": 1}", 2, "unknown pyctrl setting 'pyctrl_bogus'"),
    ("", "", 2, "--controller is required"),
]


@pytest.mark.parametrize("target,settings,status,message", SIM_BAD, ids=[m for *_, m in SIM_BAD])
def test_pyctrl_sim_bad_python_target_or_settings(tmp_path, target, settings, status, message):
    """Each is refused before the first sample, with the argument named; no rows are written."""
    try:
        sim = _paths.sim_executable()
    except FileNotFoundError as e:
        pytest.skip(f"pyctrl-sim not built: {e}")
    out = tmp_path / "r.csv"
    args = [str(sim), "room", "--controller", target, "--period", "900", "--stop-time", "3600", "--output", str(out)]
    if settings:
        args += ["--settings", settings]
    p = subprocess.run(args, cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert p.returncode == status, (p.returncode, p.stderr)
    assert message in p.stderr, p.stderr
    assert not out.exists() or out.read_text().count("\n") <= 1
