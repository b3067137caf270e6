/*
 * integrator.c - the CVODE part of pyctrl-sim, as a small object used by
 * the run loop (run.c) and by the FMI 2.0 Co-Simulation FMU (csrc/fmi/).
 * See integrator.h for the contract.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "integrator.h"

#include "blocks.h"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_band.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* CVODE's default of 500 steps per CVode() call is too low for long sample
 * periods (an hour of a stiff building model); this still catches a solver
 * that is stuck. */
#define SIM_MAX_STEPS 100000L

struct sim_integrator {
    const pyctrl_model *m;
    void *data;
    const double *p;
    const double *u;
    double t;
    sim_method method;
    long events;
    /* blocks: its own solver and the state; cvode: the rest */
    sim_blocks *blocks;
    double *xb;
    SUNContext sunctx;
    N_Vector x;
    SUNMatrix jac;
    SUNLinearSolver ls;
    void *cvode;
    /* CVodeReInit zeroes CVODE's counters: what earlier segments used. */
    long steps_before;
    long rhs_before;
    long fails_before;
    char cvode_msg[512]; /* last message from CVODE's error handler */
    char error[1024];
};

#if defined(__GNUC__)
__attribute__((format(printf, 2, 3)))
#endif
static void set_error(sim_integrator *it, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(it->error, sizeof it->error, fmt, ap);
    va_end(ap);
}

static int rhs(realtype t, N_Vector x, N_Vector dx, void *user_data)
{
    sim_integrator *it = user_data;
    /* Positive = recoverable: CVODE retries with a smaller step. */
    return it->m->derivatives(it->data, it->p, t, N_VGetArrayPointer(x), it->u, N_VGetArrayPointer(dx)) != 0 ? 1
                                                                                                             : 0;
}

static void cvode_error(int error_code, const char *module, const char *function, char *msg, void *user_data)
{
    sim_integrator *it = user_data;
    snprintf(it->cvode_msg, sizeof it->cvode_msg, "%s %s (%d): %s", module, function, error_code, msg);
}

static void segment_counters(const sim_integrator *it, long *steps, long *rhs_evals, long *fails)
{
    long nst = 0, nfe = 0, nfe_ls = 0, netf = 0, ncf = 0;
    CVodeGetNumSteps(it->cvode, &nst);
    CVodeGetNumRhsEvals(it->cvode, &nfe);
    /* The Jacobian is built by finite differences: those RHS calls are
     * counted separately by the linear solver interface. */
    CVodeGetNumLinRhsEvals(it->cvode, &nfe_ls);
    CVodeGetNumErrTestFails(it->cvode, &netf);
    CVodeGetNumNonlinSolvConvFails(it->cvode, &ncf);
    *steps = nst;
    *rhs_evals = nfe + nfe_ls;
    *fails = netf + ncf;
}

const char *sim_method_name(sim_method method)
{
    switch (method) {
    case SIM_METHOD_CVODE:
        return "cvode";
    case SIM_METHOD_BLOCKS:
        return "blocks";
    case SIM_METHOD_AUTO:
    default:
        return "auto";
    }
}

int sim_method_parse(const char *name, sim_method *method)
{
    static const sim_method all[] = {SIM_METHOD_AUTO, SIM_METHOD_CVODE, SIM_METHOD_BLOCKS};
    size_t i;
    for (i = 0; name != NULL && i < sizeof all / sizeof all[0]; i++) {
        if (strcmp(name, sim_method_name(all[i])) == 0) {
            *method = all[i];
            return 0;
        }
    }
    return -1;
}

static sim_integrator *new_blocks(sim_integrator *it, const double *x0, double rtol, double atol, char *err,
                                  size_t err_cap)
{
    const pyctrl_model *m = it->m;
    char why[512];
    it->xb = malloc((size_t)m->n_states * sizeof *it->xb);
    it->blocks = sim_blocks_new(m, rtol, atol, why, sizeof why);
    if (it->xb == NULL || it->blocks == NULL) {
        if (err_cap > 0) {
            snprintf(err, err_cap, "%s", it->blocks == NULL ? why : "out of memory for the state");
        }
        sim_integrator_free(it);
        return NULL;
    }
    memcpy(it->xb, x0, (size_t)m->n_states * sizeof *it->xb);
    return it;
}

sim_integrator *sim_integrator_new(const pyctrl_model *m, void *data, const double *p, const double *u,
                                   double t0, const double *x0, double rtol, double atol, sim_method method,
                                   char *err, size_t err_cap)
{
    sim_integrator *it = calloc(1, sizeof *it);
    int ok = 0;

    if (it == NULL) {
        if (err_cap > 0) {
            snprintf(err, err_cap, "model %s: out of memory for the integrator", m->name);
        }
        return NULL;
    }
    it->m = m;
    it->data = data;
    it->p = p;
    it->u = u;
    it->t = t0;
    if (method == SIM_METHOD_AUTO) {
        method = m->n_blocks > 0 ? SIM_METHOD_BLOCKS : SIM_METHOD_CVODE;
    }
    it->method = method;
    if (method == SIM_METHOD_BLOCKS) {
        return new_blocks(it, x0, rtol, atol, err, err_cap);
    }

    if (SUNContext_Create(NULL, &it->sunctx) != 0) {
        set_error(it, "model %s: SUNContext_Create failed", m->name);
        goto cleanup;
    }
    it->x = N_VNew_Serial(m->n_states, it->sunctx);
    if (it->x == NULL) {
        set_error(it, "model %s: N_VNew_Serial(%d) failed", m->name, m->n_states);
        goto cleanup;
    }
    memcpy(N_VGetArrayPointer(it->x), x0, (size_t)m->n_states * sizeof(double));
    it->cvode = CVodeCreate(CV_BDF, it->sunctx);
    if (it->cvode == NULL) {
        set_error(it, "model %s: CVodeCreate failed", m->name);
        goto cleanup;
    }
    /* A banded solver only pays when the band is narrower than the matrix. */
    if (m->half_bandwidth > 0 && m->half_bandwidth < m->n_states - 1) {
        it->jac = SUNBandMatrix(m->n_states, m->half_bandwidth, m->half_bandwidth, it->sunctx);
        it->ls = it->jac != NULL ? SUNLinSol_Band(it->x, it->jac, it->sunctx) : NULL;
    } else {
        it->jac = SUNDenseMatrix(m->n_states, m->n_states, it->sunctx);
        it->ls = it->jac != NULL ? SUNLinSol_Dense(it->x, it->jac, it->sunctx) : NULL;
    }
    if (CVodeSetErrHandlerFn(it->cvode, cvode_error, it) != CV_SUCCESS ||
        CVodeInit(it->cvode, rhs, t0, it->x) != CV_SUCCESS ||
        CVodeSStolerances(it->cvode, rtol, atol) != CV_SUCCESS ||
        CVodeSetUserData(it->cvode, it) != CV_SUCCESS ||
        it->ls == NULL || CVodeSetLinearSolver(it->cvode, it->ls, it->jac) != CV_SUCCESS ||
        CVodeSetMaxNumSteps(it->cvode, SIM_MAX_STEPS) != CV_SUCCESS) {
        set_error(it, "setting up CVODE for model %s failed: %s", m->name,
                  it->cvode_msg[0] ? it->cvode_msg : "(no message from CVODE)");
        goto cleanup;
    }
    ok = 1;

cleanup:
    if (!ok) {
        if (err_cap > 0) {
            snprintf(err, err_cap, "%s", it->error);
        }
        sim_integrator_free(it);
        return NULL;
    }
    return it;
}

int sim_integrator_advance(sim_integrator *it, double t_end)
{
    const pyctrl_model *m = it->m;
    const double dp = m->update != NULL ? m->discrete_period : 0.0;

    while (it->t < t_end) {
        double t_next = t_end;
        int discrete = 0;
        realtype t_reached = it->t;
        if (dp > 0.0) {
            /* The next instant strictly after t; one within rounding of
             * t_end is t_end itself (samples often coincide with it). */
            double t_d = (floor(it->t / dp * (1.0 + 4.0 * DBL_EPSILON)) + 1.0) * dp;
            if (t_d <= t_end + 4.0 * DBL_EPSILON * fabs(t_end)) {
                t_next = t_d < t_end ? t_d : t_end;
                discrete = 1;
            }
        }
        if (it->blocks != NULL) {
            char why[768];
            if (sim_blocks_advance(it->blocks, it->data, it->p, it->u, it->t, t_next, it->xb, why, sizeof why) !=
                0) {
                set_error(it, "integrating model %s from t=%.17g to t=%.17g failed: %s", m->name, it->t, t_next,
                          why);
                return -1;
            }
        } else {
            CVodeSetStopTime(it->cvode, t_next);
            if (CVode(it->cvode, t_next, it->x, &t_reached, CV_NORMAL) < 0) {
                set_error(it, "CVODE failed integrating model %s from t=%.17g to t=%.17g: %s", m->name, it->t,
                          t_next, it->cvode_msg);
                return -1;
            }
        }
        it->t = t_next;
        if (discrete) {
            int changed = m->update(it->data, it->p, t_next, sim_integrator_state(it), it->u);
            if (changed < 0) {
                set_error(it, "model %s: discrete update failed at t=%.17g", m->name, t_next);
                return -1;
            }
            if (changed > 0 && sim_integrator_reinit(it) != 0) {
                return -1;
            }
        }
    }
    return 0;
}

int sim_integrator_reinit(sim_integrator *it)
{
    long steps, rhs_evals, fails;
    it->events++;
    if (it->blocks != NULL) {
        return 0; /* nothing to restart: each step starts afresh */
    }
    segment_counters(it, &steps, &rhs_evals, &fails);
    it->steps_before += steps;
    it->rhs_before += rhs_evals;
    it->fails_before += fails;
    if (CVodeReInit(it->cvode, it->t, it->x) != CV_SUCCESS) {
        set_error(it, "model %s: CVodeReInit at t=%.17g failed: %s", it->m->name, it->t, it->cvode_msg);
        return -1;
    }
    return 0;
}

double *sim_integrator_state(sim_integrator *it)
{
    return it->blocks != NULL ? it->xb : N_VGetArrayPointer(it->x);
}

double sim_integrator_time(const sim_integrator *it)
{
    return it->t;
}

void sim_integrator_get_stats(const sim_integrator *it, sim_integrator_stats *stats)
{
    memset(stats, 0, sizeof *stats);
    stats->method = it->method;
    stats->events = it->events;
    if (it->blocks != NULL) {
        sim_blocks_counters c;
        sim_blocks_get_counters(it->blocks, &c);
        stats->steps = c.steps;
        stats->rejected = c.rejected;
        stats->rhs_evals = c.model_evals + (c.block_evals + it->m->n_blocks / 2) / it->m->n_blocks;
        return;
    }
    if (it->cvode != NULL) {
        segment_counters(it, &stats->steps, &stats->rhs_evals, &stats->rejected);
    }
    stats->steps += it->steps_before;
    stats->rhs_evals += it->rhs_before;
    stats->rejected += it->fails_before;
}

void sim_integrator_counters(const sim_integrator *it, long *steps, long *rhs_evals)
{
    sim_integrator_stats st;
    sim_integrator_get_stats(it, &st);
    if (steps != NULL) {
        *steps = st.steps;
    }
    if (rhs_evals != NULL) {
        *rhs_evals = st.rhs_evals;
    }
}

const char *sim_integrator_error(const sim_integrator *it)
{
    return it != NULL ? it->error : "integrator: NULL";
}

void sim_integrator_free(sim_integrator *it)
{
    if (it == NULL) {
        return;
    }
    sim_blocks_free(it->blocks);
    free(it->xb);
    CVodeFree(&it->cvode);
    if (it->ls != NULL) {
        SUNLinSolFree(it->ls);
    }
    if (it->jac != NULL) {
        SUNMatDestroy(it->jac);
    }
    if (it->x != NULL) {
        N_VDestroy(it->x);
    }
    if (it->sunctx != NULL) {
        SUNContext_Free(&it->sunctx);
    }
    free(it);
}
