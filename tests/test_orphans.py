# SPDX-License-Identifier: BSD-3-Clause
"""No run goes on after a kill -9 of the process that supervises it (issue 25), even when its
controller ignores SIGTERM: pyctrl-sim, `pyctrl simulate` and a sweep's worker each end their
orphaned run child by SIGTERM, a second SIGTERM after a grace period and then SIGKILL
(csrc/sim/orphan.c, pyctrl_sim_die_with_parent).

Was: PR_SET_PDEATHSIG sent one SIGTERM, which a controller that ignores it (or swallows the
KeyboardInterrupt it becomes) outlives: such a child lived on for 16 minutes.  Here the
controller sets SIGTERM and SIGINT to SIG_IGN, so only SIGKILL can end it.
"""
import json
import os
import signal
import subprocess
import sys
import textwrap
import time

import pytest

from children import default_signals
from conftest import pyctrl_child_env
from pyctrl import _paths

M = "pyctrl_fixtures.misbehave:"
#: pyctrl-sim and pyctrl simulate: PYCTRL_SIM_ORPHAN_GRACE_S (5 s) + 1 s to SIGKILL + 0.1 s of polling,
#: and room for a loaded machine; before the fix the child lived as long as its run (forever here).
GONE_WITHIN_S = 30.0


def _sim():
    try:
        return str(_paths.sim_executable())
    except FileNotFoundError as e:
        pytest.skip(f"pyctrl-sim not built: {e}")


def _running(pid):
    """True while pid is a process that has not ended (a zombie waiting for its reaper has)."""
    try:
        with open(f"/proc/{pid}/stat") as f:
            state = f.read().rsplit(")", 1)[1].split()[0]
    except (FileNotFoundError, ProcessLookupError, IndexError):
        return False
    return state not in ("Z", "X")


def _ppid(pid):
    with open(f"/proc/{pid}/stat") as f:
        return int(f.read().rsplit(")", 1)[1].split()[1])


def _wait_for_file(path, proc, seconds=120):
    deadline = time.monotonic() + seconds
    while not path.exists():
        assert proc.poll() is None, proc.communicate()
        assert time.monotonic() < deadline, f"{path.name} never appeared"
        time.sleep(0.05)
    return int(path.read_text())


def _kill_parent_and_time_the_orphan(cmd, pid_file, cwd, env=None):
    """Start cmd (a supervisor), wait for its run child's pid, SIGKILL the supervisor; returns
    (the child's pid, seconds until it had ended or None)."""
    proc = subprocess.Popen(cmd, cwd=cwd, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE,
                            start_new_session=True, preexec_fn=default_signals)
    child = None
    try:
        child = _wait_for_file(pid_file, proc)
        assert _running(child) and _ppid(child) == proc.pid, "the run is not a child of its supervisor"
        proc.kill()
        proc.wait()
        killed = time.monotonic()
        while _running(child):
            if time.monotonic() - killed > GONE_WITHIN_S:
                return child, None
            time.sleep(0.05)
        return child, time.monotonic() - killed
    finally:
        if proc.poll() is None:
            proc.kill()
            proc.wait()
        if child is not None and _running(child):
            os.kill(child, signal.SIGKILL)


def _assert_ended(child, took):
    assert took is not None, (f"the orphaned run child {child} was still running {GONE_WITHIN_S:g} s after "
                              f"its supervisor was killed")


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_kill_9_of_pyctrl_sim_ends_a_run_whose_controller_ignores_sigterm(tmp_path):
    marker, pid_file = tmp_path / "deaf", tmp_path / "run.pid"
    cmd = [_sim(), "room", "--controller", M + "IgnoresTerm", "--period", "900", "--stop-time", "86400",
           "--settings", json.dumps({"marker": str(marker), "pid_file": str(pid_file)}),
           "--output", str(tmp_path / "r.csv")]
    child, took = _kill_parent_and_time_the_orphan(cmd, pid_file, tmp_path)
    _assert_ended(child, took)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_kill_9_of_pyctrl_simulate_ends_a_run_whose_controller_ignores_sigterm(tmp_path):
    marker, pid_file = tmp_path / "deaf", tmp_path / "run.pid"
    cmd = [sys.executable, "-c", "import sys; from pyctrl.cli import main; sys.exit(main())", "simulate", "room",
           "--controller", M + "IgnoresTerm", "--settings", json.dumps({"marker": str(marker),
                                                                         "pid_file": str(pid_file)}),
           "--period", "900", "--stop-time", "86400", "--output", str(tmp_path / "r.csv")]
    child, took = _kill_parent_and_time_the_orphan(cmd, pid_file, tmp_path, env=pyctrl_child_env())
    _assert_ended(child, took)


# A sweep worker's first act (sweep._worker_main) is _die_with_parent; here without PR_SET_PDEATHSIG,
# as under Dask (run_isolated), so the watchers alone must end it.  The "controller" then ignores
# SIGTERM and holds the GIL in one C call (sum over a huge range), so the Python thread that polls
# the parent pid never runs: only libpyctrl_sim's watcher (no GIL) can end it.
_WORKER = textwrap.dedent('''
    import os, signal, sys
    from pyctrl.neighborhood import sweep
    sweep._die_with_parent(int(sys.argv[2]), False)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    with open(sys.argv[1] + ".tmp", "w") as f:
        f.write(str(os.getpid()))
    os.replace(sys.argv[1] + ".tmp", sys.argv[1])
    sum(range(10 ** 14))
''')
_SWEEP_PARENT = textwrap.dedent('''
    import os, subprocess, sys, time
    subprocess.Popen([sys.executable, "-c", sys.argv[1], sys.argv[2], str(os.getpid())])
    time.sleep(600)
''')


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="reads /proc")
def test_kill_9_of_a_sweep_ends_a_worker_that_ignores_sigterm_and_holds_the_gil(tmp_path):
    pid_file = tmp_path / "worker.pid"
    cmd = [sys.executable, "-c", _SWEEP_PARENT, _WORKER, str(pid_file)]
    child, took = _kill_parent_and_time_the_orphan(cmd, pid_file, tmp_path, env=pyctrl_child_env())
    _assert_ended(child, took)
