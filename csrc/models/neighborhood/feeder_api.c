/*
 * feeder_api.c - pyctrl_feeder_voltages()/pyctrl_feeder_solve(), the
 * exported face of feeder.c, compiled into libpyctrl_sim (it reports
 * errors through that library's pyctrl_sim_last_error()).
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "pyctrl_feeder.h"

#include "feeder.h"
#include "sim_internal.h"

#include <stddef.h>

int pyctrl_feeder_solve(const double *p_injection_w, int n_nodes, double v_source, double *v_out, double *i_out,
                        double *loss_w)
{
    feeder_solution sol;
    char err[256];
    int n;

    sim_clear_error();
    if (p_injection_w == NULL || v_out == NULL) {
        sim_set_error("pyctrl_feeder_solve: p_injection_w and v_out must not be NULL");
        return -1;
    }
    if (n_nodes != FEEDER_N_NODES) {
        sim_set_error("pyctrl_feeder_solve: the feeder has %d nodes, got n_nodes = %d", FEEDER_N_NODES, n_nodes);
        return -1;
    }
    if (!(v_source > 0.0)) {
        sim_set_error("pyctrl_feeder_solve: v_source must be > 0, got %g", v_source);
        return -1;
    }
    if (feeder_solve(p_injection_w, v_source, &sol, err, (int)sizeof err) != 0) {
        sim_set_error("pyctrl_feeder_solve: %s", err);
        return -1;
    }
    for (n = 0; n < FEEDER_N_NODES; n++) {
        v_out[n] = sol.v[n];
        if (i_out != NULL) {
            i_out[n] = sol.i_branch[n];
        }
    }
    if (loss_w != NULL) {
        *loss_w = sol.loss_w;
    }
    return 0;
}

int pyctrl_feeder_voltages(const double *p_injection_w, int n_nodes, double *v_out)
{
    return pyctrl_feeder_solve(p_injection_w, n_nodes, 230.0, v_out, NULL, NULL);
}
