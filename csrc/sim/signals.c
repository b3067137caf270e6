/*
 * signals.c - SIGINT/SIGTERM during a run: pyctrl_sim_catch_signals().
 *
 * First signal: the run is asked to stop at its next sample
 * (pyctrl_sim_request_stop), and a Python controller busy in exchange()
 * is interrupted, so that a controller blocked in time.sleep() or a busy
 * loop does not hold the stop up:
 *   - pyctrl-sim (no chaining): libpyctrl's pyctrl_interrupt() raises
 *     KeyboardInterrupt at the controller's next bytecode; the run counts
 *     the failed exchange as the stop, not as a controller error;
 *   - a Python host (chaining, pyctrl.simulate): the handler Python had
 *     installed runs as well, which does the same for the host's code.
 * Either way this needs the controller to run in the main thread: CPython
 * handles signals there only, and only there does time.sleep() wake up
 * for them.  A signal that the kernel delivered to another thread is
 * passed on to the main thread.
 *
 * Second signal (with PYCTRL_SIM_SIGNALS_HARD_STOP), 0.2 s or more after
 * the first: for a controller stuck in C, or one that swallows
 * KeyboardInterrupt.  The output file of the run in progress is finalised
 * from what is on disk (every finished row: one write per row) and
 * renamed into place, and the process exits at once with status 130.  All
 * of it is async-signal-safe (open, pread, pwrite, ftruncate, fsync,
 * rename, write, _exit).  The 0.2 s make the copy of a signal that
 * arrives twice (from the terminal and forwarded by pyctrl-sim's
 * supervisor, or from a process-group kill) count once.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#define _POSIX_C_SOURCE 200809L

#include "pyctrl_sim.h"

#include "pyctrl.h"
#include "sim_internal.h"

#include <errno.h>
#include <pthread.h>
#include <signal.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define EXIT_INTERRUPTED 130
#define REPEAT_WINDOW_NS 200000000LL

static const int caught[] = {SIGINT, SIGTERM};
#define N_CAUGHT ((int)(sizeof caught / sizeof caught[0]))

static struct sigaction previous[N_CAUGHT];
static int installed[N_CAUGHT];
static int flags_in_force;
static pthread_t main_thread;
static volatile sig_atomic_t count;
static volatile sig_atomic_t owned;
static long long first_ns;
/* The process whose run these handlers serve: not a controller's fork child. */
static pid_t owner_pid;

volatile sig_atomic_t sim_in_python_exchange;
volatile sig_atomic_t sim_python_interrupted;

static long long now_ns(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts); /* async-signal-safe */
    return (long long)ts.tv_sec * 1000000000LL + ts.tv_nsec;
}

static void say(const char *text)
{
    ssize_t ignored = write(STDERR_FILENO, text, strlen(text));
    (void)ignored;
}

static void chain_to_previous(int slot, int sig, siginfo_t *info, void *context)
{
    const struct sigaction *p = &previous[slot];
    if (p->sa_flags & SA_SIGINFO) {
        if (p->sa_sigaction != NULL) {
            p->sa_sigaction(sig, info, context);
        }
    } else if (p->sa_handler != SIG_DFL && p->sa_handler != SIG_IGN && p->sa_handler != NULL) {
        p->sa_handler(sig);
    }
}

/* In a child that escaped the atfork handler (forks.c): what the
 * default disposition would have done, once this handler returns. */
static void act_as_default(int sig)
{
    struct sigaction dfl;
    memset(&dfl, 0, sizeof dfl);
    dfl.sa_handler = SIG_DFL;
    sigemptyset(&dfl.sa_mask);
    sigaction(sig, &dfl, NULL);
    raise(sig);
}

static void on_signal(int sig, siginfo_t *info, void *context)
{
    int saved_errno = errno;
    int slot = sig == SIGINT ? 0 : 1;
    long long t = now_ns();

    if (getpid() != owner_pid) {
        act_as_default(sig);
        errno = saved_errno;
        return;
    }
    /* CPython reacts to signals in the main thread only, and only a
     * signal handled there interrupts its sleep. */
    if (!pthread_equal(pthread_self(), main_thread)) {
        pthread_kill(main_thread, sig);
        errno = saved_errno;
        return;
    }
    if (count == 0) {
        count = 1;
        first_ns = t;
        pyctrl_sim_request_stop();
        if (!(flags_in_force & PYCTRL_SIM_SIGNALS_CHAIN) && sim_in_python_exchange) {
            sim_python_interrupted = 1;
            pyctrl_interrupt();
        }
    } else if (t - first_ns >= REPEAT_WINDOW_NS) {
        count = count + 1;
        if (flags_in_force & PYCTRL_SIM_SIGNALS_HARD_STOP) {
            const char *path = sim_writer_active_path();
            say("pyctrl-sim: second signal: stopping hard");
            if (path != NULL) {
                long rows = sim_writer_emergency_close();
                say(rows >= 0 ? "; the rows written so far are in " : "; could not finish ");
                say(path);
            }
            say("\n");
            _exit(EXIT_INTERRUPTED);
        }
    } else {
        /* The same signal twice (terminal + forwarded): already handled. */
        errno = saved_errno;
        return;
    }
    if (flags_in_force & PYCTRL_SIM_SIGNALS_CHAIN) {
        chain_to_previous(slot, sig, info, context);
    }
    errno = saved_errno;
}

int pyctrl_sim_catch_signals(int flags)
{
    int i;
    struct sigaction sa;
    if (owned) {
        return -1;
    }
    sim_fork_guard_arm();
    owner_pid = getpid();
    main_thread = pthread_self();
    flags_in_force = flags;
    count = 0;
    sim_python_interrupted = 0;
    memset(&sa, 0, sizeof sa);
    sa.sa_sigaction = on_signal;
    /* No SA_RESTART: a blocking call returns EINTR instead of stalling the stop. */
    sa.sa_flags = SA_SIGINFO;
    sigemptyset(&sa.sa_mask);
    for (i = 0; i < N_CAUGHT; i++) {
        installed[i] = 0;
        if (sigaction(caught[i], NULL, &previous[i]) != 0) {
            continue;
        }
        /* A host that ignores the signal, or (chaining) leaves it to the
         * default action, keeps it that way. */
        if (!(previous[i].sa_flags & SA_SIGINFO) && previous[i].sa_handler == SIG_IGN) {
            continue;
        }
        if ((flags & PYCTRL_SIM_SIGNALS_CHAIN) && !(previous[i].sa_flags & SA_SIGINFO) &&
            previous[i].sa_handler == SIG_DFL) {
            continue;
        }
        if (sigaction(caught[i], &sa, NULL) == 0) {
            installed[i] = 1;
        }
    }
    owned = 1;
    return 0;
}

void pyctrl_sim_release_signals(void)
{
    int i;
    if (!owned) {
        return;
    }
    for (i = 0; i < N_CAUGHT; i++) {
        if (installed[i]) {
            sigaction(caught[i], &previous[i], NULL);
            installed[i] = 0;
        }
    }
    owned = 0;
    count = 0;
    /* A signal after the run returned must not stop the next one. */
    sim_clear_stop_request();
}

int pyctrl_sim_signal_count(void)
{
    return (int)count;
}

int sim_signals_own_python(void)
{
    return owned && !(flags_in_force & PYCTRL_SIM_SIGNALS_CHAIN);
}

/* A controller's fork child (a multiprocessing worker) is not the run:
 * SIGTERM from Pool.terminate() must end it, not ask it to stop a run or
 * raise KeyboardInterrupt in it, and a second signal must not finish the
 * parent's output file from it.  The host's own handlers (Python's,
 * chained to) are not put back either: they belong to the run as well. */
void sim_signals_after_fork(void)
{
    int i;
    struct sigaction dfl;
    if (!owned) {
        return;
    }
    memset(&dfl, 0, sizeof dfl);
    dfl.sa_handler = SIG_DFL;
    sigemptyset(&dfl.sa_mask);
    for (i = 0; i < N_CAUGHT; i++) {
        if (installed[i]) {
            sigaction(caught[i], &dfl, NULL);
            installed[i] = 0;
        }
    }
    owned = 0;
    count = 0;
    sim_in_python_exchange = 0;
    sim_python_interrupted = 0;
}
