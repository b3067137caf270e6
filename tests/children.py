# SPDX-License-Identifier: BSD-3-Clause
"""Child processes for tests that depend on how their children take signals.

A test run started as a background job (``bash tools/test.sh &``, or any ``cmd &`` in a script
without job control) has SIGINT and SIGQUIT ignored, as POSIX has it, and every child inherits
that.  pyctrl-sim and ``pyctrl simulate`` rightly keep an ignored SIGINT ignored, so a test that
sends SIGINT to its child, or expects the default action of SIGTERM, gives its children the
default dispositions first: ``preexec_fn=default_signals``, or :func:`popen` / :func:`run`.
"""
import signal
import subprocess

#: The signals whose default action the tests rely on in their children.
DEFAULTED = (signal.SIGINT, signal.SIGTERM, signal.SIGQUIT)


def default_signals():
    """In the child, before exec: SIG_DFL for every signal of DEFAULTED, and none blocked."""
    for sig in DEFAULTED:
        signal.signal(sig, signal.SIG_DFL)
    signal.pthread_sigmask(signal.SIG_UNBLOCK, DEFAULTED)


def popen(cmd, **kwargs):
    """subprocess.Popen with the default dispositions of DEFAULTED in the child."""
    return subprocess.Popen(cmd, preexec_fn=default_signals, **kwargs)


def run(cmd, **kwargs):
    """subprocess.run with the default dispositions of DEFAULTED in the child."""
    return subprocess.run(cmd, preexec_fn=default_signals, **kwargs)
