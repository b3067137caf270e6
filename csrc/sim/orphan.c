/*
 * orphan.c - a supervised run that outlives its supervisor ends:
 * pyctrl_sim_die_with_parent().
 *
 * pyctrl-sim (main.c), `pyctrl simulate` (python/pyctrl/_supervise.py)
 * and the sweep's workers run the simulation in a child of the process
 * the user knows.  When that process is killed with SIGKILL, nothing in
 * it can stop the child.  Linux's PR_SET_PDEATHSIG sends one signal, and
 * a single SIGTERM is only the polite first signal of a run (stop at the
 * next sample): a controller that swallows its KeyboardInterrupt, ignores
 * SIGTERM or is stuck in C would go on for as long as the run lasts.
 *
 * So a thread of the child, with every signal blocked (it needs no GIL
 * and no handler of the controller's), polls the parent pid every 0.1 s.
 * Once the parent is gone it
 *   1. sends SIGTERM, unless PR_SET_PDEATHSIG already did (the polite
 *      stop at the next sample; asked for with `pdeathsig`, which is
 *      right only when the thread that forked this process lives as long
 *      as its process: the kernel sends it when that thread ends);
 *   2. after grace_s, SIGTERM again: the run's second signal, which
 *      finishes the output file from the rows on disk and exits 130;
 *   3. after one more second, SIGKILL.
 * A process signal is delivered to a thread that does not block it, so
 * steps 1-2 reach the run's own handlers (signals.c) in the main thread.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
/* nanosleep, pthread_sigmask, kill are POSIX, not C99; prctl is Linux's. */
#define _POSIX_C_SOURCE 200809L
#define _DEFAULT_SOURCE

#include "pyctrl_sim.h"

#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <time.h>
#include <unistd.h>
#ifdef __linux__
#include <sys/prctl.h>
#endif

#define POLL_NS 100000000L
#define KILL_AFTER_HARD_STOP_S 1.0

typedef struct watch {
    pid_t parent;
    double grace_s;
    int pdeathsig_set;
} watch;

static void sleep_seconds(double s)
{
    struct timespec ts;
    if (!(s > 0.0)) {
        return;
    }
    ts.tv_sec = (time_t)s;
    ts.tv_nsec = (long)((s - (double)ts.tv_sec) * 1e9);
    while (nanosleep(&ts, &ts) != 0 && errno == EINTR) {
    }
}

/* One watcher per process (static: nothing to free, nothing for a leak checker). */
static watch the_watch;
static pid_t watching_pid; /* the process whose thread it is: a fork child has none */

static void *watch_parent(void *arg)
{
    watch w = *(const watch *)arg;
    struct timespec poll_ts;
    while (getppid() == w.parent) {
        poll_ts.tv_sec = 0;
        poll_ts.tv_nsec = POLL_NS;
        nanosleep(&poll_ts, NULL);
    }
    if (!w.pdeathsig_set) {
        kill(getpid(), SIGTERM);
    }
    sleep_seconds(w.grace_s);
    kill(getpid(), SIGTERM);
    sleep_seconds(KILL_AFTER_HARD_STOP_S);
    kill(getpid(), SIGKILL);
    return NULL;
}

int pyctrl_sim_die_with_parent(long parent, double grace_s, int pdeathsig)
{
    pthread_t thread;
    pthread_attr_t attr;
    sigset_t all, old;
    int pdeathsig_set = 0, rc;

    if (!isfinite(grace_s) || grace_s < 0.0) {
        grace_s = PYCTRL_SIM_ORPHAN_GRACE_S;
    }
#ifdef __linux__
    if (pdeathsig) {
        pdeathsig_set = prctl(PR_SET_PDEATHSIG, SIGTERM) == 0;
    }
#else
    (void)pdeathsig;
#endif
    /* After prctl: a parent that died before it is seen here. */
    if ((long)getppid() != parent) {
        return 1;
    }
    if (watching_pid == getpid()) {
        return 0; /* a second call in this process: its watcher goes on */
    }
    the_watch.parent = (pid_t)parent;
    the_watch.grace_s = grace_s;
    the_watch.pdeathsig_set = pdeathsig_set;
    if (pthread_attr_init(&attr) != 0) {
        return -1;
    }
    pthread_attr_setdetachstate(&attr, PTHREAD_CREATE_DETACHED);
    /* The thread inherits this mask: every signal goes to the other threads. */
    sigfillset(&all);
    pthread_sigmask(SIG_SETMASK, &all, &old);
    rc = pthread_create(&thread, &attr, watch_parent, &the_watch);
    pthread_sigmask(SIG_SETMASK, &old, NULL);
    pthread_attr_destroy(&attr);
    if (rc != 0) {
        return -1;
    }
    watching_pid = getpid();
    return 0;
}
