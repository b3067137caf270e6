# SPDX-License-Identifier: BSD-3-Clause
"""The signal tests pass when the test run is a background job (issue 25).

POSIX has a shell without job control start an asynchronous command (``cmd &`` in a script,
``bash tools/test.sh &`` from one) with SIGINT and SIGQUIT ignored, and children inherit that.
pyctrl-sim and ``pyctrl simulate`` rightly keep an ignored SIGINT ignored, so the tests that
send SIGINT to a run failed there (8 of them) while passing in the foreground.  They now give
their children the default dispositions (tests/children.py); this runs them from such a job.
"""
import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

TESTS = Path(__file__).resolve().parent

#: The tests that signal a child run (SIGINT above all), by file and -k expression.
SIGNAL_TESTS = [
    ("test_sim_reliability.py", "signal or ctrl_c or sigterm"),
    ("test_sim_cli.py", "test_signal_stops_cleanly"),
    ("test_reliability_tools.py", "test_ctrl_c_stops_simulate_cleanly"),
]

PROBE = "import signal; h = signal.getsignal(signal.SIGINT); print('SIGINT in the job:', getattr(h, 'name', h))"


@pytest.mark.skipif(sys.platform == "win32", reason="POSIX shells and signals")
def test_the_signal_tests_pass_from_a_background_job_with_sigint_ignored(tmp_path):
    selected = " or ".join(f"({k})" for _, k in SIGNAL_TESTS)
    files = " ".join(str(TESTS / f) for f, _ in SIGNAL_TESTS)
    py = sys.executable
    # bash -c without job control: the '&' job has SIGINT ignored; the probe shows it is.
    # (Each command its own job: a { ...; } group's subshell would give its commands SIGINT back.)
    job = (f"'{py}' -c \"{PROBE}\" & wait $!; "
           f"'{py}' -m pytest -q -p no:cacheprovider {files} -k '{selected}' & wait $!")
    p = subprocess.run(["bash", "-c", job], cwd=tmp_path, capture_output=True, text=True, timeout=900,
                       env=dict(os.environ))
    out = p.stdout + p.stderr
    assert "SIGINT in the job: SIG_IGN" in out, "the job did not have SIGINT ignored: the test tests nothing\n" + out
    assert p.returncode == 0, out[-6000:]
    passed = re.search(r"(\d+) passed", out)
    assert passed and int(passed.group(1)) >= 8, out[-3000:]
    assert " skipped" not in out.splitlines()[-1], out[-3000:]
