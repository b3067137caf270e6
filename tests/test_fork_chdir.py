# SPDX-License-Identifier: BSD-3-Clause
"""pyctrl-sim and pyctrl simulate under controllers that fork or change directory (issue 20).

N2: a controller's multiprocessing.Pool (fork start method) hung the run in 20-66 % of runs: its
    workers inherited the harness' SIGINT/SIGTERM handlers, so Pool.terminate()'s SIGTERM raised
    KeyboardInterrupt in them at a random point (or was taken as "stop the run"), and a second one
    finished the parent's output file from the worker.  The hang tests repeat the run RUNS times,
    PARALLEL at a time, each bounded by a timeout.
N7: a controller's os.fork() child that returns from exchange() went on with the simulation
    (repeated rows in the parent's file, exit 0).
N4: a controller's os.chdir() made a relative --output (and --final-state) land nowhere: the rows
    stayed in a stray temporary file.

The controllers are tests/fixtures/pyctrl_fixtures/forks.py.
"""
import json
import subprocess
import sys
import time
from pathlib import Path

import pytest

from pyctrl import _paths

F = "pyctrl_fixtures.forks:"
TOOLS = ["pyctrl-sim", "pyctrl simulate"]
RUNS = 10
PARALLEL = 5
TIMEOUT = 30.0  # a batch of PARALLEL runs takes about 3 s on 2 cores; a hung run never ends
ALL_ROWS = [900.0 * k for k in range(97)]  # --period 900 --stop-time 86400
POOL_STOP = 43200.0  # 49 exchanges: before the fix 7-9 of 10 runs hung with the full day


def _sim():
    try:
        return str(_paths.sim_executable())
    except FileNotFoundError as e:
        pytest.skip(f"pyctrl-sim not built: {e}")


def _command(tool, out, controller, settings=None, *extra, stop=86400.0):
    """(argv, env) of one run of the room under controller, writing out."""
    from conftest import pyctrl_child_env

    if tool == "pyctrl-sim":
        head, env = [_sim(), "room"], None
    else:
        head = [sys.executable, "-c", "import sys; from pyctrl.cli import main; sys.exit(main())", "simulate",
                "room"]
        env = pyctrl_child_env()
    args = head + ["--controller", F + controller, "--period", "900", "--stop-time", str(stop), "--output", str(out),
                   *extra]
    if settings is not None:
        args += ["--settings", json.dumps(settings)]
    return args, env


def _csv_times(path):
    text = Path(path).read_text()
    assert text.endswith("\n")
    return [float(line.split(",")[0]) for line in text.splitlines()[1:]]


def _temps(folder):
    return sorted(p.name for p in Path(folder).rglob("*.tmp"))


def _kill_group(p):
    """A hung run and the pool workers it left (they share its process group)."""
    import os
    import signal

    try:
        os.killpg(p.pid, signal.SIGKILL)
    except ProcessLookupError:
        pass
    return p.communicate()[1] or ""


def _run_batch(tool, controller, folder):
    """RUNS runs, PARALLEL at a time; [(returncode or "hung", stderr tail)] in order."""
    outcomes = []
    for first in range(0, RUNS, PARALLEL):
        started = []
        for i in range(first, min(first + PARALLEL, RUNS)):
            run_dir = folder / f"run{i}"
            run_dir.mkdir()
            args, env = _command(tool, run_dir / "o.csv", controller, stop=POOL_STOP)
            started.append(subprocess.Popen(args, cwd=run_dir, env=env, stdout=subprocess.DEVNULL,
                                            stderr=subprocess.PIPE, text=True, start_new_session=True))
        deadline = time.monotonic() + TIMEOUT
        for p in started:
            try:
                _, err = p.communicate(timeout=max(0.1, deadline - time.monotonic()))
                outcomes.append((p.returncode, err[-600:]))
            except subprocess.TimeoutExpired:
                outcomes.append(("hung", _kill_group(p)[-600:]))
    return outcomes


# ------------------------------------------------------------------ N2: fork children of a controller

@pytest.mark.parametrize("tool", TOOLS)
@pytest.mark.parametrize("controller", ["PoolPerExchange", "PoolInInit"])
def test_multiprocessing_pool_in_a_controller_never_hangs_the_run(tmp_path, tool, controller):
    outcomes = _run_batch(tool, controller, tmp_path)
    bad = [(i, o) for i, o in enumerate(outcomes) if o[0] != 0]
    assert not bad, f"{len(bad)}/{RUNS} runs hung or failed: {bad[:3]}"
    for i in range(RUNS):
        run_dir = tmp_path / f"run{i}"
        assert _csv_times(run_dir / "o.csv") == [900.0 * k for k in range(49)]
        assert _temps(run_dir) == []


@pytest.mark.parametrize("tool", TOOLS)
def test_a_controllers_fork_child_has_default_sigint_and_sigterm(tmp_path, tool):
    """The cause of N2, seen directly: a worker that catches SIGTERM does not die of Pool.terminate()."""
    if not Path("/proc/self/status").exists():
        pytest.skip("needs /proc/<pid>/status (Linux)")
    report = tmp_path / "caught.txt"
    args, env = _command(tool, tmp_path / "o.csv", "ReportsChildSignals", {"report": str(report)})
    p = subprocess.run(args, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    assert report.read_text() == "[]\n", "the fork child catches these signals (by number)"


# ------------------------------------------------------------------ N7: a fork child that returns

@pytest.mark.parametrize("tool", TOOLS)
def test_a_fork_child_returning_into_the_run_is_ended_at_once(tmp_path, tool):
    out, report = tmp_path / "o.csv", tmp_path / "child.txt"
    args, env = _command(tool, out, "ForkReturns", {"report": str(report)})
    p = subprocess.run(args, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    assert _csv_times(out) == ALL_ROWS, "every row once: the child wrote none"
    lines = [line for line in p.stderr.splitlines() if "returned into the simulation" in line]
    assert len(lines) == 1, p.stderr
    assert f"controller {F}ForkReturns forked in its exchange (t=3600 s)" in lines[0]
    assert report.read_text() == "1\n", "the child ends with status 1"
    assert "finishing" not in p.stderr, p.stderr
    assert _temps(tmp_path) == []


# ------------------------------------------------------------------ N4: a controller's os.chdir()

@pytest.mark.parametrize("tool", TOOLS)
@pytest.mark.parametrize("ext", ["csv", "mat"])
def test_relative_output_survives_a_controllers_chdir(tmp_path, tool, ext):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    args, env = _command(tool, f"o.{ext}", "Chdir", {"to": str(elsewhere)})
    p = subprocess.run(args, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    assert (tmp_path / f"o.{ext}").exists(), p.stderr
    if ext == "csv":
        assert _csv_times(tmp_path / "o.csv") == ALL_ROWS
    assert _temps(tmp_path) == [] and list(elsewhere.iterdir()) == []


def test_relative_final_state_survives_a_controllers_chdir(tmp_path):
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    # An absolute --output, so that only the state file's name is relative here.
    args, _ = _command("pyctrl-sim", tmp_path / "o.csv", "Chdir", {"to": str(elsewhere)}, "--final-state", "end.txt")
    p = subprocess.run(args, cwd=tmp_path, capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    assert "\ntime = 86400\n" in (tmp_path / "end.txt").read_text()
    assert list(elsewhere.iterdir()) == []
    assert _csv_times(tmp_path / "o.csv") == ALL_ROWS
