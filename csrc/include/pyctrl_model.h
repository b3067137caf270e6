/*
 * pyctrl_model.h - the internal C interface of plant models (ODE systems)
 * that pyctrl-sim integrates and that a later FMI 2.0 wrapper exports.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 *
 * Why an internal interface and FMI glue later, rather than writing the
 * models against fmi2Functions.h directly:
 *
 *  - FMI 2.0 Model Exchange is a stateful, instance-based C API with a
 *    mode state machine (instantiated, initialization, event, continuous
 *    time), callbacks for logging and memory, value references and string
 *    GUIDs.  A plant model only needs four pure functions: initial state,
 *    der(x) = f(t, x, u), outputs = g(t, x, u), and its variable table.
 *    Writing the equations against that small interface keeps model.c
 *    reading like the equations, with no solver, no Python and no FMI
 *    bookkeeping in it.
 *  - The same split is what modelica/Reference-FMUs does (model.c per model
 *    plus shared fmi2Functions.c glue), and it is what lets one model source
 *    serve pyctrl-sim (CVODE, here), a Co-Simulation FMU (glue + a fixed
 *    step or CVODE solver inside the FMU) and unit tests.
 *  - The functions are pure in (p, t, x, u): all memory is owned by the
 *    caller, so an FMU instance simply holds arrays p[], x[], u[] and calls
 *    these.  The variable table maps directly to modelDescription.xml:
 *    value reference = position in the table, causality and start come
 *    from the entry, unit and description are copied.
 *
 * Models that need data from files (a weather file, occupant profiles)
 * declare string parameters and a setup() that reads them into an instance
 * block; the equations receive that block as `data` (NULL for models
 * without setup).  The FMU wrapper maps string parameters to FMI String
 * variables.
 *
 * Conventions: all numeric values are doubles.  Every variable has a kind
 * (parameter, state, input, output) and an index into the caller's array
 * of that kind.  An output whose name equals a state's name is that state
 * seen from outside (FMI would call it an alias): writers show it once.
 */
#ifndef PYCTRL_MODEL_H
#define PYCTRL_MODEL_H

#ifdef __cplusplus
extern "C" {
#endif

/** Causality of a model variable (FMI 2.0: parameter, local state, input, output). */
typedef enum pyctrl_causality {
    PYCTRL_PARAMETER = 0,
    PYCTRL_STATE = 1,
    PYCTRL_INPUT = 2,
    PYCTRL_OUTPUT = 3
} pyctrl_causality;

/** One row of a model's variable table. */
typedef struct pyctrl_model_var {
    const char *name;          /* unique within its causality, e.g. "T_a" */
    pyctrl_causality causality;
    int index;                 /* position in the p[], x[], u[] or out[] array */
    const char *unit;          /* "degC", "J/K", "" for dimensionless */
    double start;              /* default (parameter), start (state, input); ignored for outputs */
    const char *description;
} pyctrl_model_var;

/**
 * The values a parameter or a command (an input the controller sets) may
 * take, inclusive of max, and of min unless min_open.  A name ending in
 * '*' covers every variable whose name starts with what precedes it
 * ("dhw_cmd[*").  Parameters outside their range are refused before a run
 * starts; commands outside it are saturated by the model (as actuators
 * do) and reported; see csrc/sim/ranges.c for the defaults by unit that
 * apply to parameters a model does not list.
 */
typedef struct pyctrl_model_range {
    const char *name;
    double min;
    double max;
    int min_open;
} pyctrl_model_range;

/**
 * A plant model: its sizes, variable table and equations.  Instances are
 * static const; nothing is allocated by a model.
 *
 * Return values of the function pointers: 0 on success, non-zero if the
 * equations cannot be evaluated at this point (the solver may then retry
 * with a smaller step, like fmi2Discard).
 */
typedef struct pyctrl_model {
    const char *name;          /* registry name, e.g. "room" */
    const char *description;

    int n_params;
    int n_states;
    int n_inputs;
    int n_outputs;

    const pyctrl_model_var *vars;
    int n_vars;

    /* Which outputs the controller measures (controller u, in this order)
     * and which inputs it commands (controller y, in this order). */
    const int *measurements;
    int n_measurements;
    const int *commands;
    int n_commands;

    /** Names and descriptions of string parameters (file paths), or NULL. */
    const char *const *string_params;
    const char *const *string_param_descriptions;
    int n_string_params;

    /** Optional (NULL if the model needs no data): read files named by the
     *  string parameters (strings[i] for string_params[i]; "" if not set)
     *  into a block the equations get as `data`.  0 on success, else a
     *  message naming the file and what is wrong in err. */
    int (*setup)(const double *p, const char *const *strings, void **data, char *err, int err_cap);
    /** Free what setup() made; NULL-safe. */
    void (*teardown)(void *data);

    /** x0 from the parameters (start values may depend on parameters). */
    int (*initial_state)(const void *data, const double *p, double t0, double *x0);
    /** dx = der(x) = f(t, x, u). */
    int (*derivatives)(const void *data, const double *p, double t, const double *x, const double *u, double *dx);
    /** out = g(t, x, u). */
    int (*outputs)(const void *data, const double *p, double t, const double *x, const double *u, double *out);

    /** Discrete-time part (NULL / 0 if none): the harness stops at every
     *  t = j*discrete_period (absolute time) and calls update(), which may
     *  change the discrete state kept in data (an inverter's trip timer,
     *  the current step of a profile).  Return 1 if something the
     *  derivatives depend on changed (the solver then restarts, as after a
     *  Modelica event), 0 if not, negative on error. */
    double discrete_period;
    int (*update)(void *data, const double *p, double t, const double *x, const double *u);

    /** Half-bandwidth of the Jacobian df/dx if the states are ordered so
     *  that it is banded (e.g. many decoupled units, unit-major), 0 for a
     *  dense Jacobian.  Lets the harness use a banded direct solver. */
    int half_bandwidth;

    /** Ranges of parameters and commands (see pyctrl_model_range), or NULL. */
    const pyctrl_model_range *ranges;
    int n_ranges;

    /** Independent blocks (0 / NULL if none): states 0 .. n_blocks *
     *  block_states - 1 form n_blocks blocks of block_states each, block b
     *  starting at b * block_states, and the derivatives of a block depend
     *  on its own states only (what couples blocks is held between the
     *  model's instants, as the neighbourhood's feeder).  The states after
     *  the blocks must have rates that depend on no state (integrals of
     *  held powers), constant between instants and input changes.
     *  block_derivatives evaluates block b alone, xb and dxb being that
     *  block's slices, and gives what derivatives() gives for it.  Lets the
     *  harness integrate each block on its own (csrc/sim/blocks.h). */
    int n_blocks;
    int block_states;
    int (*block_derivatives)(const void *data, const double *p, double t, int b, const double *xb, const double *u,
                             double *dxb);
} pyctrl_model;

/* ---- registry and helpers (csrc/models/registry.c); not exported ---- */

/** The model called name, or NULL. */
const pyctrl_model *pyctrl_model_find(const char *name);

/** Number of registered models; pyctrl_model_at(i) for 0 <= i < count. */
int pyctrl_model_count(void);
const pyctrl_model *pyctrl_model_at(int i);

/** Fill p[] with the defaults from the variable table and u[] with input starts. */
void pyctrl_model_defaults(const pyctrl_model *m, double *p, double *u);

/** The variable of that causality and name, or NULL. */
const pyctrl_model_var *pyctrl_model_var_find(const pyctrl_model *m, pyctrl_causality c, const char *name);

/** The variable of that causality and index, or NULL. */
const pyctrl_model_var *pyctrl_model_var_at(const pyctrl_model *m, pyctrl_causality c, int index);

/** Index of the string parameter called name, or -1. */
int pyctrl_model_string_param_index(const pyctrl_model *m, const char *name);

/** Set parameter name to value in p[]: 0 on success, -1 if there is no such parameter. */
int pyctrl_model_set_parameter(const pyctrl_model *m, double *p, const char *name, double value);

#ifdef __cplusplus
}
#endif

#endif /* PYCTRL_MODEL_H */
