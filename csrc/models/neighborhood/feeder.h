/*
 * feeder.h - the IEEE 34-node LV feeder as IDEAS represents it (single
 * phase, loop impedance 2(R+jX)L/3 per branch, PQ injections at unity power
 * factor, ideal 230 V source at node 1) and its backward-forward sweep.
 * Used by the neighbourhood plant and by pyctrl_feeder_voltages().
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#ifndef PYCTRL_NBH_FEEDER_H
#define PYCTRL_NBH_FEEDER_H

/* Nodes 1..34; node 1 is the feeder head, one dwelling at each of 2..34. */
#define FEEDER_N_NODES 34
/* Branches other than the 0 m one from the source to node 1. */
#define FEEDER_N_BRANCHES 33

/* The sweep stops when no node voltage moved by more than this fraction of
 * the source voltage in one iteration; it takes 5-10 iterations on this
 * feeder.  The cap only catches injections the feeder cannot carry. */
#define FEEDER_TOL 1e-10
#define FEEDER_MAX_ITER 100

/* One branch: child <- parent, length, cable; in topological order (every
 * parent is node 1 or the child of an earlier branch). */
typedef struct feeder_branch {
    int child;
    int parent;
    double length_m;
    double r_ohm_per_km;
    double x_ohm_per_km;
    double ampacity_a;
} feeder_branch;

/* The branch table (FEEDER_N_BRANCHES rows). */
const feeder_branch *feeder_branches(void);

/* The steady state for given injections. */
typedef struct feeder_solution {
    double v[FEEDER_N_NODES];       /* |V| at node i+1, V */
    double i_branch[FEEDER_N_NODES]; /* |I| into node i+1 from its parent (i = 0: from the source), A */
    double loss_w;                  /* sum over branches of |I|^2 R_loop, W */
    double p_head_w;                /* active power the source delivers into node 1, W (negative = export upstream) */
    int iterations;
} feeder_solution;

/*
 * Solve for p_inj_w[i] = net active power injected at node i+1 (W; export
 * positive, consumption negative), source voltage v_source (V).  Returns 0,
 * or -1 with a message in err (the iteration cap, a voltage collapse, a
 * non-finite injection) naming the node or the iteration count.
 */
int feeder_solve(const double *p_inj_w, double v_source, feeder_solution *sol, char *err, int err_cap);

/* 0 if the branch table is a tree rooted at node 1 in topological order,
 * else -1 with the offending branch in err.  For tests. */
int feeder_check_topology(char *err, int err_cap);

#endif /* PYCTRL_NBH_FEEDER_H */
