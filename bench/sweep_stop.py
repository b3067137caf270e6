# SPDX-License-Identifier: BSD-3-Clause
"""How fast a sweep stops on SIGINT or SIGTERM while its workers are busy (issue 12's goal:
within 1 s), and that it exits 130/143 without a traceback.

Each trial starts ``pyctrl neighborhood sweep`` on one simulated day with the reference and
the fixture controller ``pyctrl_fixtures.sweep_faults:Hang`` (which never returns from its
first exchange) on 2 workers, waits until the hung worker has reached its exchange, sends
the signal and times until the sweep process has ended (its summary written).  The scenario
is made once, before the trials, and not timed.

Usage (tests/fixtures must be importable, e.g. after ``source tools/devenv.sh``):
    python bench/sweep_stop.py [--trials 5]
"""
import argparse
import os
import shutil
import signal
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from pyctrl.neighborhood import run as nbh_run

DAY = "2011-03-18:2011-03-19"


def trial(root, scenario, sig):
    out = Path(tempfile.mkdtemp(dir=root))
    dest = out / "scenarios" / scenario.name
    dest.parent.mkdir(parents=True)
    shutil.copytree(scenario, dest)
    pid_file = out / "hang.pid"
    env = dict(os.environ, SWEEP_FAULTS_AT_HOUR="0", SWEEP_FAULTS_PID_FILE=str(pid_file))
    proc = subprocess.Popen([sys.executable, "-m", "pyctrl.cli", "neighborhood", "sweep", "--periods", DAY,
                             "--strategies", "reference,pyctrl_fixtures.sweep_faults:Hang", "--workers", "2",
                             "--no-progress", "--output", str(out)],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    while not pid_file.exists():
        if proc.poll() is not None:
            raise SystemExit(f"the sweep ended early: {proc.stderr.read()}")
        time.sleep(0.01)
    time.sleep(0.3)  # the reference worker is busy simulating by now
    t0 = time.perf_counter()
    proc.send_signal(sig)
    stderr = proc.communicate()[1]
    return time.perf_counter() - t0, proc.returncode, "Traceback" in stderr, (out / "summary.md").is_file()


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=5)
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as root:
        scenario = nbh_run.ensure_scenario(DAY, 0, Path(root) / "scenarios")
        for sig in (signal.SIGINT, signal.SIGTERM):
            got = [trial(root, scenario, sig) for _ in range(a.trials)]
            times = [g[0] for g in got]
            print(f"{sig.name}: exit status {sorted({g[1] for g in got})}, tracebacks {sum(g[2] for g in got)}, "
                  f"summary written {sum(g[3] for g in got)}/{a.trials}; signal to exit: median "
                  f"{statistics.median(times):.2f} s, max {max(times):.2f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
