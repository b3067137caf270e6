/*
 * pyctrl_sim.h - public C API of libpyctrl_sim: integrate a built-in plant
 * model with SUNDIALS CVODE and call a controller at every sample instant,
 * the way Modelica-generated code does (pyctrl_new at initialisation,
 * pyctrl_exchange at each sample, pyctrl_free at the end).
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#ifndef PYCTRL_SIM_H
#define PYCTRL_SIM_H

#ifdef __cplusplus
extern "C" {
#endif

#if defined(_WIN32)
#  if defined(PYCTRL_SIM_BUILDING)
#    define PYCTRL_SIM_API __declspec(dllexport)
#  else
#    define PYCTRL_SIM_API __declspec(dllimport)
#  endif
#else
#  define PYCTRL_SIM_API __attribute__((visibility("default")))
#endif

/* Return codes of pyctrl_sim_run() (0 is success). */
#define PYCTRL_SIM_OK 0
#define PYCTRL_SIM_EFAIL 1        /* the run failed: controller or solver error */
#define PYCTRL_SIM_EINVAL 2       /* bad argument, detected before the run started */
#define PYCTRL_SIM_ESTOPPED 3     /* stopped by pyctrl_sim_request_stop(); results are complete up to then */

/** The rows computed by one run: time, states, outputs, inputs (by name). */
typedef struct pyctrl_sim_result pyctrl_sim_result;

/**
 * Simulate model from start_time to stop_time, calling controller every
 * period seconds starting at start_time (while t <= stop_time).
 *
 * @param model      registered model name, e.g. "room"
 * @param controller "native:hysteresis", or a pyctrl_new() target
 *                   ("package.module:Name" or a registered name)
 * @param settings   JSON object text for the controller; NULL or "" for none
 * @param rtol       relative tolerance of CVODE (> 0); atol is 1e-8
 * @param params     model parameter overrides "name=value,name=value" or NULL/""
 * @param output     result file path (.csv or .mat) or NULL/"" for none
 * @param result     receives the rows computed so far, even on failure after
 *                   the run started (else NULL); free with pyctrl_sim_result_free()
 * @return 0 on success, non-zero (PYCTRL_SIM_E*) on failure with
 *         pyctrl_sim_last_error() set.
 *
 * Rows: one per sample instant (after the exchange, i.e. post-event values)
 * plus the stop time if it is not a sample instant.
 */
PYCTRL_SIM_API int pyctrl_sim_run(const char *model, const char *controller, const char *settings,
                                  double start_time, double stop_time, double period, double rtol,
                                  const char *params, const char *output, pyctrl_sim_result **result);

/**
 * pyctrl_sim_run() that can continue from and save a state file (text,
 * "name = value" per line: time, states, inputs, parameters, string
 * parameters; see csrc/sim/state_file.h), so that a chain of one-step runs
 * in separate processes continues one trajectory.
 *
 * @param initial_state  file to start from, or NULL/"": its time is the
 *                       start time (start_time must then be NAN or equal),
 *                       its states replace initial_state(), its inputs and
 *                       parameters the defaults (params still override)
 * @param final_state    file to write at the end of a successful run, or
 *                       NULL/"" (may be the same path as initial_state)
 *
 * controller "none" makes no exchange: the inputs are held.  Models with a
 * discrete part cannot be saved yet (PYCTRL_SIM_EINVAL).
 */
PYCTRL_SIM_API int pyctrl_sim_run_state(const char *model, const char *controller, const char *settings,
                                        double start_time, double stop_time, double period, double rtol,
                                        const char *params, const char *output, const char *initial_state,
                                        const char *final_state, pyctrl_sim_result **result);

/**
 * pyctrl_sim_run_state() that keeps only some columns in the in-memory
 * result: what a long run needs, since every row of every column of the
 * neighbourhood (956) is 11 MB per simulated day.  The output file, if
 * any, still gets every column.
 *
 * @param columns  comma-separated column names to keep, in the result's
 *                 order ("time" is always kept, first); NULL or "" keeps
 *                 all.  A name the model's result does not have is
 *                 PYCTRL_SIM_EINVAL, before anything runs.
 */
PYCTRL_SIM_API int pyctrl_sim_run_columns(const char *model, const char *controller, const char *settings,
                                          double start_time, double stop_time, double period, double rtol,
                                          const char *params, const char *output, const char *initial_state,
                                          const char *final_state, const char *columns,
                                          pyctrl_sim_result **result);

PYCTRL_SIM_API int pyctrl_sim_result_rows(const pyctrl_sim_result *r);
PYCTRL_SIM_API int pyctrl_sim_result_cols(const pyctrl_sim_result *r);
/** Name of column col (0 is "time"), or NULL if out of range. */
PYCTRL_SIM_API const char *pyctrl_sim_result_name(const pyctrl_sim_result *r, int col);
/** Row-major rows x cols values. */
PYCTRL_SIM_API const double *pyctrl_sim_result_data(const pyctrl_sim_result *r);
/** NULL-safe. */
PYCTRL_SIM_API void pyctrl_sim_result_free(pyctrl_sim_result *r);

/**
 * Solver and controller counters of the run that produced r: CVODE steps,
 * right-hand-side evaluations, and controller exchanges.  Any pointer may be
 * NULL.  Returns 0, or -1 if r is NULL.
 */
PYCTRL_SIM_API int pyctrl_sim_result_stats(const pyctrl_sim_result *r, long *steps, long *rhs_evals,
                                           long *exchanges);

/**
 * One counter of the run that produced r, by name: "steps", "rhs_evals",
 * "exchanges" (as pyctrl_sim_result_stats), "rejected_steps" (steps the
 * error test or the Newton iteration refused) and "events" (the
 * discontinuities the integrator was told of: model instants that changed
 * something, controller samples that changed an input).  Returns 0, or -1
 * if r is NULL or there is no counter by that name.
 */
PYCTRL_SIM_API int pyctrl_sim_result_counter(const pyctrl_sim_result *r, const char *name, long *value);

/** The integrator the run used, "cvode" or "blocks"; "" if r is NULL. */
PYCTRL_SIM_API const char *pyctrl_sim_result_integrator(const pyctrl_sim_result *r);

/**
 * The integrator of the runs this process starts from now on: "auto" (the
 * default; "blocks" for a model whose states split into independent
 * blocks, as the neighbourhood's dwellings, else "cvode"), "cvode" (CVODE
 * over all states) or "blocks" (each block on its own, explicit
 * Dormand-Prince 5(4); refused by a model without blocks).  Returns 0, or
 * -1 with pyctrl_sim_last_error() set for an unknown name.
 */
PYCTRL_SIM_API int pyctrl_sim_set_integrator(const char *name);

/** Message of the last failure in the calling thread; never NULL ("" if none). */
PYCTRL_SIM_API const char *pyctrl_sim_last_error(void);

/**
 * JSON text describing model: {"name", "description", "variables": [{"name",
 * "causality", "unit", "start", "description"}], "measurements": [names],
 * "commands": [names]}.  Static storage, valid for the life of the process.
 * NULL (and pyctrl_sim_last_error() set) if the model is unknown.
 */
PYCTRL_SIM_API const char *pyctrl_sim_describe(const char *model);

/** Number of registered models, and the name of model i (NULL if out of range). */
PYCTRL_SIM_API int pyctrl_sim_model_count(void);
PYCTRL_SIM_API const char *pyctrl_sim_model_name(int i);

/**
 * Ask running simulations to stop cleanly at their next sample instant
 * (they return PYCTRL_SIM_ESTOPPED with complete result files).
 * Async-signal-safe: meant to be called from a SIGINT/SIGTERM handler.
 * The request is cleared when a run returns, so a request made while no
 * run is active stops the next run at its first sample.
 */
PYCTRL_SIM_API void pyctrl_sim_request_stop(void);

/* ---- stopping, crashes and supervision (csrc/sim/signals.c, writers.c) ---- */

/** Phases of a run, in pyctrl_sim_progress.phase. */
#define PYCTRL_SIM_PHASE_IDLE 0
#define PYCTRL_SIM_PHASE_SETUP 1     /* checking arguments, reading the model's files */
#define PYCTRL_SIM_PHASE_CREATE 2    /* creating the controller */
#define PYCTRL_SIM_PHASE_INTEGRATE 3 /* CVODE between samples */
#define PYCTRL_SIM_PHASE_EXCHANGE 4  /* in the controller's exchange */
#define PYCTRL_SIM_PHASE_FINISH 5    /* writing the results, freeing the controller */
#define PYCTRL_SIM_PHASE_DONE 6      /* the run returned */

/**
 * What a run is doing, kept up to date by the run (a few stores per
 * sample).  A supervising process that shares this memory (mmap) reads it
 * after the run's process died to say where: the controller's target is
 * the caller's, the time is the sample being exchanged or integrated to.
 */
typedef struct pyctrl_sim_progress {
    volatile int phase;            /* PYCTRL_SIM_PHASE_* */
    volatile int rows;             /* rows written to the output so far */
    volatile double time;          /* simulation time of the phase, s */
    volatile double last_row_time; /* time of the last row written, s */
} pyctrl_sim_progress;

/** Where the runs of this process report their progress; NULL stops reporting. */
PYCTRL_SIM_API void pyctrl_sim_set_progress(pyctrl_sim_progress *progress);

/** Flags of pyctrl_sim_catch_signals(). */
#define PYCTRL_SIM_SIGNALS_CHAIN 1     /* also call the handler installed before (a Python host's) */
#define PYCTRL_SIM_SIGNALS_HARD_STOP 2 /* a second signal finishes the output file and exits 130 */

/**
 * Handle SIGINT and SIGTERM for the runs of this process (call from the
 * main thread, which must also be the thread that runs them):
 *  - the first signal stops the run at its next sample, and interrupts a
 *    Python controller blocked in exchange() (KeyboardInterrupt at its
 *    next bytecode, time.sleep() included); the run then returns
 *    PYCTRL_SIM_ESTOPPED with the rows up to the last finished sample;
 *  - with PYCTRL_SIM_SIGNALS_HARD_STOP, a second signal (0.2 s or more
 *    after the first) renames the output file, with every row written so
 *    far, into place and ends the process with status 130 at once;
 *  - with PYCTRL_SIM_SIGNALS_CHAIN, the host's previous handler is called
 *    too (a Python host then raises KeyboardInterrupt itself), and a
 *    signal left to its default action is not caught.
 * Returns 0, or -1 if already caught.
 */
PYCTRL_SIM_API int pyctrl_sim_catch_signals(int flags);

/** Put the previous handlers back; the signal count starts again from 0. */
PYCTRL_SIM_API void pyctrl_sim_release_signals(void);

/** Signals counted since pyctrl_sim_catch_signals() (repeats within 0.2 s count once). */
PYCTRL_SIM_API int pyctrl_sim_signal_count(void);

/** Seconds between the first and the second signal an orphaned run gets (pyctrl_sim_die_with_parent). */
#define PYCTRL_SIM_ORPHAN_GRACE_S 5.0

/**
 * End this process (a supervised run) when its parent, pid `parent`, ends,
 * even if it ends by SIGKILL and the controller ignores SIGTERM: SIGTERM
 * (at once by PR_SET_PDEATHSIG on Linux with pdeathsig != 0, which is
 * right only when the thread that forked lives as long as its process;
 * else within 0.1 s), SIGTERM again after grace_s (the hard stop, which
 * finishes the output file), SIGKILL one second later.  A thread with
 * every signal blocked watches the parent.  Call in the child right after
 * fork(); grace_s < 0 or NaN means PYCTRL_SIM_ORPHAN_GRACE_S.  Returns 0
 * (watching), 1 (the parent is already gone: exit now), or -1 (no thread
 * could be started).
 */
PYCTRL_SIM_API int pyctrl_sim_die_with_parent(long parent, double grace_s, int pdeathsig);

/**
 * Finish the output file of a run whose process (pid) died: its temporary
 * file (output + ".<pid>.tmp") loses a partial last row, gets a valid
 * header, is fsynced and renamed to output.
 *
 * @param t_last  <- time of the last row kept, if not NULL and there is one
 * @return the number of rows kept, or -1 (no such file, or not readable)
 */
PYCTRL_SIM_API long pyctrl_sim_recover_output(const char *output, long pid, double *t_last);

#ifdef __cplusplus
}
#endif

#endif /* PYCTRL_SIM_H */
