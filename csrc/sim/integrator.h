/*
 * integrator.h - the solver around one pyctrl_model, shared by the
 * pyctrl-sim run loop (run.c) and the FMI 2.0 Co-Simulation FMU
 * (csrc/fmi/), so that both integrate a model with exactly the same solver
 * settings and restart rules.  Two methods:
 *   cvode   CVODE (BDF, Newton, dense or banded direct solver) over all
 *           states; restarted at every discontinuity.
 *   blocks  for a model that declares independent blocks of states
 *           (pyctrl_model.n_blocks): each block on its own with an
 *           explicit Dormand-Prince 5(4) method that needs no restart
 *           (blocks.h says why and when that pays).
 * "auto" is blocks for a model that declares them, else cvode.
 *
 * The integrator owns only solver memory.  The parameters p[], the inputs
 * u[] and the model's data block belong to the caller and are read (data:
 * updated) on every call, so the caller changes an input by writing u[]
 * and then calls sim_integrator_reinit() if the right-hand side jumped.
 *
 * Errors: functions return NULL / non-zero and the message (naming the
 * model and the time) is in sim_integrator_error(), or for _new in the
 * err buffer; no global state, so instances in several threads (FMU
 * instances) are independent.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#ifndef PYCTRL_SIM_INTEGRATOR_H
#define PYCTRL_SIM_INTEGRATOR_H

#include "pyctrl_model.h"

#include <stddef.h>

/* atol of every state; the room and building states are temperatures in
 * degC around 1..100, so 1e-8 is far below rtol*|x| and rtol rules. */
#define SIM_INTEGRATOR_ATOL 1e-8

typedef struct sim_integrator sim_integrator;

typedef enum sim_method { SIM_METHOD_AUTO = 0, SIM_METHOD_CVODE = 1, SIM_METHOD_BLOCKS = 2 } sim_method;

/** "auto", "cvode" or "blocks". */
const char *sim_method_name(sim_method method);

/** The method called name; 0, or -1 if there is none by that name. */
int sim_method_parse(const char *name, sim_method *method);

/** What an integrator did since _new. */
typedef struct sim_integrator_stats {
    sim_method method; /* the one in use (never AUTO) */
    long steps;        /* cvode: CVODE steps; blocks: accepted steps summed over the blocks */
    long rejected;     /* blocks: rejected steps; cvode: error-test and convergence failures */
    long rhs_evals;    /* evaluations of the whole model's derivatives (blocks: block evaluations / n_blocks
                          plus one per interval, rounded) */
    long events;       /* discontinuities: instants whose update() changed something, and reinit() calls */
} sim_integrator_stats;

/**
 * A CVODE instance for m starting at (t0, x0) (x0 is copied).  p, u and
 * data must outlive the integrator.  Returns NULL with a message in err
 * (if err_cap > 0) on failure.
 */
sim_integrator *sim_integrator_new(const pyctrl_model *m, void *data, const double *p, const double *u,
                                   double t0, const double *x0, double rtol, double atol, sim_method method,
                                   char *err, size_t err_cap);

/**
 * Integrate from the current time to t_end (> current time; equal is a
 * no-op), never stepping past t_end (CVodeSetStopTime).  A model with a
 * discrete part is stopped at each of its instants j*discrete_period on
 * the way and update() runs there; if it reports a change, CVODE restarts.
 * Returns 0, or -1 with sim_integrator_error() set.
 */
int sim_integrator_advance(sim_integrator *it, double t_end);

/**
 * Restart CVODE at the current time from the current state (BDF order 1,
 * small first step), as after a Modelica event: needed when an input or a
 * parameter jumped, because the BDF history then describes another ODE.
 * The blocks method keeps no history and only counts the event.
 * Returns 0, or -1 with sim_integrator_error() set.
 */
int sim_integrator_reinit(sim_integrator *it);

/** The state at the current time (n_states values).  Writing it is
 *  allowed, followed by sim_integrator_reinit(). */
double *sim_integrator_state(sim_integrator *it);

/** The current time (t0, then the t_end of the last successful advance). */
double sim_integrator_time(const sim_integrator *it);

/** Steps and right-hand-side evaluations (CVODE: including those of the
 *  finite-difference Jacobian) since _new, summed over restarts, as in
 *  sim_integrator_stats.  Either pointer may be NULL. */
void sim_integrator_counters(const sim_integrator *it, long *steps, long *rhs_evals);

/** All counters, and the method in use. */
void sim_integrator_get_stats(const sim_integrator *it, sim_integrator_stats *stats);

/** The message of the last failure of it; "" if none.  Never NULL. */
const char *sim_integrator_error(const sim_integrator *it);

/** NULL-safe. */
void sim_integrator_free(sim_integrator *it);

#endif /* PYCTRL_SIM_INTEGRATOR_H */
