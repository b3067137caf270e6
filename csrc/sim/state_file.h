/*
 * state_file.h - the text state file of pyctrl-sim (--initial-state,
 * --final-state): everything needed to continue a run in a new process,
 * the way the paper's "dymosim" coupling restarts the simulator at every
 * communication step.  Not installed.
 *
 * Format, one "name = value" per line, numbers as %.17g (exact round trip),
 * '#' starts a comment line, blank lines are ignored:
 *
 *   model = room
 *   time = 900
 *   state.T_a = 19.3...         every state (required when read)
 *   input.y = 1                 every input (optional when read: default start)
 *   parameter.C_a = 2000000     every numeric parameter (optional: default)
 *   string.weather = /path.mos  every string parameter (optional: "")
 *   output.T_out = 4.2...       written for the reader's convenience, ignored when read
 *
 * A master process couples a controller by reading output.* (or state.*)
 * and rewriting input.* between two one-step runs.
 *
 * Models with a discrete part (update() != NULL) keep discrete state in
 * their data block, which this file cannot hold yet: both functions refuse
 * them (see the proposed model hook in csrc/sim/state_file.c).
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#ifndef PYCTRL_SIM_STATE_FILE_H
#define PYCTRL_SIM_STATE_FILE_H

#include "pyctrl_model.h"

/**
 * Read path into time, x[n_states], u[n_inputs], p[n_params] and
 * strings[n_string_params] (pointers into *store, which the caller frees;
 * strings not in the file are left as they are).  u and p must hold the
 * defaults on entry: names absent from the file keep them.  Returns 0, or
 * -1 with sim_set_error() naming the file, the line and the problem.
 */
int sim_state_file_read(const char *path, const pyctrl_model *m, double *time, double *x, double *u, double *p,
                        const char **strings, char **store);

/**
 * Write the state to path (through path.tmp and a rename, so a reader or a
 * crash never sees half a file, and path may be the file just read).
 * out[n_outputs] may be NULL.  Returns 0, or -1 with sim_set_error().
 */
int sim_state_file_write(const char *path, const pyctrl_model *m, double time, const double *x, const double *u,
                         const double *p, const char *const *strings, const double *out);

/** 0 if m can be saved and restored, else -1 with sim_set_error() saying why. */
int sim_state_file_supported(const pyctrl_model *m, const char *option);

#endif /* PYCTRL_SIM_STATE_FILE_H */
