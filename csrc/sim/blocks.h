/*
 * blocks.h - an explicit embedded Runge-Kutta integrator for a model whose
 * states split into independent blocks between its instants (the 33
 * dwellings of the neighbourhood), used by integrator.c when the model
 * declares blocks (pyctrl_model.n_blocks) and the run asks for it.
 *
 * Why a one-step explicit method and not CVODE over all states: such a
 * model's inputs change at every instant (the neighbourhood's profiles
 * every 60 s), and CVODE's BDF must restart there from order 1 with a
 * small first step, for all states together, so a year costs millions of
 * steps that each carry every block at the pace of the busiest one.  A
 * one-step method has no history to discard: after an input change it
 * goes on with the step size it had, and each block keeps its own.  It
 * pays only while the blocks are not stiff at the scale of that step; the
 * neighbourhood's fastest mode decays in about 40 s (buoyancy through a
 * run of tank layers, 4 x 760 W/K on 125 kJ/K), so Dormand-Prince is
 * stable up to about 3.3 x 40 = 135 s, beyond the one step per minute its
 * accuracy asks for at rtol 1e-6.  A stiff block shows itself as a step count
 * at the limit below, with an error that names --integrator cvode.
 *
 * Method: Dormand-Prince 5(4) (Dormand & Prince 1980, the pair of
 * MATLAB's ode45), local extrapolation, first-same-as-last within an
 * interval; the error of each step in each block is measured in the
 * weighted RMS norm CVODE uses (rtol |x| + atol, here with the larger |x|
 * of the step's two ends) over that block's states alone, and a step is
 * accepted at norm <= 1.  The states after the blocks (integrals of held
 * powers, whose rates depend on no state) are integrated exactly: rate x
 * interval.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#ifndef PYCTRL_SIM_BLOCKS_H
#define PYCTRL_SIM_BLOCKS_H

#include "pyctrl_model.h"

#include <stddef.h>

/* Accepted plus rejected steps one block may take in one interval (one
 * call of sim_blocks_advance) before the run stops as stiff or stuck. */
#define SIM_BLOCKS_MAX_STEPS 20000L

typedef struct sim_blocks sim_blocks;

/** Counters since _new, summed over blocks. */
typedef struct sim_blocks_counters {
    long steps;       /* accepted steps of all blocks */
    long rejected;    /* rejected steps of all blocks */
    long block_evals; /* evaluations of one block's derivatives */
    long model_evals; /* evaluations of the whole model's derivatives (one per interval) */
    long intervals;   /* calls of sim_blocks_advance */
} sim_blocks_counters;

/** Integrator for m (m->n_blocks > 0), or NULL with a message in err. */
sim_blocks *sim_blocks_new(const pyctrl_model *m, double rtol, double atol, char *err, size_t err_cap);

/**
 * Integrate x from t0 to t1 > t0 with u and the model's held data fixed.
 * Returns 0, or -1 with a message naming the model, the block and the time
 * in err.  x is changed only on success.
 */
int sim_blocks_advance(sim_blocks *b, void *data, const double *p, const double *u, double t0, double t1, double *x,
                       char *err, size_t err_cap);

void sim_blocks_get_counters(const sim_blocks *b, sim_blocks_counters *c);

/** NULL-safe. */
void sim_blocks_free(sim_blocks *b);

#endif /* PYCTRL_SIM_BLOCKS_H */
