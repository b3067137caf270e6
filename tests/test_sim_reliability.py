# SPDX-License-Identifier: BSD-3-Clause
"""pyctrl-sim and pyctrl simulate under controllers that hang, end or crash the process,
under signals, and under bad parameters and commands (issue 12, items 4, 6, 11, 13).

The misbehaving controllers are tests/fixtures/pyctrl_fixtures/misbehave.py: each acts as a
20/21 degC hysteresis until t=3600 s, so every good run keeps the rows at 0, 900, 1800 and
2700 s.  Those that hang first create a marker file, which is when a test sends its signal.
The "within 1 s" of the issue is the design target; the tests allow 10 s so that they do not
time a loaded machine (the README gives the measured latency).
"""
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from children import default_signals
from pyctrl import _paths

M = "pyctrl_fixtures.misbehave:"
KEPT = [0.0, 900.0, 1800.0, 2700.0]  # the samples before the misbehaviour at t=3600 s
BOUND = 10.0


def _sim():
    try:
        return str(_paths.sim_executable())
    except FileNotFoundError as e:
        pytest.skip(f"pyctrl-sim not built: {e}")


def _args(out, controller, settings=None, *extra):
    args = [_sim(), "room", "--controller", controller, "--period", "900", "--stop-time", "86400",
            "--output", str(out), *extra]
    if settings is not None:
        args += ["--settings", json.dumps(settings)]
    return args


def _mat_times(path):
    sio = pytest.importorskip("scipy.io")
    m = sio.loadmat(str(path), chars_as_strings=False)
    assert m["data_1"][0, 1] == m["data_2"][0, -1], "data_1 holds the time of the last row"
    return list(m["data_2"][0])


def _csv_times(path):
    text = Path(path).read_text()
    assert text.endswith("\n")
    return [float(line.split(",")[0]) for line in text.splitlines()[1:]]


def _no_temp_left(folder):
    assert not list(Path(folder).glob("*.tmp")), "a temporary output file was left behind"


def _wait_for(marker, p, seconds=60):
    deadline = time.monotonic() + seconds
    while not marker.exists():
        assert p.poll() is None, p.communicate()[1]
        assert time.monotonic() < deadline, "the controller never reached its misbehaviour"
        time.sleep(0.02)


def _signalled(cmd, marker, signals, cwd, gap=0.5):
    """Start cmd, send signals once the marker exists; (returncode, stderr, seconds from the last signal)."""
    p = subprocess.Popen(cmd, cwd=cwd, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=default_signals)
    try:
        _wait_for(marker, p)
        for i, sig in enumerate(signals):
            if i:
                time.sleep(gap)
            sent = time.monotonic()
            p.send_signal(sig)
        _, stderr = p.communicate(timeout=60)
        return p.returncode, stderr, time.monotonic() - sent
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()


# ------------------------------------------------------------------- signals

@pytest.mark.parametrize("sig", [signal.SIGTERM, signal.SIGINT], ids=["SIGTERM", "SIGINT"])
def test_signal_stops_pyctrl_sim_with_a_sleeping_controller(tmp_path, sig):
    out, marker = tmp_path / "r.mat", tmp_path / "asleep"
    rc, err, took = _signalled(_args(out, M + "Sleeps", {"marker": str(marker)}), marker, [sig], tmp_path)
    assert rc == 130, err
    assert took < BOUND, f"took {took:.2f} s to stop"
    assert "stopped on request at t=3600, in the controller's exchange" in err
    assert _mat_times(out) == KEPT
    _no_temp_left(tmp_path)


def test_signal_stops_pyctrl_sim_with_a_looping_controller(tmp_path):
    out, marker = tmp_path / "r.csv", tmp_path / "spinning"
    rc, err, took = _signalled(_args(out, M + "Spins", {"marker": str(marker)}), marker, [signal.SIGINT],
                               tmp_path)
    assert rc == 130 and took < BOUND, err
    assert _csv_times(out) == KEPT


def test_second_signal_stops_pyctrl_sim_hard(tmp_path):
    """The controller swallows KeyboardInterrupt: the second signal ends the run, keeping the rows."""
    out, marker = tmp_path / "r.mat", tmp_path / "stubborn"
    # pyctrl-sim counts a signal within 0.2 s of the first as the same one (the terminal and the supervisor
    # both deliver it); a loaded machine can delay the first by a few tenths, so the second comes 2 s later.
    rc, err, took = _signalled(_args(out, M + "IgnoresInterrupt", {"marker": str(marker)}), marker,
                               [signal.SIGINT, signal.SIGINT], tmp_path, gap=2.0)
    assert rc == 130 and took < BOUND, err
    assert "stopped hard on a second signal, during the exchange at t=3600 s" in err
    assert _mat_times(out) == KEPT
    _no_temp_left(tmp_path)


SIMULATE = textwrap.dedent('''
    import sys
    import pyctrl
    try:
        pyctrl.simulate("room", sys.argv[1], {"marker": sys.argv[2]}, period=900, stop_time=86400,
                        output=sys.argv[3])
        print("COMPLETED")
    except KeyboardInterrupt as e:
        print("INTERRUPTED", e.partial.time.tolist())
''')


def test_ctrl_c_interrupts_a_looping_controller_in_simulate(tmp_path):
    out, marker = tmp_path / "r.csv", tmp_path / "spinning"
    cmd = [sys.executable, "-c", SIMULATE, M + "Spins", str(marker), str(out)]
    p = subprocess.Popen(cmd, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=default_signals)
    try:
        _wait_for(marker, p)
        p.send_signal(signal.SIGINT)
        stdout, stderr = p.communicate(timeout=60)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert p.returncode == 0, stderr
    assert f"INTERRUPTED {KEPT}" in stdout, stdout + stderr
    assert _csv_times(out) == KEPT


def test_sigterm_stops_pyctrl_simulate_cli_with_a_sleeping_controller(tmp_path):
    out, marker = tmp_path / "r.csv", tmp_path / "asleep"
    cmd = [sys.executable, "-c", "import sys; from pyctrl.cli import main; sys.exit(main())", "simulate", "room",
           "--controller", M + "Sleeps", "--settings", json.dumps({"marker": str(marker)}), "--period", "900",
           "--stop-time", "86400", "--output", str(out)]
    rc, err, took = _signalled(cmd, marker, [signal.SIGTERM], tmp_path)
    assert rc == 130 and took < BOUND, err
    assert f"{out} holds the 4 rows computed at t=2700 s" in err
    assert _csv_times(out) == KEPT


# ------------------------------------------------- controllers ending the process

def test_os_exit_in_a_controller_fails_naming_target_and_time(tmp_path):
    out = tmp_path / "r.mat"
    out.write_bytes(b"the result of an earlier run")
    p = subprocess.run(_args(out, M + "Exits", {"code": 0}), cwd=tmp_path, capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 1, p.stderr
    assert f"controller {M}Exits ended the process (exit status 0" in p.stderr
    assert "during the exchange at t=3600 s" in p.stderr
    assert f"{out} holds the 4 rows up to t=2700 s" in p.stderr
    assert _mat_times(out) == KEPT, "the earlier result is replaced by the rows of this run"
    _no_temp_left(tmp_path)


def test_segfaulting_controller_is_named_with_target_and_time(tmp_path):
    out = tmp_path / "r.csv"
    p = subprocess.run(_args(out, M + "Segfaults"), cwd=tmp_path, capture_output=True, text=True, timeout=120)
    assert p.returncode == 1, p.stderr
    assert f"under controller {M}Segfaults was killed by signal {int(signal.SIGSEGV)}" in p.stderr
    assert "during the exchange at t=3600 s" in p.stderr
    assert _csv_times(out) == KEPT


def _simulate_cli(out, controller, settings=None):
    """`pyctrl simulate`, the same run as _args gives pyctrl-sim, in the pyctrl under test."""
    from conftest import pyctrl_child_env

    args = [sys.executable, "-c", "import sys; from pyctrl.cli import main; sys.exit(main())", "simulate", "room",
            "--controller", controller, "--period", "900", "--stop-time", "86400", "--output", str(out)]
    if settings is not None:
        args += ["--settings", json.dumps(settings)]
    return args, pyctrl_child_env()


@pytest.mark.parametrize("ext", ["csv", "mat"])
def test_os_exit_in_a_controller_under_pyctrl_simulate_fails_naming_target_and_time(tmp_path, ext):
    """pyctrl simulate watches its run in a child as pyctrl-sim does (was: exit 0, silent, stale file)."""
    out = tmp_path / f"r.{ext}"
    out.write_bytes(b"the result of an earlier run")
    args, env = _simulate_cli(out, M + "Exits", {"code": 0})
    p = subprocess.run(args, cwd=tmp_path, capture_output=True, text=True, timeout=120, env=env)
    assert p.returncode == 1, p.stderr
    assert f"pyctrl simulate: controller {M}Exits ended the process (exit status 0" in p.stderr
    assert "during the exchange at t=3600 s" in p.stderr
    assert f"{out} holds the 4 rows up to t=2700 s" in p.stderr
    assert (_mat_times(out) if ext == "mat" else _csv_times(out)) == KEPT, "the earlier result is replaced"
    _no_temp_left(tmp_path)


def test_segfaulting_controller_under_pyctrl_simulate_is_named_with_target_and_time(tmp_path):
    out = tmp_path / "r.csv"
    args, env = _simulate_cli(out, M + "Segfaults")
    p = subprocess.run(args, cwd=tmp_path, capture_output=True, text=True, timeout=120, env=env)
    assert p.returncode == 1, p.stderr
    assert f"under controller {M}Segfaults was killed by signal {int(signal.SIGSEGV)}" in p.stderr
    assert "during the exchange at t=3600 s" in p.stderr
    assert _csv_times(out) == KEPT
    _no_temp_left(tmp_path)


def test_second_signal_stops_pyctrl_simulate_hard(tmp_path):
    out, marker = tmp_path / "r.mat", tmp_path / "stubborn"
    args, env = _simulate_cli(out, M + "IgnoresInterrupt", {"marker": str(marker)})
    p = subprocess.Popen(args, cwd=tmp_path, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                         preexec_fn=default_signals)
    try:
        _wait_for(marker, p)
        p.send_signal(signal.SIGTERM)
        time.sleep(2.0)  # a second signal within 0.2 s of the first counts as the same one
        sent = time.monotonic()
        p.send_signal(signal.SIGTERM)
        _, err = p.communicate(timeout=60)
        took = time.monotonic() - sent
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert p.returncode == 130 and took < BOUND, err
    assert _mat_times(out) == KEPT
    _no_temp_left(tmp_path)


# --------------------------------------------------------------- failed start

@pytest.mark.parametrize("controller,settings,extra,status,message", [
    ("no_such_module_for_reliability:C", None, [], 1, "module 'no_such_module_for_reliability' not found"),
    ("hysteresis", {"lo": 1}, [], 2, "unknown setting(s) 'lo'"),
    ("native:hysteresis", {"lo": 1}, [], 2, 'unknown settings key "lo"'),
    ("hysteresis", None, ["--param", "C_a=-1"], 2, "--param C_a=-1 is outside its range (0, inf) J/K"),
], ids=["unknown controller", "bad settings", "bad native settings", "bad parameter"])
@pytest.mark.parametrize("ext", ["csv", "mat"])
def test_failed_start_keeps_the_old_result(tmp_path, controller, settings, extra, status, message, ext):
    out = tmp_path / f"good.{ext}"
    out.write_bytes(b"an earlier good result")
    p = subprocess.run(_args(out, controller, settings, *extra), cwd=tmp_path, capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == status, p.stderr
    assert message in p.stderr
    assert out.read_bytes() == b"an earlier good result"
    _no_temp_left(tmp_path)


def test_failed_start_keeps_the_old_result_in_simulate(tmp_path):
    import pyctrl
    from pyctrl.errors import SimulationError

    out = tmp_path / "good.csv"
    out.write_text("an earlier good result")
    try:
        with pytest.raises(SimulationError) as info:
            pyctrl.simulate("room", "hysteresis", {"lo": 1}, period=900, stop_time=3600, output=out)
    except FileNotFoundError as e:
        pytest.skip(f"libpyctrl_sim not built: {e}")
    assert info.value.status == 2
    assert out.read_text() == "an earlier good result"
    _no_temp_left(tmp_path)


# ------------------------------------------------------ parameter and command ranges

def test_parameter_outside_its_range_is_refused_naming_it(tmp_path):
    out = tmp_path / "r.csv"
    p = subprocess.run(_args(out, "native:hysteresis", None, "--param", "T_a_start=1e6"), cwd=tmp_path,
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2
    assert "--param T_a_start=1000000 is outside its range [-100, 200] degC" in p.stderr
    assert "Initial zone air temperature" in p.stderr
    assert not out.exists()


@pytest.mark.parametrize("model", ["room", "building", "hydronic", "neighborhood"])
def test_every_default_parameter_is_inside_its_documented_range(model):
    import pyctrl

    try:
        d = pyctrl.describe(model)
    except FileNotFoundError as e:
        pytest.skip(f"libpyctrl_sim not built: {e}")
    ranged = [v for v in d["variables"] if "range" in v]
    assert {c for c in d["commands"]} <= {v["name"] for v in ranged if v["causality"] == "input"}, \
        "every command has a range"
    for v in ranged:
        if v["causality"] != "parameter":
            continue
        r, x = v["range"], v["start"]
        assert (x > r["min"] if r["min_open"] else x >= r["min"]), v
        assert r["max"] is None or x <= r["max"], v


def test_command_outside_its_range_is_saturated_and_reported(tmp_path):
    out = tmp_path / "r.csv"
    p = subprocess.run(_args(out, M + "Commands", {"value": 1e6}), cwd=tmp_path, capture_output=True, text=True,
                       timeout=120)
    assert p.returncode == 0, p.stderr
    assert (f"controller {M}Commands at t=3600 s set command y = 1e+06, outside its range [0, 1]; "
            "model room saturates it") in p.stderr
    assert p.stderr.count("outside its range") == 1, "reported once per command"
    text = out.read_text().splitlines()
    names = text[0].split(",")
    rows = np.array([[float(v) for v in line.split(",")] for line in text[1:]])
    late = rows[rows[:, 0] >= 3600]
    assert np.all(late[:, names.index("y")] == 1e6), "the file shows what the controller commanded"
    assert np.all(late[:, names.index("Q")] == 3000.0), "the heater gives at most Q_h"
    assert rows[-1, 0] == 86400.0


def test_non_finite_command_stops_the_run(tmp_path):
    out = tmp_path / "r.csv"
    p = subprocess.run(_args(out, M + "Commands", {"value": float("nan")}), cwd=tmp_path, capture_output=True,
                       text=True, timeout=120)
    assert p.returncode == 1, p.stderr
    assert f"controller {M}Commands at t=3600 s set command y = nan, which model room cannot take" in p.stderr
    assert _csv_times(out) == KEPT
