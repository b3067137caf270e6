/*
 * ctrl_core.h - what the FMI 2.0 and FMI 3.0 faces of a controller FMU
 * (ctrl_fmi2.c, ctrl_fmi3.c) share: loading libpyctrl at run time, the
 * sampling of exchange() inside a step, and the FMU state.
 *
 * The FMU binary does not link libpyctrl: it finds the one of the pyctrl
 * installation it was exported from (or $PYCTRL_LIB_DIR, or one already
 * in the process) and opens it with RTLD_GLOBAL, so that libpyctrl finds
 * its Python the way it always does and numpy's extension modules see
 * libpython's symbols.  One libpyctrl, so one interpreter, per process,
 * however many controller FMUs the host loads.
 *
 * ctrl_config.h (written by `pyctrl fmu export-controller`) defines
 * CTRL_GUID, CTRL_NU, CTRL_NY, CTRL_TARGET, CTRL_SETTINGS,
 * CTRL_SAMPLE_PERIOD, CTRL_LIBPYCTRL and CTRL_CARRIES_MODULE.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#ifndef PYCTRL_CTRL_CORE_H
#define PYCTRL_CTRL_CORE_H

#include "pyctrl.h"

#include <stddef.h>

/* The libpyctrl calls used, as pointer types (tests/test_abi_agreement.py
 * checks each against pyctrl.h). */
typedef pyctrl_controller *pyctrl_new_fn(const char *target, const char *settings, int nu, int ny);
typedef int pyctrl_exchange_fn(pyctrl_controller *c, double time, const double *u, int nu, double *y, int ny);
typedef const char *pyctrl_last_error_fn(void);
typedef void pyctrl_free_fn(pyctrl_controller *c);
typedef int pyctrl_get_state_fn(pyctrl_controller *c, void **state, size_t *size);
typedef int pyctrl_set_state_fn(pyctrl_controller *c, const void *state, size_t size);
typedef void pyctrl_state_free_fn(void *state);

/* Value references: inputs, outputs, then the two string parameters. */
#define CTRL_VR_TARGET (CTRL_NU + CTRL_NY)
#define CTRL_VR_SETTINGS (CTRL_NU + CTRL_NY + 1)
/* FMI 3.0 only: its independent variable, time. */
#define CTRL_VR_TIME (CTRL_NU + CTRL_NY + 2)

/* is_error: 1 for an error, 0 for information. */
typedef void ctrl_log_fn(void *env, int is_error, const char *message);

typedef struct ctrl_core {
    ctrl_log_fn *log;
    void *log_env;
    char *target;    /* the string parameters' current values (malloc) */
    char *settings;
    char *resources; /* folder of the FMU's resources, or NULL */
    double u[CTRL_NU > 0 ? CTRL_NU : 1];
    double y[CTRL_NY > 0 ? CTRL_NY : 1];
    double t_start;
    double now;       /* the end of the last step (the start time before any) */
    long long next_k; /* index of the next sample instant t_start + k * period */
    int started;      /* the controller exists (after initialisation) */
    pyctrl_controller *c;
} ctrl_core;

/* 0, or -1 after logging why (libpyctrl not found, out of memory). */
int ctrl_core_init(ctrl_core *core, const char *resources, ctrl_log_fn *log, void *log_env);
void ctrl_core_release(ctrl_core *core);
/* Back to the freshly instantiated state (the controller is freed). */
void ctrl_core_reset(ctrl_core *core);
/* The string parameters back to their start values (fmi2Reset, fmi3Reset). */
int ctrl_core_defaults(ctrl_core *core);
/* which = CTRL_VR_TARGET or CTRL_VR_SETTINGS; only before ctrl_core_start. */
int ctrl_core_set_string(ctrl_core *core, unsigned vr, const char *value);
const char *ctrl_core_get_string(const ctrl_core *core, unsigned vr);
/* Create the controller (end of initialisation). */
int ctrl_core_start(ctrl_core *core, double t_start);
/* Call exchange at the sample instants of [t, t + h) (or once, at t). */
int ctrl_core_step(ctrl_core *core, double t, double h);

/* A saved FMU state: the sampling position, inputs, outputs and the
 * controller's own state (libpyctrl's bytes). */
typedef struct ctrl_state {
    double t_start; /* the first sample instant: a fresh instance restored from this state needs it */
    double now;
    long long next_k;
    int started;
    double u[CTRL_NU > 0 ? CTRL_NU : 1];
    double y[CTRL_NY > 0 ? CTRL_NY : 1];
    void *blob; /* from pyctrl_get_state, or malloc (deserialised) */
    size_t blob_size;
    int blob_from_lib;
} ctrl_state;

int ctrl_core_get_state(ctrl_core *core, ctrl_state **out);
int ctrl_core_set_state(ctrl_core *core, const ctrl_state *s);
void ctrl_state_free(ctrl_state *s);
size_t ctrl_state_size(const ctrl_state *s);
void ctrl_state_write(const ctrl_state *s, unsigned char *buf);
int ctrl_state_read(ctrl_core *core, const unsigned char *buf, size_t size, ctrl_state **out);

#endif
