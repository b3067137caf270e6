# SPDX-License-Identifier: BSD-3-Clause
"""One SIGINT or SIGTERM at a random time in a sweep's life, many times: every one must end the
sweep within a second (issue 20), whatever phase it lands in, with no run left going.

Each trial starts ``pyctrl neighborhood sweep`` on one simulated day with the reference and
the fixture controller ``pyctrl_fixtures.sweep_faults:Hang`` (which never returns from its
first exchange) on 2 workers, in a fresh output folder.  Half of the trials find the scenario
made already (their signal lands in start-up, planning or the runs), half make it themselves
(the signal often lands in the preparation).  The signal, SIGINT or SIGTERM, is drawn at random,
and so is its time, uniformly in [0, --spread] s after the start.  For each trial it records
the phase the signal landed in (from the sweep's stderr and the files it had written), the time
from the signal to the end of the process, its exit status, whether stderr held a traceback,
and whether the hung controller's process outlived the sweep.

Usage (tests/fixtures importable, e.g. after ``source tools/devenv.sh``):
    python bench/sweep_signals.py [--trials 50] [--spread 8] [--seed 1] [--json out.json]
"""
import argparse
import json
import os
import random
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
SEED = 0


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


def _phase(out, pid_file):
    """Where the sweep was when the signal came, from what it had written: its lock (taken after
    the checks of the command line), a run folder (made when a run starts), the hung controller's
    pid file (written at its first exchange)."""
    if pid_file.exists():
        return "runs"
    if any(out.glob("*/*-*/")):
        return "runs (starting)"
    if (out / ".sweep.lock").exists():
        return "planning, scenarios"
    return "start-up"


def trial(root, scenario, sig, delay, primed):
    out = Path(tempfile.mkdtemp(dir=root))
    if primed:
        dest = out / "scenarios" / scenario.name
        dest.parent.mkdir(parents=True)
        shutil.copytree(scenario, dest)
    pid_file = out / "hang.pid"
    env = dict(os.environ, SWEEP_FAULTS_AT_HOUR="0", SWEEP_FAULTS_PID_FILE=str(pid_file))
    proc = subprocess.Popen([sys.executable, "-m", "pyctrl.cli", "neighborhood", "sweep", "--periods", DAY,
                             "--strategies", "reference,pyctrl_fixtures.sweep_faults:Hang", "--workers", "2",
                             "--seed", str(SEED), "--no-progress", "--output", str(out)],
                            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    time.sleep(delay)
    phase = _phase(out, pid_file)
    t0 = time.perf_counter()
    proc.send_signal(sig)
    try:
        stderr = proc.communicate(timeout=120)[1]
    except subprocess.TimeoutExpired:
        proc.kill()
        stderr = proc.communicate()[1]
        return {"phase": phase, "latency_s": None, "status": "hung (killed after 120 s)"}
    latency = time.perf_counter() - t0
    controller = int(pid_file.read_text()) if pid_file.exists() else None
    time.sleep(0.05)
    return {"phase": phase, "signal": sig.name, "delay_s": delay, "primed": primed, "latency_s": latency,
            "status": proc.returncode, "traceback": "Traceback" in stderr,
            "orphan": controller is not None and _alive(controller)}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--trials", type=int, default=50)
    ap.add_argument("--spread", type=float, default=8.0, help="signal times are uniform in [0, SPREAD] s")
    ap.add_argument("--seed", type=int, default=1, help="of the random times and signals")
    ap.add_argument("--json", help="write every trial here")
    a = ap.parse_args(argv)
    rng = random.Random(a.seed)
    with tempfile.TemporaryDirectory() as root:
        # The name and span the sweep looks for: its scenario covers the warm-up too.
        scenario = nbh_run.ensure_scenario(nbh_run.scenario_period(DAY), SEED, Path(root) / "scenarios")
        got = []
        for k in range(a.trials):
            sig = rng.choice((signal.SIGINT, signal.SIGTERM))
            r = trial(root, scenario, sig, rng.uniform(0.0, a.spread), primed=k % 2 == 0)
            got.append(r)
            print(f"{k + 1:3d} {r.get('signal', '?'):7s} at {r.get('delay_s', 0):5.2f} s in {r['phase']:19s} "
                  f"exit {r['status']!s:4s} after {r['latency_s'] if r['latency_s'] is None else round(r['latency_s'], 3)} s"
                  f"{'  TRACEBACK' if r.get('traceback') else ''}{'  ORPHAN' if r.get('orphan') else ''}",
                  flush=True)
    lat = [r["latency_s"] for r in got if r["latency_s"] is not None]
    print(f"\n{len(got)} signals: exit statuses {sorted({str(r['status']) for r in got})}; "
          f"tracebacks {sum(bool(r.get('traceback')) for r in got)}; orphans {sum(bool(r.get('orphan')) for r in got)}; "
          f"hung {sum(r['latency_s'] is None for r in got)}")
    if lat:
        print(f"signal to exit: median {statistics.median(lat):.3f} s, max {max(lat):.3f} s, "
              f"over 1 s: {sum(x > 1.0 for x in lat)}")
    for phase in sorted({r["phase"] for r in got}):
        ph = [r["latency_s"] for r in got if r["phase"] == phase and r["latency_s"] is not None]
        if ph:
            print(f"  {phase:19s} {len(ph):3d} signals: median {statistics.median(ph):.3f} s, max {max(ph):.3f} s")
    if a.json:
        Path(a.json).write_text(json.dumps(got, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
