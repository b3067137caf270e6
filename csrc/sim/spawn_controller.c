/*
 * spawn_controller.c - "spawn:<target>", the coupling benchmark's method 3
 * (issue #4): a Python controller called the way the Modelica Buildings
 * library's external C function did it in 2015, with a NEW interpreter
 * process for every exchange and the controller's state kept in a file
 * between calls.  It exists to be measured against libpyctrl, which keeps
 * one interpreter and the controller object in memory.
 *
 * Each exchange runs (posix_spawnp, no shell):
 *
 *   PYTHON -m pyctrl.bench.onecall STATEFILE TARGET SETTINGS ny t u[0] .. u[nu-1]
 *
 * onecall restores the controller from STATEFILE (a pickle; the first call
 * constructs TARGET with SETTINGS), calls exchange(t, u), saves the object
 * back and prints the ny outputs on its standard output, which is read
 * here through a pipe.  The child's standard error goes to a file so that
 * a failing call can be reported with the Python traceback.
 *
 * PYTHON is $PYCTRL_SPAWN_PYTHON, else $PYCTRL_PYTHON (the interpreter
 * pyctrl's tools point libpyctrl at), else "python3" on the PATH.  The
 * child inherits the environment (PYTHONPATH included).  STATEFILE and the
 * stderr file live in a fresh temporary folder ($TMPDIR or /tmp) that
 * destroy() removes.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#define _POSIX_C_SOURCE 200809L

#include "sim_internal.h"

#include <errno.h>
#include <fcntl.h>
#include <math.h>
#include <spawn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <sys/wait.h>
#include <unistd.h>

#define WHO "spawn controller"
#define PREFIX "spawn:"
/* Characters for one %.17g number and its terminator. */
#define NUMBER_CHARS 32
/* How much of the child's stderr goes into an error message. */
#define STDERR_TAIL 2000

extern char **environ;

typedef struct spawn_ctl {
    int nu;
    int ny;
    char *python;
    char *target;
    char *settings;
    char dir[4096];
    char state_path[4096 + 32];
    char stderr_path[4096 + 32];
    char **argv;       /* python -m pyctrl.bench.onecall STATE TARGET SETTINGS ny t u... NULL */
    char ny_text[16];
    char *numbers;     /* (1 + nu) * NUMBER_CHARS: the texts argv[7..] (t, u) point into */
    char *out;         /* the child's stdout */
    size_t out_cap;
} spawn_ctl;

static char *copy_text(const char *s)
{
    size_t n = strlen(s) + 1;
    char *c = malloc(n);
    if (c != NULL) {
        memcpy(c, s, n);
    }
    return c;
}

static void spawn_destroy(void *p)
{
    spawn_ctl *c = p;
    if (c == NULL) {
        return;
    }
    if (c->dir[0] != '\0') {
        /* Only the two files this controller names can be there (onecall
         * writes STATEFILE through STATEFILE.tmp and a rename). */
        char tmp[sizeof c->state_path + 8];
        snprintf(tmp, sizeof tmp, "%s.tmp", c->state_path);
        unlink(tmp);
        unlink(c->state_path);
        unlink(c->stderr_path);
        rmdir(c->dir);
    }
    free(c->python);
    free(c->target);
    free(c->settings);
    free(c->argv);
    free(c->numbers);
    free(c->out);
    free(c);
}

static const char *choose_python(void)
{
    const char *names[] = {"PYCTRL_SPAWN_PYTHON", "PYCTRL_PYTHON"};
    size_t i;
    for (i = 0; i < sizeof names / sizeof names[0]; i++) {
        const char *v = getenv(names[i]);
        if (v != NULL && v[0] != '\0') {
            return v;
        }
    }
    return "python3";
}

static void *spawn_create(const char *target, const char *settings, int nu, int ny)
{
    spawn_ctl *c = NULL;
    const char *tmpdir = getenv("TMPDIR");
    int i, n;

    if (strncmp(target, PREFIX, strlen(PREFIX)) != 0 || target[strlen(PREFIX)] == '\0') {
        sim_set_error(WHO ": target must be \"spawn:<python target>\", got \"%s\"", target);
        return NULL;
    }
    if (nu < 0 || ny < 1) {
        sim_set_error(WHO " \"%s\": needs nu >= 0 and ny >= 1, got nu=%d ny=%d", target, nu, ny);
        return NULL;
    }
    c = calloc(1, sizeof *c);
    if (c == NULL) {
        sim_set_error(WHO " \"%s\": out of memory", target);
        return NULL;
    }
    c->nu = nu;
    c->ny = ny;
    c->python = copy_text(choose_python());
    c->target = copy_text(target + strlen(PREFIX));
    c->settings = copy_text(settings != NULL && settings[0] != '\0' ? settings : "{}");
    c->argv = calloc((size_t)nu + 9, sizeof *c->argv);
    c->numbers = malloc(((size_t)nu + 1) * NUMBER_CHARS);
    /* ny numbers of up to ~25 characters each, plus slack for a newline. */
    c->out_cap = (size_t)ny * 64 + 256;
    c->out = malloc(c->out_cap);
    if (c->python == NULL || c->target == NULL || c->settings == NULL || c->argv == NULL || c->numbers == NULL ||
        c->out == NULL) {
        sim_set_error(WHO " \"%s\": out of memory", target);
        goto fail;
    }
    if (tmpdir == NULL || tmpdir[0] == '\0') {
        tmpdir = "/tmp";
    }
    n = snprintf(c->dir, sizeof c->dir, "%s/pyctrl-spawn-XXXXXX", tmpdir);
    if (n < 0 || (size_t)n >= sizeof c->dir) {
        sim_set_error(WHO " \"%s\": TMPDIR is too long: %s", target, tmpdir);
        c->dir[0] = '\0';
        goto fail;
    }
    if (mkdtemp(c->dir) == NULL) {
        sim_set_error(WHO " \"%s\": cannot create a temporary folder %s: %s", target, c->dir, strerror(errno));
        c->dir[0] = '\0';
        goto fail;
    }
    snprintf(c->state_path, sizeof c->state_path, "%s/state.pickle", c->dir);
    snprintf(c->stderr_path, sizeof c->stderr_path, "%s/stderr.txt", c->dir);

    c->argv[0] = c->python;
    c->argv[1] = "-m";
    c->argv[2] = "pyctrl.bench.onecall";
    c->argv[3] = c->state_path;
    c->argv[4] = c->target;
    c->argv[5] = c->settings;
    snprintf(c->ny_text, sizeof c->ny_text, "%d", ny);
    c->argv[6] = c->ny_text;
    for (i = 0; i <= nu; i++) {
        c->argv[7 + i] = c->numbers + (size_t)i * NUMBER_CHARS;
    }
    c->argv[8 + nu] = NULL;
    return c;

fail:
    spawn_destroy(c);
    return NULL;
}

/* The last STDERR_TAIL bytes of the child's stderr, for a message. */
static void read_stderr_tail(const spawn_ctl *c, char *buf, size_t cap)
{
    FILE *f = fopen(c->stderr_path, "rb");
    size_t got = 0;
    long size;
    buf[0] = '\0';
    if (f == NULL) {
        return;
    }
    if (fseek(f, 0, SEEK_END) == 0 && (size = ftell(f)) > 0) {
        long from = size > (long)(cap - 1) ? size - (long)(cap - 1) : 0;
        if (fseek(f, from, SEEK_SET) == 0) {
            got = fread(buf, 1, cap - 1, f);
        }
    }
    buf[got] = '\0';
    fclose(f);
}

static int spawn_exchange(void *p, double t, const double *u, int nu, double *y, int ny)
{
    spawn_ctl *c = p;
    posix_spawn_file_actions_t actions;
    int have_actions = 0;
    int fds[2] = {-1, -1};
    pid_t pid = -1;
    size_t used = 0;
    int status = 0, rc = -1, i, err;
    char *s, *end;

    if (nu != c->nu || ny != c->ny) {
        sim_set_error(WHO " \"%s\": exchange with nu=%d ny=%d, created with nu=%d ny=%d", c->target, nu, ny,
                      c->nu, c->ny);
        return -1;
    }
    snprintf(c->argv[7], NUMBER_CHARS, "%.17g", t);
    for (i = 0; i < nu; i++) {
        snprintf(c->argv[8 + i], NUMBER_CHARS, "%.17g", u[i]);
    }
    if (pipe(fds) != 0) {
        sim_set_error(WHO " \"%s\" at t=%.17g: pipe() failed: %s", c->target, t, strerror(errno));
        goto cleanup;
    }
    /* The read end must not leak into later children (one pipe per call). */
    fcntl(fds[0], F_SETFD, FD_CLOEXEC);
    err = posix_spawn_file_actions_init(&actions);
    if (err != 0) {
        sim_set_error(WHO " \"%s\": posix_spawn_file_actions_init failed: %s", c->target, strerror(err));
        goto cleanup;
    }
    have_actions = 1;
    if ((err = posix_spawn_file_actions_adddup2(&actions, fds[1], STDOUT_FILENO)) != 0 ||
        (err = posix_spawn_file_actions_addclose(&actions, fds[1])) != 0 ||
        (err = posix_spawn_file_actions_addopen(&actions, STDERR_FILENO, c->stderr_path,
                                                O_WRONLY | O_CREAT | O_TRUNC, 0600)) != 0) {
        sim_set_error(WHO " \"%s\": posix_spawn_file_actions failed: %s", c->target, strerror(err));
        goto cleanup;
    }
    err = posix_spawnp(&pid, c->python, &actions, NULL, c->argv, environ);
    if (err != 0) {
        pid = -1;
        sim_set_error(WHO " \"%s\" at t=%.17g: cannot start %s: %s (set PYCTRL_SPAWN_PYTHON or PYCTRL_PYTHON)",
                      c->target, t, c->python, strerror(err));
        goto cleanup;
    }
    close(fds[1]);
    fds[1] = -1;
    /* Read to end of file; a reply longer than out_cap is an error, not a
     * truncation, but the pipe is still drained so the child can exit. */
    for (;;) {
        char sink[256];
        ssize_t r;
        if (used + 1 < c->out_cap) {
            r = read(fds[0], c->out + used, c->out_cap - 1 - used);
        } else {
            r = read(fds[0], sink, sizeof sink);
            if (r > 0) {
                used = c->out_cap; /* mark overflow */
            }
        }
        if (r == 0) {
            break;
        }
        if (r < 0) {
            if (errno == EINTR) {
                continue;
            }
            sim_set_error(WHO " \"%s\" at t=%.17g: reading the reply failed: %s", c->target, t, strerror(errno));
            goto cleanup;
        }
        if (used < c->out_cap) {
            used += (size_t)r;
        }
    }
    while (waitpid(pid, &status, 0) < 0) {
        if (errno != EINTR) {
            sim_set_error(WHO " \"%s\" at t=%.17g: waitpid failed: %s", c->target, t, strerror(errno));
            pid = -1;
            goto cleanup;
        }
    }
    pid = -1;
    if (!WIFEXITED(status) || WEXITSTATUS(status) != 0) {
        char tail[STDERR_TAIL + 1];
        read_stderr_tail(c, tail, sizeof tail);
        if (WIFEXITED(status)) {
            sim_set_error(WHO " \"%s\" at t=%.17g: %s -m pyctrl.bench.onecall exited with status %d:\n%s",
                          c->target, t, c->python, WEXITSTATUS(status), tail);
        } else {
            sim_set_error(WHO " \"%s\" at t=%.17g: %s -m pyctrl.bench.onecall killed by signal %d:\n%s",
                          c->target, t, c->python, WIFSIGNALED(status) ? WTERMSIG(status) : -1, tail);
        }
        goto cleanup;
    }
    if (used >= c->out_cap) {
        sim_set_error(WHO " \"%s\" at t=%.17g: reply longer than %zu bytes for %d outputs", c->target, t,
                      c->out_cap, ny);
        goto cleanup;
    }
    c->out[used] = '\0';
    s = c->out;
    for (i = 0; i < ny; i++) {
        errno = 0;
        y[i] = strtod(s, &end);
        if (end == s || errno == ERANGE || !isfinite(y[i])) {
            sim_set_error(WHO " \"%s\" at t=%.17g: output %d is not a finite number in the reply \"%s\"",
                          c->target, t, i, c->out);
            goto cleanup;
        }
        s = end;
    }
    while (*s == ' ' || *s == '\n' || *s == '\t' || *s == '\r') {
        s++;
    }
    if (*s != '\0') {
        sim_set_error(WHO " \"%s\" at t=%.17g: reply has more than %d numbers: \"%s\"", c->target, t, ny, c->out);
        goto cleanup;
    }
    rc = 0;

cleanup:
    if (have_actions) {
        posix_spawn_file_actions_destroy(&actions);
    }
    if (fds[0] >= 0) {
        close(fds[0]);
    }
    if (fds[1] >= 0) {
        close(fds[1]);
    }
    if (pid > 0) {
        /* Started but not reaped (a read error): do not leave a zombie. */
        while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
        }
    }
    return rc;
}

/* run.c formats its own message from last_error() with sim_set_error(),
 * which writes the very buffer sim_get_error() returns; hand it a copy so
 * the message (and the traceback in it) survives that. */
static const char *spawn_last_error(void)
{
    static __thread char copy[STDERR_TAIL + 1024];
    snprintf(copy, sizeof copy, "%s", sim_get_error());
    return copy;
}

const sim_controller_ops sim_spawn_controller_ops = {
    "spawn",
    spawn_create,
    spawn_exchange,
    spawn_last_error,
    spawn_destroy,
};
