/*
 * forks.c - processes that a controller forks during a run.
 *
 * A Python controller may fork (multiprocessing's fork start method, or
 * os.fork()).  The child is a copy of the run: it would inherit the
 * SIGINT/SIGTERM handlers, which then stop "the run" in the child, raise
 * KeyboardInterrupt in a pool worker at a random bytecode, or finish the
 * parent's output file on a second signal (issue 20, N2); and a child
 * that returns from the controller would go on integrating and writing
 * rows into the parent's file (N7).  So:
 *   - a pthread_atfork child handler gives every such child the default
 *     dispositions and forgets the output file and the shared progress
 *     page (sim_fork_guard_arm registers it, once per process);
 *   - the run checks its pid after each call into the controller and
 *     ends a child that came back (sim_leave_if_forked).
 * Each part that acts on the run's behalf (handlers, the writer) also
 * checks the pid it belongs to, for a child that bypassed pthread_atfork
 * (a raw clone() or syscall(SYS_fork)).
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#define _POSIX_C_SOURCE 200809L

#include "sim_internal.h"

#include <pthread.h>
#include <stdio.h>
#include <unistd.h>

#define EXIT_FORKED_CHILD 1

static pthread_once_t registered = PTHREAD_ONCE_INIT;

static void in_child(void)
{
    sim_signals_after_fork();
    sim_writer_after_fork();
    sim_progress_after_fork();
}

static void register_child_handler(void)
{
    /* Failure (ENOMEM) leaves only the pid checks, which still hold. */
    (void)pthread_atfork(NULL, NULL, in_child);
}

void sim_fork_guard_arm(void)
{
    pthread_once(&registered, register_child_handler);
}

void sim_leave_if_forked(pid_t run_pid, const char *controller, const char *when, double t)
{
    char line[1024];
    int n;
    ssize_t ignored;
    if (getpid() == run_pid) {
        return;
    }
    n = snprintf(line, sizeof line,
                 "pyctrl-sim: a process that controller %s forked %s (t=%.17g s) returned into the simulation; "
                 "it is ended here, the run goes on in process %ld\n",
                 controller, when, t, (long)run_pid);
    if (n > 0) {
        ignored = write(STDERR_FILENO, line, (size_t)n < sizeof line ? (size_t)n : sizeof line - 1);
        (void)ignored;
    }
    /* _exit: no stdio buffers (copies of the parent's), no handlers, no files finished. */
    _exit(EXIT_FORKED_CHILD);
}
