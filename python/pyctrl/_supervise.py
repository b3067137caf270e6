# SPDX-License-Identifier: BSD-3-Clause
"""``pyctrl simulate``'s run in a child process that this one watches, as pyctrl-sim does (csrc/sim/main.c).

A Python controller runs inside the process that runs the simulation, so its ``os._exit(0)`` or a
segfault in its extension ends that process: unwatched, the command then exits 0 (or 139) saying
nothing, with the previous result still in place and a temporary file beside it.  Here the run goes
on in a forked child.  The child reports what it is doing (the phase and the simulation time) into
a page of shared memory, through the harness' ``pyctrl_sim_set_progress``.  When the child ends
before the run has returned, this process names the controller, how the process ended and when,
and finishes the output from the rows already on disk (``pyctrl_sim_recover_output``), so that a
stale result never looks current.

Signals: SIGINT and SIGTERM are passed on to the child, which stops as the unsupervised command
does (the first at the next sample, a second at once); a third, or a child still running 5 s after
the second, is killed.  If this process is killed, the child gets SIGTERM, a second one 5 s later and
then SIGKILL (:func:`_die_with_parent`).
"""
import mmap
import os
import signal
import sys

# Phases of a run (csrc/include/pyctrl_sim.h, PYCTRL_SIM_PHASE_*), and how a message says them.
_PHASES = {1: ("while setting up the model", False), 2: ("while creating the controller", False),
           3: ("while integrating to", True), 4: ("during the exchange at", True),
           5: ("while writing the results and closing the controller", False),
           6: ("after the run had finished", False)}
_DONE = 6
_EXIT_FAILED = 1
_EXIT_INTERRUPTED = 130


def _where(progress) -> str:
    what, at = _PHASES.get(progress.phase, ("before the run started", False))
    return f"{what} t={progress.time:.17g} s" if at else f"{what} (t={progress.time:.17g} s)"


#: Seconds between the first and the second SIGTERM an orphaned run gets (PYCTRL_SIM_ORPHAN_GRACE_S).
ORPHAN_GRACE_S = 5.0


def _die_with_parent(lib, parent: int) -> None:
    """No orphan goes on writing after a kill -9 of this process, even under a controller that ignores
    SIGTERM: libpyctrl_sim's watcher thread (csrc/sim/orphan.c) sends SIGTERM (PR_SET_PDEATHSIG), a
    second one ORPHAN_GRACE_S later (the hard stop, which finishes the output), then SIGKILL."""
    if lib.pyctrl_sim_die_with_parent(parent, ORPHAN_GRACE_S, 1) == 1:
        os._exit(_EXIT_INTERRUPTED)


def supervised(run, *, model: str, controller: str, output) -> int:
    """Call ``run()`` (which returns an exit status) in a forked child; return what the command returns."""
    from .simulate import _load

    ffi, lib = _load()
    page = mmap.mmap(-1, mmap.PAGESIZE, flags=mmap.MAP_SHARED)
    view = ffi.from_buffer(page)  # held with the page for as long as the run reports into it
    progress = ffi.cast("pyctrl_sim_progress *", view)
    parent = os.getpid()
    sys.stdout.flush()
    sys.stderr.flush()
    mask = {signal.SIGINT, signal.SIGTERM}
    old_mask = signal.pthread_sigmask(signal.SIG_BLOCK, mask)  # until each side has its handlers
    pid = os.fork()
    if pid == 0:
        status = _EXIT_FAILED
        try:
            _die_with_parent(lib, parent)
            lib.pyctrl_sim_set_progress(progress)
            signal.pthread_sigmask(signal.SIG_SETMASK, old_mask)
            status = run()
        except SystemExit as e:
            status = e.code if isinstance(e.code, int) else _EXIT_FAILED
        except BaseException:  # noqa: B036 - the child must end here, never return into the caller
            import traceback

            traceback.print_exc()
        finally:
            try:
                sys.stdout.flush()
                sys.stderr.flush()
            finally:
                os._exit(status)
    signals = 0

    def forward(signum, frame):
        nonlocal signals
        if signum == signal.SIGALRM:
            os.kill(pid, signal.SIGKILL)  # still running 5 s after the second signal
            return
        signals += 1
        if signals >= 3:
            os.kill(pid, signal.SIGKILL)
            return
        os.kill(pid, signum)
        if signals == 2:
            signal.alarm(5)

    previous = {}
    for sig in (signal.SIGINT, signal.SIGTERM):
        if signal.getsignal(sig) is not signal.SIG_IGN:  # a background job's ignored SIGINT stays ignored
            previous[sig] = signal.signal(sig, forward)
    previous[signal.SIGALRM] = signal.signal(signal.SIGALRM, forward)
    signal.pthread_sigmask(signal.SIG_SETMASK, old_mask)
    try:
        while True:
            try:
                _, status = os.waitpid(pid, 0)
                break
            except ChildProcessError:
                status = 0
                break
            except InterruptedError:
                continue
    finally:
        signal.alarm(0)
        for sig, handler in previous.items():
            signal.signal(sig, handler)
    phase = progress.phase
    where = _where(progress)
    if os.WIFEXITED(status) and phase == _DONE:
        return os.WEXITSTATUS(status)  # the run returned, and the child said why itself
    if signals >= 2 or (signals and os.WIFEXITED(status) and os.WEXITSTATUS(status) == _EXIT_INTERRUPTED):
        print(f"pyctrl simulate: stopped hard on a second signal, {where}", file=sys.stderr)
        _report_output(ffi, lib, output, pid, progress)
        return _EXIT_INTERRUPTED
    if os.WIFSIGNALED(status):
        sig = os.WTERMSIG(status)
        print(f"pyctrl simulate: the run of model {model} under controller {controller} was killed by signal "
              f"{sig} ({signal.strsignal(sig)}) {where}", file=sys.stderr)
    else:
        print(f"pyctrl simulate: controller {controller} ended the process (exit status {os.WEXITSTATUS(status)}, "
              f"e.g. os._exit() or exit()) {where}, before the run of model {model} finished", file=sys.stderr)
    _report_output(ffi, lib, output, pid, progress)
    return _EXIT_FAILED


def _report_output(ffi, lib, output, pid, progress):
    """Finish what the dead child wrote, and say what the file holds."""
    if not output:
        return
    t_last = ffi.new("double *", float("nan"))
    rows = lib.pyctrl_sim_recover_output(os.fspath(output).encode(), pid, t_last)
    if rows < 0:  # finished by the child itself (a second signal), or never started
        if progress.rows > 0:
            print(f"pyctrl simulate: {output} holds the {progress.rows} rows up to t={progress.last_row_time:.17g} s",
                  file=sys.stderr)
        return
    if rows > 0 and t_last[0] == t_last[0]:
        print(f"pyctrl simulate: {output} holds the {rows} rows up to t={t_last[0]:.17g} s", file=sys.stderr)
    else:
        print(f"pyctrl simulate: {output} holds no rows", file=sys.stderr)
