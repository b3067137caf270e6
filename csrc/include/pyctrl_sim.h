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

#ifdef __cplusplus
}
#endif

#endif /* PYCTRL_SIM_H */
