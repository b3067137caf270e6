/*
 * pyctrl_feeder.h - the neighbourhood's LV feeder (IEEE 34-node, IDEAS'
 * single-phase representation) as a function: node voltages, branch
 * currents and ohmic losses for given active-power injections.  The same
 * C code the "neighborhood" plant model solves at every operating point;
 * part of libpyctrl_sim, used by pyctrl.neighborhood.feeder_voltages().
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#ifndef PYCTRL_FEEDER_H
#define PYCTRL_FEEDER_H

#ifdef __cplusplus
extern "C" {
#endif

#if defined(_WIN32)
#  if defined(PYCTRL_SIM_BUILDING)
#    define PYCTRL_FEEDER_API __declspec(dllexport)
#  else
#    define PYCTRL_FEEDER_API __declspec(dllimport)
#  endif
#else
#  define PYCTRL_FEEDER_API __attribute__((visibility("default")))
#endif

/** Number of feeder nodes; node 1 is the feeder head (next to the source). */
#define PYCTRL_FEEDER_NODES 34

/**
 * Steady-state voltage magnitudes for net active-power injections at unity
 * power factor, with a 230 V source.
 *
 * @param p_injection_w  n_nodes values, W, for nodes 1..34 (positive = export)
 * @param n_nodes        must be PYCTRL_FEEDER_NODES
 * @param v_out          receives n_nodes voltage magnitudes, V
 * @return 0, or -1 with pyctrl_sim_last_error() saying why (wrong n_nodes,
 *         a non-finite injection, no convergence, voltage collapse).
 */
PYCTRL_FEEDER_API int pyctrl_feeder_voltages(const double *p_injection_w, int n_nodes, double *v_out);

/**
 * The full solution: as pyctrl_feeder_voltages() with the source voltage
 * v_source (V), plus i_out[n] = current magnitude into node n+1 from its
 * parent (i_out[0]: from the source into the head), A, and *loss_w = ohmic
 * losses of all branches, W.  i_out and loss_w may be NULL.
 */
PYCTRL_FEEDER_API int pyctrl_feeder_solve(const double *p_injection_w, int n_nodes, double v_source, double *v_out,
                                          double *i_out, double *loss_w);

#ifdef __cplusplus
}
#endif

#endif /* PYCTRL_FEEDER_H */
