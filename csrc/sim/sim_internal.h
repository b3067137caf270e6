/*
 * sim_internal.h - what the parts of libpyctrl_sim share: the per-thread
 * error message, the controller ops table (native C or libpyctrl), the
 * flat JSON settings parser and the result writers.  Not installed.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#ifndef PYCTRL_SIM_INTERNAL_H
#define PYCTRL_SIM_INTERNAL_H

#include <stdarg.h>
#include <signal.h>
#include <stddef.h>
#include <sys/types.h>

/* ---- error.c ---- */

/* printf-style; replaces the calling thread's message. */
#if defined(__GNUC__)
__attribute__((format(printf, 1, 2)))
#endif
void sim_set_error(const char *fmt, ...);
void sim_clear_error(void);
const char *sim_get_error(void);

/* ---- controller.c: how the run loop talks to any controller ---- */

typedef struct sim_controller_ops {
    const char *kind;   /* "native" or "python", for messages */
    /* Returns the handle or NULL with sim_set_error() called. */
    void *(*create)(const char *target, const char *settings, int nu, int ny);
    /* 0 on success; on failure the message is fetched with last_error. */
    int (*exchange)(void *h, double t, const double *u, int nu, double *y, int ny);
    const char *(*last_error)(void);
    void (*destroy)(void *h); /* NULL-safe */
} sim_controller_ops;

/* The ops for target: "native:<name>" selects C code, anything else libpyctrl. */
const sim_controller_ops *sim_controller_select(const char *target);

/* ---- native_hysteresis.c ---- */

extern const sim_controller_ops sim_native_hysteresis_ops;

/* native_hysteresis.c: the hysteresis law shared by the native controllers
 * (native:hysteresis on every input, native:dhw_reference on the tank tops):
 * settings low/high/initial parsed from flat JSON with the given defaults,
 * n independent elements.  NULL with sim_set_error on bad settings. */
typedef struct sim_hysteresis sim_hysteresis;
sim_hysteresis *sim_hysteresis_new(const char *who, const char *settings, double low, double high, int n);
void sim_hysteresis_step(sim_hysteresis *h, const double *u, double *y);
int sim_hysteresis_size(const sim_hysteresis *h);

/* ---- flatjson.c: a JSON object whose values are numbers or booleans ---- */

typedef struct sim_json_member {
    char key[64];
    double value;      /* true -> 1, false -> 0 */
    int is_bool;
} sim_json_member;

/* Parse text (NULL or "" = empty object) into at most cap members.
 * Returns the number of members, or -1 with sim_set_error() naming
 * where ("<who>: settings ...") on anything that is not flat JSON of
 * numbers/booleans. */
int sim_json_parse_flat(const char *who, const char *text, sim_json_member *out, int cap);

/* ---- writers.c ---- */

typedef struct sim_writer sim_writer;

/* Opens FILE.<pid>.tmp next to path (.csv or .mat by path's suffix) and
 * writes the header (.mat: t0 is the start time).  Returns NULL with
 * sim_set_error() if it cannot be created; path itself is not touched. */
sim_writer *sim_writer_open(const char *path, int ncols, const char *const *names,
                            const char *const *descriptions, int nparams,
                            const char *const *param_names, const char *const *param_descriptions,
                            const double *param_values, double t0);
/* One row, written through to the file (one write(2)). */
int sim_writer_row(sim_writer *w, const double *row);
/* Finalises the temporary file, fsyncs it and renames it to path; frees
 * w.  Returns 0 or -1 with sim_set_error().  NULL-safe. */
int sim_writer_close(sim_writer *w);
/* Removes the temporary file and frees w: path keeps what it held. */
void sim_writer_abort(sim_writer *w);

/* The temporary name of path for process pid: "<path>.<pid>.tmp". */
int sim_output_tmp_path(const char *path, long pid, char *out, size_t cap);
/* Finalise tmp_path (cut a partial row, fix the .mat header), fsync it and
 * rename it to path.  Async-signal-safe if t_last is NULL.  Rows, or -1. */
long sim_output_recover(const char *tmp_path, const char *path, double *t_last);
/* For the second-signal handler: finish the open writer's file from what
 * is on disk.  Async-signal-safe.  Rows, or -1 if none is open. */
long sim_writer_emergency_close(void);
/* The final path of the open writer, or NULL. */
const char *sim_writer_active_path(void);

/* ---- run.c: allowed values (ranges.h) ---- */

struct pyctrl_model;
/* -1 with sim_set_error() naming the first parameter outside its range. */
int sim_check_parameters(const struct pyctrl_model *m, const double *p);

/* ---- signals.c ---- */

/* Set by run.c around a libpyctrl exchange, read by the signal handler. */
extern volatile sig_atomic_t sim_in_python_exchange;
/* Set by the handler when it interrupted Python (run.c then discards a
 * KeyboardInterrupt that no exchange consumed). */
extern volatile sig_atomic_t sim_python_interrupted;
/* 1 if pyctrl_sim_catch_signals() was called without CHAIN: the run must
 * prepare libpyctrl's interrupt after creating a Python controller. */
int sim_signals_own_python(void);
/* run.c: forget a stop request (one that came between two runs). */
void sim_clear_stop_request(void);

/* ---- forks.c: children that a controller forks (issue 20, N2 and N7) ---- */

/* Registers (once per process) the pthread_atfork child handler that
 * gives such a child default signal dispositions and no output file. */
void sim_fork_guard_arm(void);
/* In a process other than run_pid (a controller's fork child that came
 * back from the call named by when, e.g. "in its exchange"): one line on
 * stderr, then _exit(1).  Returns in run_pid. */
void sim_leave_if_forked(pid_t run_pid, const char *controller, const char *when, double t);
/* The parts' own child handlers, called by forks.c. */
void sim_signals_after_fork(void);
void sim_writer_after_fork(void);
void sim_progress_after_fork(void);

/* ---- paths.c ---- */

/* Room for a path that sim_absolute_path makes (Linux's PATH_MAX). */
#define SIM_PATH_CAP 4096
/* path made absolute against the current directory (no other change),
 * into out; -1 with errno if it does not fit or the directory is unknown. */
int sim_absolute_path(const char *path, char *out, size_t cap);

#endif /* PYCTRL_SIM_INTERNAL_H */
