/*
 * feeder.c - backward-forward sweep on the IEEE 34-node LV feeder in
 * IDEAS' single-phase representation (see feeder.h).
 *
 *   loop impedance of a branch   Z = 2 (R + jX) L / 3   (phase + neutral, each (R+jX)L/3)
 *   current injected at node n   I_n = conj(S_n / V_n),  S_n = P_n (unity power factor)
 *   backward: J_c = -I_c + sum of J over the children of c   (J: parent -> child)
 *   forward:  V_c = V_parent - Z_c J_c,  V_1 = V_source
 *
 * The feeder is radial, so each sweep is exact for the currents of the
 * previous voltages and the iteration converges in a few steps for any
 * injection the cables can physically carry.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "feeder.h"

#include <complex.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

/* Cables, ohm/km: resistance, reactance; ampacity in A (IDEAS' library). */
#define AL120 0.269, 0.071, 220.0
#define AL70 0.461, 0.072, 125.0
#define AL35 0.923, 0.074, 110.0

/* The reference's branch list child<-parent:length:cable, in its order
 * (which is topological). */
static const feeder_branch branches[FEEDER_N_BRANCHES] = {
    {2, 1, 48, AL120},  {3, 2, 16, AL120},   {4, 3, 16, AL120},   {5, 4, 40, AL120},
    {6, 4, 32, AL120},  {7, 6, 16, AL120},   {8, 7, 16, AL120},   {26, 8, 16, AL120},
    {9, 26, 16, AL120}, {10, 26, 16, AL120}, {11, 9, 16, AL120},  {12, 11, 16, AL120},
    {13, 10, 32, AL120}, {14, 10, 32, AL120}, {15, 14, 16, AL120}, {16, 15, 32, AL120},
    {28, 16, 32, AL70}, {29, 16, 32, AL70},  {27, 29, 16, AL70},  {17, 27, 32, AL70},
    {18, 27, 32, AL70}, {34, 18, 16, AL70},  {30, 17, 16, AL70},  {31, 17, 32, AL70},
    {19, 31, 48, AL35}, {20, 31, 48, AL35},  {32, 19, 16, AL35},  {21, 32, 32, AL35},
    {22, 32, 32, AL35}, {33, 22, 16, AL35},  {23, 20, 16, AL35},  {24, 23, 16, AL35},
    {25, 24, 16, AL35},
};

const feeder_branch *feeder_branches(void)
{
    return branches;
}

int feeder_check_topology(char *err, int err_cap)
{
    int seen[FEEDER_N_NODES + 1];
    int b;
    memset(seen, 0, sizeof seen);
    seen[1] = 1;
    for (b = 0; b < FEEDER_N_BRANCHES; b++) {
        const feeder_branch *br = &branches[b];
        if (br->child < 2 || br->child > FEEDER_N_NODES || br->parent < 1 || br->parent > FEEDER_N_NODES) {
            snprintf(err, (size_t)err_cap, "feeder: branch %d (%d<-%d) names a node outside 1..%d", b, br->child,
                     br->parent, FEEDER_N_NODES);
            return -1;
        }
        if (!seen[br->parent]) {
            snprintf(err, (size_t)err_cap, "feeder: branch %d (%d<-%d): parent not reached by an earlier branch", b,
                     br->child, br->parent);
            return -1;
        }
        if (seen[br->child]) {
            snprintf(err, (size_t)err_cap, "feeder: branch %d (%d<-%d): node %d has two parents", b, br->child,
                     br->parent, br->child);
            return -1;
        }
        seen[br->child] = 1;
    }
    return 0;
}

int feeder_solve(const double *p_inj_w, double v_source, feeder_solution *sol, char *err, int err_cap)
{
    /* Index 0 is node 1. */
    double complex v[FEEDER_N_NODES], j[FEEDER_N_NODES];
    double complex z[FEEDER_N_BRANCHES];
    double r_loop[FEEDER_N_BRANCHES];
    double change = 0.0;
    int n, b, it;

    for (n = 0; n < FEEDER_N_NODES; n++) {
        if (!isfinite(p_inj_w[n])) {
            snprintf(err, (size_t)err_cap, "feeder: injection at node %d is not finite (%g W)", n + 1, p_inj_w[n]);
            return -1;
        }
        v[n] = v_source;
    }
    for (b = 0; b < FEEDER_N_BRANCHES; b++) {
        /* ohm/km * m / 1000 = ohm; phase + neutral = 2/3 of the 3-phase cable's R+jX per km */
        double f = 2.0 * branches[b].length_m / 3000.0;
        r_loop[b] = f * branches[b].r_ohm_per_km;
        z[b] = f * branches[b].r_ohm_per_km + I * f * branches[b].x_ohm_per_km;
    }
    for (it = 1; it <= FEEDER_MAX_ITER; it++) {
        /* backward: load currents summed from the leaves to the head */
        for (n = 0; n < FEEDER_N_NODES; n++) {
            j[n] = -conj(p_inj_w[n] / v[n]);
        }
        for (b = FEEDER_N_BRANCHES - 1; b >= 0; b--) {
            j[branches[b].parent - 1] += j[branches[b].child - 1];
        }
        /* forward: voltage drops from the head to the leaves */
        change = 0.0;
        for (b = 0; b < FEEDER_N_BRANCHES; b++) {
            int c = branches[b].child - 1;
            double complex vc = v[branches[b].parent - 1] - z[b] * j[c];
            double d = cabs(vc - v[c]);
            if (d > change) {
                change = d;
            }
            v[c] = vc;
        }
        for (n = 0; n < FEEDER_N_NODES; n++) {
            /* A node below half the source voltage means the injections
             * exceed what the feeder can carry (beyond the nose of its PV
             * curve); the iteration would diverge, so say so now. */
            if (!(cabs(v[n]) > 0.5 * v_source)) {
                snprintf(err, (size_t)err_cap,
                         "feeder: voltage collapse at node %d (|V| = %g V after %d iterations): the injections "
                         "are more than the feeder can carry",
                         n + 1, cabs(v[n]), it);
                return -1;
            }
        }
        if (change <= FEEDER_TOL * v_source) {
            break;
        }
    }
    if (it > FEEDER_MAX_ITER) {
        snprintf(err, (size_t)err_cap,
                 "feeder: backward-forward sweep did not converge in %d iterations (last change %g V)",
                 FEEDER_MAX_ITER, change);
        return -1;
    }
    /* Currents and losses of the converged voltages (the j[] above belong
     * to the voltages of the last-but-one iterate). */
    for (n = 0; n < FEEDER_N_NODES; n++) {
        j[n] = -conj(p_inj_w[n] / v[n]);
    }
    for (b = FEEDER_N_BRANCHES - 1; b >= 0; b--) {
        j[branches[b].parent - 1] += j[branches[b].child - 1];
    }
    sol->loss_w = 0.0;
    for (b = 0; b < FEEDER_N_BRANCHES; b++) {
        double a = cabs(j[branches[b].child - 1]);
        sol->loss_w += a * a * r_loop[b];
    }
    for (n = 0; n < FEEDER_N_NODES; n++) {
        sol->v[n] = cabs(v[n]);
        sol->i_branch[n] = cabs(j[n]);
    }
    sol->p_head_w = creal(v[0] * conj(j[0]));
    sol->iterations = it;
    return 0;
}
