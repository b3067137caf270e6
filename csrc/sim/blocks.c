/*
 * blocks.c - the per-block Dormand-Prince 5(4) integrator of blocks.h.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "blocks.h"

#include <float.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Dormand & Prince (1980), "A family of embedded Runge-Kutta formulae",
 * J. Comput. Appl. Math. 6(1): nodes c, coefficients a, the fifth-order
 * weights (= row 7 of a, hence first-same-as-last) and e = b5 - b4. */
static const double DP_C[7] = {0.0, 1.0 / 5.0, 3.0 / 10.0, 4.0 / 5.0, 8.0 / 9.0, 1.0, 1.0};
static const double DP_A[7][6] = {
    {0},
    {1.0 / 5.0},
    {3.0 / 40.0, 9.0 / 40.0},
    {44.0 / 45.0, -56.0 / 15.0, 32.0 / 9.0},
    {19372.0 / 6561.0, -25360.0 / 2187.0, 64448.0 / 6561.0, -212.0 / 729.0},
    {9017.0 / 3168.0, -355.0 / 33.0, 46732.0 / 5247.0, 49.0 / 176.0, -5103.0 / 18656.0},
    {35.0 / 384.0, 0.0, 500.0 / 1113.0, 125.0 / 192.0, -2187.0 / 6784.0, 11.0 / 84.0},
};
static const double DP_E[7] = {71.0 / 57600.0,      0.0,           -71.0 / 16695.0, 71.0 / 1920.0,
                               -17253.0 / 339200.0, 22.0 / 525.0, -1.0 / 40.0};

/* Step-size control: the usual safety factor and bounds on the change. */
#define SAFETY 0.9
#define GROW_MAX 5.0
#define SHRINK_MIN 0.2
#define SHRINK_FAIL 0.25 /* after a failed or non-finite evaluation */

struct sim_blocks {
    const pyctrl_model *m;
    double rtol, atol;
    int nb;     /* blocks */
    int n;      /* states per block */
    int n_tail; /* states after the blocks: integrals of held rates */
    double *h;  /* per block: the step to try next; 0 until the first interval */
    double *dx; /* the whole model's derivatives at the start of an interval */
    double *xout;
    double *k; /* 7 stages x n */
    double *y, *ynew, *ytmp;
    sim_blocks_counters c;
};

sim_blocks *sim_blocks_new(const pyctrl_model *m, double rtol, double atol, char *err, size_t err_cap)
{
    sim_blocks *b;
    const int n_blocked = m->n_blocks * m->block_states;

    if (m->n_blocks <= 0 || m->block_states <= 0 || m->block_derivatives == NULL || n_blocked > m->n_states) {
        snprintf(err, err_cap, "model %s declares no independent blocks of states (n_blocks %d, block_states %d)",
                 m->name, m->n_blocks, m->block_states);
        return NULL;
    }
    b = calloc(1, sizeof *b);
    if (b == NULL) {
        snprintf(err, err_cap, "model %s: out of memory for the block integrator", m->name);
        return NULL;
    }
    b->m = m;
    b->rtol = rtol;
    b->atol = atol;
    b->nb = m->n_blocks;
    b->n = m->block_states;
    b->n_tail = m->n_states - n_blocked;
    b->h = calloc((size_t)b->nb, sizeof *b->h);
    b->dx = calloc((size_t)m->n_states, sizeof *b->dx);
    b->xout = calloc((size_t)m->n_states, sizeof *b->xout);
    b->k = calloc((size_t)(7 + 3) * (size_t)b->n, sizeof *b->k);
    if (b->h == NULL || b->dx == NULL || b->xout == NULL || b->k == NULL) {
        snprintf(err, err_cap, "model %s: out of memory for the block integrator", m->name);
        sim_blocks_free(b);
        return NULL;
    }
    b->y = b->k + 7 * b->n;
    b->ynew = b->y + b->n;
    b->ytmp = b->ynew + b->n;
    return b;
}

/* Weighted RMS norm of v over one block, weights from the larger |x| of
 * the step's two ends. */
static double wrms(const sim_blocks *b, const double *v, const double *x0, const double *x1)
{
    double s = 0.0;
    int i;
    for (i = 0; i < b->n; i++) {
        const double w = b->rtol * fmax(fabs(x0[i]), fabs(x1[i])) + b->atol;
        const double r = v[i] / w;
        s += r * r;
    }
    return sqrt(s / b->n);
}

/* The first step of a block: h with |h f| about 1 % of |x| in the norm,
 * at most the interval (Hairer, Norsett & Wanner's simplest estimate; the
 * controller corrects it within a step or two). */
static double first_step(const sim_blocks *b, const double *y, const double *f, double span)
{
    const double d0 = wrms(b, y, y, y), d1 = wrms(b, f, y, y);
    const double h = (d0 > 1e-5 && d1 > 1e-5) ? 0.01 * d0 / d1 : 1e-6 * span;
    return fmin(h, span);
}

/* Block blk from t0 to t1, starting from y with k1 = f(t0, y) in k[0..n).
 * On success the result is in y. */
static int advance_block(sim_blocks *b, void *data, const double *p, const double *u, int blk, double t0, double t1,
                         char *err, size_t err_cap)
{
    const pyctrl_model *m = b->m;
    const int n = b->n;
    double *k = b->k, *y = b->y, *ynew = b->ynew, *ytmp = b->ytmp;
    double t = t0, h = b->h[blk] > 0.0 ? b->h[blk] : first_step(b, y, k, t1 - t0);
    int rejected_last = 0;
    long tries = 0;

    while (t < t1) {
        const double left = t1 - t;
        /* A step that would end just short of t1 ends at t1: stretching it
         * by 0.1 % changes its error by 0.5 %, a sliver of a step after it
         * would cost seven evaluations. */
        const int last = h >= left * (1.0 - 1e-3);
        const double hs = last ? left : h;
        double norm, fac;
        int s, j, i, bad = 0;

        if (++tries > SIM_BLOCKS_MAX_STEPS) {
            snprintf(err, err_cap,
                     "model %s: block %d needed more than %ld steps from t=%.17g to t=%.17g s (stiff with these "
                     "parameters?  run with --integrator cvode)",
                     m->name, blk + 1, SIM_BLOCKS_MAX_STEPS, t0, t1);
            return -1;
        }
        if (!(hs > 64.0 * DBL_EPSILON * fmax(fabs(t), 1.0))) {
            snprintf(err, err_cap, "model %s: block %d: step size fell to %.3g s at t=%.17g s", m->name, blk + 1,
                     hs, t);
            return -1;
        }
        for (s = 1; s < 7 && !bad; s++) {
            const double *a = DP_A[s];
            double *target = s < 6 ? ytmp : ynew;
            for (i = 0; i < n; i++) {
                double acc = 0.0;
                for (j = 0; j < s; j++) {
                    acc += a[j] * k[j * n + i];
                }
                target[i] = y[i] + hs * acc;
            }
            b->c.block_evals++;
            bad = m->block_derivatives(data, p, t + DP_C[s] * hs, blk, target, u, k + s * n) != 0;
        }
        norm = HUGE_VAL;
        if (!bad) {
            for (i = 0; i < n; i++) {
                double e = 0.0;
                for (j = 0; j < 7; j++) {
                    e += DP_E[j] * k[j * n + i];
                }
                ytmp[i] = hs * e;
            }
            norm = wrms(b, ytmp, y, ynew);
        }
        if (!isfinite(norm)) {
            b->c.rejected++;
            h = hs * SHRINK_FAIL;
            rejected_last = 1;
            continue;
        }
        fac = norm > 0.0 ? SAFETY * pow(norm, -0.2) : GROW_MAX;
        fac = fmin(GROW_MAX, fmax(SHRINK_MIN, fac));
        if (norm > 1.0) {
            b->c.rejected++;
            h = hs * fmin(fac, 1.0);
            rejected_last = 1;
            continue;
        }
        b->c.steps++;
        memcpy(y, ynew, (size_t)n * sizeof *y);
        memcpy(k, k + 6 * n, (size_t)n * sizeof *k); /* first same as last */
        t = last ? t1 : t + hs;
        {
            /* no growth right after a rejection (the step just fitted) */
            const double next = hs * (rejected_last ? fmin(fac, 1.0) : fac);
            /* a step cut short to end at t1 says nothing against h */
            h = last ? fmax(next, h) : next;
        }
        rejected_last = 0;
    }
    b->h[blk] = h;
    return 0;
}

int sim_blocks_advance(sim_blocks *b, void *data, const double *p, const double *u, double t0, double t1, double *x,
                       char *err, size_t err_cap)
{
    const pyctrl_model *m = b->m;
    const int n = b->n, n0 = b->nb * b->n;
    const double span = t1 - t0;
    int blk, i;

    if (!(span > 0.0)) {
        return 0;
    }
    b->c.intervals++;
    b->c.model_evals++;
    if (m->derivatives(data, p, t0, x, u, b->dx) != 0) {
        snprintf(err, err_cap, "model %s: the derivatives cannot be evaluated at t=%.17g s", m->name, t0);
        return -1;
    }
    for (blk = 0; blk < b->nb; blk++) {
        memcpy(b->y, x + blk * n, (size_t)n * sizeof *b->y);
        memcpy(b->k, b->dx + blk * n, (size_t)n * sizeof *b->k);
        if (advance_block(b, data, p, u, blk, t0, t1, err, err_cap) != 0) {
            return -1;
        }
        memcpy(b->xout + blk * n, b->y, (size_t)n * sizeof *b->y);
    }
    /* The tail's rates are constant over the interval: exact. */
    for (i = n0; i < m->n_states; i++) {
        b->xout[i] = x[i] + b->dx[i] * span;
    }
    memcpy(x, b->xout, (size_t)m->n_states * sizeof *x);
    return 0;
}

void sim_blocks_get_counters(const sim_blocks *b, sim_blocks_counters *c)
{
    *c = b->c;
}

void sim_blocks_free(sim_blocks *b)
{
    if (b == NULL) {
        return;
    }
    free(b->h);
    free(b->dx);
    free(b->xout);
    free(b->k);
    free(b);
}
