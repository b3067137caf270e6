/*
 * run.c - the pyctrl_sim_run() loop: what Modelica-generated code does for
 * a plant + sampled controller, with SUNDIALS CVODE (BDF, Newton, dense).
 *
 *   init:    parameters, x0, controller = create(target, settings)
 *   sample k (t_k = start + k*period while t_k <= stop):
 *            integrate to t_k (CVodeSetStopTime: never past the event),
 *            u = measurements(t_k), y = exchange(t_k, u), inputs = y,
 *            record the post-event row, CVodeReInit (inputs jumped)
 *   end:     integrate to stop if it is not a sample, record it,
 *            destroy the controller (always, also on error)
 *
 * The per-sample path does no allocation and no formatting besides the
 * CSV row: every buffer is sized before the first sample.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "pyctrl_sim.h"

#include "pyctrl_model.h"
#include "sim_internal.h"

#include <cvode/cvode.h>
#include <nvector/nvector_serial.h>
#include <sunlinsol/sunlinsol_band.h>
#include <sunlinsol/sunlinsol_dense.h>
#include <sunmatrix/sunmatrix_band.h>
#include <sunmatrix/sunmatrix_dense.h>

#include <errno.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define SIM_ATOL 1e-8
/* CVODE's default of 500 steps per CVode() call is too low for long sample
 * periods; this still catches a solver that is stuck. */
#define SIM_MAX_STEPS 100000L

struct pyctrl_sim_result {
    int rows;
    int cols;
    int cap;
    const char **names;   /* static strings from the model's table */
    double *data;         /* rows x cols, row-major */
    long steps;
    long rhs_evals;
    long exchanges;
};

/* Where a result column takes its value from. */
typedef enum { SRC_TIME, SRC_STATE, SRC_OUTPUT, SRC_INPUT } column_source;

typedef struct column {
    column_source source;
    int index;
} column;

typedef struct sim_state {
    const pyctrl_model *m;
    double *p;
    double *u;
    double *out;
    double *cu;          /* controller inputs (measurements) */
    double *cy;          /* controller outputs (commands) */
    column *columns;
    const char **descriptions;
    const char **param_names;
    const char **param_descriptions;
    const char **strings;  /* string parameter values, "" when not set */
    char *string_store;    /* copies of the --param texts they point into */
    void *data;            /* what the model's setup() made, or NULL */
    char cvode_msg[512]; /* last message from CVODE's error handler */
} sim_state;

static volatile sig_atomic_t stop_requested;

void pyctrl_sim_request_stop(void)
{
    stop_requested = 1;
}

const char *pyctrl_sim_last_error(void)
{
    return sim_get_error();
}

/* ---- results ---- */

int pyctrl_sim_result_rows(const pyctrl_sim_result *r)
{
    return r != NULL ? r->rows : 0;
}

int pyctrl_sim_result_cols(const pyctrl_sim_result *r)
{
    return r != NULL ? r->cols : 0;
}

const char *pyctrl_sim_result_name(const pyctrl_sim_result *r, int col)
{
    if (r == NULL || col < 0 || col >= r->cols) {
        return NULL;
    }
    return r->names[col];
}

const double *pyctrl_sim_result_data(const pyctrl_sim_result *r)
{
    return r != NULL ? r->data : NULL;
}

int pyctrl_sim_result_stats(const pyctrl_sim_result *r, long *steps, long *rhs_evals, long *exchanges)
{
    if (r == NULL) {
        return -1;
    }
    if (steps != NULL) {
        *steps = r->steps;
    }
    if (rhs_evals != NULL) {
        *rhs_evals = r->rhs_evals;
    }
    if (exchanges != NULL) {
        *exchanges = r->exchanges;
    }
    return 0;
}

void pyctrl_sim_result_free(pyctrl_sim_result *r)
{
    if (r == NULL) {
        return;
    }
    free(r->names);
    free(r->data);
    free(r);
}

/* ---- models ---- */

int pyctrl_sim_model_count(void)
{
    return pyctrl_model_count();
}

const char *pyctrl_sim_model_name(int i)
{
    const pyctrl_model *m = pyctrl_model_at(i);
    return m != NULL ? m->name : NULL;
}

/* ---- argument parsing ---- */

static int parse_number(const char *text, double *value)
{
    char *end;
    errno = 0;
    *value = strtod(text, &end);
    if (end == text || *end != '\0' || errno == ERANGE || !isfinite(*value)) {
        return -1;
    }
    return 0;
}

static void known_parameters(const pyctrl_model *m, char *buf, size_t cap)
{
    int i;
    size_t used = 0;
    buf[0] = '\0';
    for (i = 0; i < m->n_vars && used + 1 < cap; i++) {
        if (m->vars[i].causality == PYCTRL_PARAMETER) {
            int n = snprintf(buf + used, cap - used, "%s%s", used > 0 ? ", " : "", m->vars[i].name);
            if (n < 0) {
                break;
            }
            used += (size_t)n;
        }
    }
}

/* "name=value,name=value" into p[]; whitespace around items is ignored. */
/* Append a copy of value to store (as large as the --param text) and return it. */
static const char *store_string(char *store, size_t *used, const char *value)
{
    char *copy = store + *used;
    size_t n = strlen(value) + 1;
    memcpy(copy, value, n);
    *used += n;
    return copy;
}

static int apply_params(const pyctrl_model *m, double *p, const char **strings, char *store,
                        const char *params)
{
    size_t store_used = 0, *used_store = &store_used;
    char item[256];
    const char *s = params;

    while (s != NULL && *s != '\0') {
        const char *comma = strchr(s, ',');
        size_t len = comma != NULL ? (size_t)(comma - s) : strlen(s);
        char *eq, *name, *value, *end;
        double v;

        if (len >= sizeof item) {
            sim_set_error("pyctrl-sim: --param \"%.40s...\" is too long", s);
            return -1;
        }
        memcpy(item, s, len);
        item[len] = '\0';
        s = comma != NULL ? comma + 1 : NULL;

        name = item;
        while (*name == ' ') {
            name++;
        }
        if (*name == '\0') {
            continue; /* tolerate "a=1,,b=2" and a trailing comma */
        }
        eq = strchr(name, '=');
        if (eq == NULL) {
            sim_set_error("pyctrl-sim: --param \"%s\": expected name=value", name);
            return -1;
        }
        *eq = '\0';
        value = eq + 1;
        for (end = eq; end > name && end[-1] == ' '; end--) {
            end[-1] = '\0';
        }
        while (*value == ' ') {
            value++;
        }
        for (end = value + strlen(value); end > value && end[-1] == ' '; end--) {
            end[-1] = '\0';
        }
        if (pyctrl_model_string_param_index(m, name) >= 0) {
            strings[pyctrl_model_string_param_index(m, name)] = store_string(store, used_store, value);
            continue;
        }
        if (pyctrl_model_var_find(m, PYCTRL_PARAMETER, name) == NULL) {
            char known[512];
            known_parameters(m, known, sizeof known);
            sim_set_error("pyctrl-sim: --param %s: model %s has no parameter \"%s\" (known: %s)", name, m->name,
                          name, known);
            return -1;
        }
        if (parse_number(value, &v) != 0) {
            sim_set_error("pyctrl-sim: --param %s: value \"%s\" is not a finite number", name, value);
            return -1;
        }
        pyctrl_model_set_parameter(m, p, name, v);
    }
    return 0;
}

/* ---- CVODE glue ---- */

static int rhs(realtype t, N_Vector x, N_Vector dx, void *user_data)
{
    sim_state *s = user_data;
    /* Positive = recoverable: CVODE retries with a smaller step. */
    return s->m->derivatives(s->data, s->p, t, N_VGetArrayPointer(x), s->u, N_VGetArrayPointer(dx)) != 0 ? 1 : 0;
}

static void cvode_error(int error_code, const char *module, const char *function, char *msg, void *user_data)
{
    sim_state *s = user_data;
    snprintf(s->cvode_msg, sizeof s->cvode_msg, "%s %s (%d): %s", module, function, error_code, msg);
}

/* CVodeReInit zeroes CVODE's counters, so they are summed before each. */
static void add_counters(void *cvode, pyctrl_sim_result *r)
{
    long steps = 0, nfe = 0, nfe_ls = 0;
    CVodeGetNumSteps(cvode, &steps);
    CVodeGetNumRhsEvals(cvode, &nfe);
    /* The dense Jacobian is built by finite differences: those RHS calls
     * are counted separately by the linear solver interface. */
    CVodeGetNumLinRhsEvals(cvode, &nfe_ls);
    r->steps += steps;
    r->rhs_evals += nfe + nfe_ls;
}

/* ---- the run ---- */

static void fill_row(const sim_state *s, const pyctrl_sim_result *r, double t, const double *x, double *row)
{
    int c;
    for (c = 0; c < r->cols; c++) {
        const column *col = &s->columns[c];
        switch (col->source) {
        case SRC_TIME: row[c] = t; break;
        case SRC_STATE: row[c] = x[col->index]; break;
        case SRC_OUTPUT: row[c] = s->out[col->index]; break;
        case SRC_INPUT: row[c] = s->u[col->index]; break;
        }
    }
}

/* Columns: time, states, outputs that are not a state seen from outside
 * (same name), inputs.  Returns the count. */
static int build_columns(const pyctrl_model *m, column *columns, const char **names, const char **descriptions)
{
    int n = 0, i;
    columns[n].source = SRC_TIME;
    columns[n].index = 0;
    names[n] = "time";
    descriptions[n] = "Simulation time [s]";
    n++;
    for (i = 0; i < m->n_states; i++) {
        const pyctrl_model_var *v = pyctrl_model_var_at(m, PYCTRL_STATE, i);
        columns[n].source = SRC_STATE;
        columns[n].index = i;
        names[n] = v->name;
        descriptions[n] = v->description;
        n++;
    }
    for (i = 0; i < m->n_outputs; i++) {
        const pyctrl_model_var *v = pyctrl_model_var_at(m, PYCTRL_OUTPUT, i);
        if (pyctrl_model_var_find(m, PYCTRL_STATE, v->name) != NULL) {
            continue;
        }
        columns[n].source = SRC_OUTPUT;
        columns[n].index = i;
        names[n] = v->name;
        descriptions[n] = v->description;
        n++;
    }
    for (i = 0; i < m->n_inputs; i++) {
        const pyctrl_model_var *v = pyctrl_model_var_at(m, PYCTRL_INPUT, i);
        columns[n].source = SRC_INPUT;
        columns[n].index = i;
        names[n] = v->name;
        descriptions[n] = v->description;
        n++;
    }
    return n;
}

/*
 * Integrate from *t_prev to t_end.  A model with a discrete part is stopped
 * at each of its instants j*discrete_period on the way; update() runs there,
 * and if it changed what the derivatives depend on, CVODE restarts.
 */
static int advance(sim_state *s, void *cvode, N_Vector x, double *t_prev, double t_end, pyctrl_sim_result *r)
{
    const pyctrl_model *m = s->m;
    const double dp = m->update != NULL ? m->discrete_period : 0.0;
    while (*t_prev < t_end) {
        double t_next = t_end;
        int discrete = 0;
        realtype t_reached = *t_prev;
        if (dp > 0.0) {
            /* The next instant strictly after t_prev; one within rounding
             * of t_end is t_end itself (samples often coincide with it). */
            double t_d = (floor(*t_prev / dp * (1.0 + 4.0 * DBL_EPSILON)) + 1.0) * dp;
            if (t_d <= t_end + 4.0 * DBL_EPSILON * fabs(t_end)) {
                t_next = t_d < t_end ? t_d : t_end;
                discrete = 1;
            }
        }
        CVodeSetStopTime(cvode, t_next);
        if (CVode(cvode, t_next, x, &t_reached, CV_NORMAL) < 0) {
            sim_set_error("pyctrl-sim: CVODE failed integrating model %s from t=%.17g to t=%.17g: %s", m->name,
                          *t_prev, t_next, s->cvode_msg);
            return -1;
        }
        *t_prev = t_next;
        if (discrete) {
            int changed = m->update(s->data, s->p, t_next, N_VGetArrayPointer(x), s->u);
            if (changed < 0) {
                sim_set_error("pyctrl-sim: model %s: discrete update failed at t=%.17g", m->name, t_next);
                return -1;
            }
            if (changed > 0) {
                add_counters(cvode, r);
                if (CVodeReInit(cvode, t_next, x) != CV_SUCCESS) {
                    sim_set_error("pyctrl-sim: CVodeReInit at t=%.17g failed: %s", t_next, s->cvode_msg);
                    return -1;
                }
            }
        }
    }
    return 0;
}

int pyctrl_sim_run(const char *model, const char *controller, const char *settings, double start_time,
                   double stop_time, double period, double rtol, const char *params, const char *output,
                   pyctrl_sim_result **result)
{
    const pyctrl_model *m = NULL;
    const sim_controller_ops *ops;
    sim_state s;
    pyctrl_sim_result *r = NULL;
    sim_writer *writer = NULL;
    void *ctrl = NULL;
    SUNContext sunctx = NULL;
    N_Vector x = NULL;
    SUNMatrix jac = NULL;
    SUNLinearSolver ls = NULL;
    void *cvode = NULL;
    double *xd, *row;
    double n_samples_d, t_prev, t_last_sample;
    long k, n_samples;
    int rc = PYCTRL_SIM_EINVAL;
    int started = 0;
    int i, ncols_max, jumped;

    memset(&s, 0, sizeof s);
    sim_clear_error();
    if (result != NULL) {
        *result = NULL;
    }

    /* -- validate everything before anything is created -- */
    if (model == NULL || (m = pyctrl_model_find(model)) == NULL) {
        sim_set_error("pyctrl-sim: unknown model \"%s\" (see --list-models)", model != NULL ? model : "(null)");
        goto cleanup;
    }
    if (controller == NULL || controller[0] == '\0') {
        sim_set_error("pyctrl-sim: --controller is required (e.g. native:hysteresis or pyctrl.controllers:Hysteresis)");
        goto cleanup;
    }
    if (!isfinite(start_time) || !isfinite(stop_time)) {
        sim_set_error("pyctrl-sim: --start-time and --stop-time must be finite, got %g and %g", start_time, stop_time);
        goto cleanup;
    }
    if (!(period > 0.0) || !isfinite(period)) {
        sim_set_error("pyctrl-sim: --period must be > 0, got %g", period);
        goto cleanup;
    }
    if (start_time > stop_time) {
        sim_set_error("pyctrl-sim: --start-time %g is after --stop-time %g", start_time, stop_time);
        goto cleanup;
    }
    if (!(rtol > 0.0) || !isfinite(rtol)) {
        sim_set_error("pyctrl-sim: --rtol must be > 0, got %g", rtol);
        goto cleanup;
    }
    /* Samples at start + k*period for k = 0..n-1 while <= stop; the slack
     * absorbs rounding in (stop - start)/period for exact multiples. */
    n_samples_d = floor((stop_time - start_time) / period * (1.0 + 4.0 * DBL_EPSILON)) + 1.0;
    ncols_max = 1 + m->n_states + m->n_outputs + m->n_inputs;
    if (n_samples_d + 1.0 > (double)INT_MAX / (double)ncols_max) {
        sim_set_error("pyctrl-sim: %.0f samples (--stop-time - --start-time)/--period is too many", n_samples_d);
        goto cleanup;
    }
    n_samples = (long)n_samples_d;
    ops = sim_controller_select(controller);
    if (ops == NULL) {
        goto cleanup;
    }

    /* -- allocate everything the loop needs -- */
    s.m = m;
    s.p = calloc((size_t)m->n_params + 1, sizeof(double));
    s.u = calloc((size_t)m->n_inputs + 1, sizeof(double));
    s.out = calloc((size_t)m->n_outputs + 1, sizeof(double));
    s.cu = calloc((size_t)m->n_measurements + 1, sizeof(double));
    s.cy = calloc((size_t)m->n_commands + 1, sizeof(double));
    s.columns = calloc((size_t)ncols_max, sizeof *s.columns);
    s.descriptions = calloc((size_t)ncols_max, sizeof *s.descriptions);
    s.param_names = calloc((size_t)m->n_params + 1, sizeof *s.param_names);
    s.param_descriptions = calloc((size_t)m->n_params + 1, sizeof *s.param_descriptions);
    r = calloc(1, sizeof *r);
    if (s.p == NULL || s.u == NULL || s.out == NULL || s.cu == NULL || s.cy == NULL || s.columns == NULL ||
        s.descriptions == NULL || s.param_names == NULL || s.param_descriptions == NULL || r == NULL) {
        sim_set_error("pyctrl-sim: out of memory setting up model %s", m->name);
        goto cleanup;
    }
    r->names = calloc((size_t)ncols_max, sizeof *r->names);
    if (r->names == NULL) {
        sim_set_error("pyctrl-sim: out of memory setting up model %s", m->name);
        goto cleanup;
    }
    r->cols = build_columns(m, s.columns, r->names, s.descriptions);
    r->cap = (int)n_samples + 1; /* every sample + the stop time */
    r->data = malloc((size_t)r->cap * (size_t)r->cols * sizeof(double));
    if (r->data == NULL) {
        sim_set_error("pyctrl-sim: out of memory for %d result rows of %d columns", r->cap, r->cols);
        goto cleanup;
    }
    for (i = 0; i < m->n_params; i++) {
        const pyctrl_model_var *v = pyctrl_model_var_at(m, PYCTRL_PARAMETER, i);
        s.param_names[i] = v->name;
        s.param_descriptions[i] = v->description;
    }

    pyctrl_model_defaults(m, s.p, s.u);
    s.strings = calloc((size_t)m->n_string_params + 1, sizeof *s.strings);
    s.string_store = malloc(params != NULL ? strlen(params) + 1 : 1);
    if (s.strings == NULL || s.string_store == NULL) {
        sim_set_error("pyctrl-sim: out of memory setting up model %s", m->name);
        goto cleanup;
    }
    for (i = 0; i < m->n_string_params; i++) {
        s.strings[i] = "";
    }
    if (apply_params(m, s.p, s.strings, s.string_store, params) != 0) {
        goto cleanup;
    }
    if (m->setup != NULL) {
        char err[1024];
        err[0] = '\0';
        if (m->setup(s.p, s.strings, &s.data, err, (int)sizeof err) != 0) {
            sim_set_error("pyctrl-sim: model %s: %s", m->name, err[0] ? err : "setup failed");
            goto cleanup;
        }
    }

    /* The output is opened before the controller and the solver exist, so
     * that a bad path fails fast without starting Python. */
    if (output != NULL && output[0] != '\0') {
        writer = sim_writer_open(output, r->cols, r->names, s.descriptions, m->n_params, s.param_names,
                                 s.param_descriptions, s.p);
        if (writer == NULL) {
            goto cleanup;
        }
    }

    /* -- solver -- */
    rc = PYCTRL_SIM_EFAIL;
    if (SUNContext_Create(NULL, &sunctx) != 0) {
        sim_set_error("pyctrl-sim: SUNContext_Create failed");
        goto cleanup;
    }
    x = N_VNew_Serial(m->n_states, sunctx);
    if (x == NULL) {
        sim_set_error("pyctrl-sim: N_VNew_Serial(%d) failed", m->n_states);
        goto cleanup;
    }
    xd = N_VGetArrayPointer(x);
    if (m->initial_state(s.data, s.p, start_time, xd) != 0) {
        sim_set_error("pyctrl-sim: model %s: initial state could not be computed from the parameters", m->name);
        goto cleanup;
    }
    if (m->update != NULL && m->update(s.data, s.p, start_time, xd, s.u) < 0) {
        sim_set_error("pyctrl-sim: model %s: discrete update failed at t=%.17g", m->name, start_time);
        goto cleanup;
    }
    cvode = CVodeCreate(CV_BDF, sunctx);
    if (cvode == NULL) {
        sim_set_error("pyctrl-sim: CVodeCreate failed");
        goto cleanup;
    }
    if (m->half_bandwidth > 0 && m->half_bandwidth < m->n_states - 1) {
        jac = SUNBandMatrix(m->n_states, m->half_bandwidth, m->half_bandwidth, sunctx);
        ls = jac != NULL ? SUNLinSol_Band(x, jac, sunctx) : NULL;
    } else {
        jac = SUNDenseMatrix(m->n_states, m->n_states, sunctx);
        ls = jac != NULL ? SUNLinSol_Dense(x, jac, sunctx) : NULL;
    }
    if (CVodeSetErrHandlerFn(cvode, cvode_error, &s) != CV_SUCCESS ||
        CVodeInit(cvode, rhs, start_time, x) != CV_SUCCESS ||
        CVodeSStolerances(cvode, rtol, SIM_ATOL) != CV_SUCCESS ||
        CVodeSetUserData(cvode, &s) != CV_SUCCESS ||
        ls == NULL || CVodeSetLinearSolver(cvode, ls, jac) != CV_SUCCESS ||
        CVodeSetMaxNumSteps(cvode, SIM_MAX_STEPS) != CV_SUCCESS) {
        sim_set_error("pyctrl-sim: setting up CVODE for model %s failed: %s", m->name, s.cvode_msg);
        goto cleanup;
    }

    /* -- controller (initialisation, like the ExternalObject constructor) -- */
    ctrl = ops->create(controller, settings, m->n_measurements, m->n_commands);
    if (ctrl == NULL) {
        goto cleanup;
    }
    started = 1;

    /* -- samples -- */
    t_prev = start_time;
    t_last_sample = start_time;
    for (k = 0; k < n_samples; k++) {
        double t_k = start_time + (double)k * period;
        if (t_k > stop_time) {
            t_k = stop_time; /* only within the rounding slack above */
        }
        if (t_k > t_prev && advance(&s, cvode, x, &t_prev, t_k, r) != 0) {
            goto cleanup;
        }
        if (m->outputs(s.data, s.p, t_k, xd, s.u, s.out) != 0) {
            sim_set_error("pyctrl-sim: model %s: outputs could not be evaluated at t=%.17g", m->name, t_k);
            goto cleanup;
        }
        for (i = 0; i < m->n_measurements; i++) {
            s.cu[i] = s.out[m->measurements[i]];
        }
        if (ops->exchange(ctrl, t_k, s.cu, m->n_measurements, s.cy, m->n_commands) != 0) {
            sim_set_error("pyctrl-sim: controller %s failed at t=%.17g: %s", controller, t_k, ops->last_error());
            goto cleanup;
        }
        r->exchanges++;
        jumped = 0;
        for (i = 0; i < m->n_commands; i++) {
            /* != also catches a NaN command: that restarts too. */
            if (!(s.u[m->commands[i]] == s.cy[i])) {
                jumped = 1;
            }
            s.u[m->commands[i]] = s.cy[i];
        }
        /* Post-event values: outputs that depend on the inputs changed. */
        m->outputs(s.data, s.p, t_k, xd, s.u, s.out);
        row = r->data + (size_t)r->rows * (size_t)r->cols;
        fill_row(&s, r, t_k, xd, row);
        r->rows++;
        if (writer != NULL && sim_writer_row(writer, row) != 0) {
            goto cleanup;
        }
        /* An input jumped: the right-hand side is discontinuous at t_k, so
         * the BDF history is invalid and CVODE must restart (what a
         * Modelica tool does after an event).  If every input kept its
         * value, the ODE is smooth through t_k and restarting would only
         * cost steps (order 1, tiny h), so the history is kept. */
        if (jumped || k == 0) {
            add_counters(cvode, r);
            if (CVodeReInit(cvode, t_k, x) != CV_SUCCESS) {
                sim_set_error("pyctrl-sim: CVodeReInit at t=%.17g failed: %s", t_k, s.cvode_msg);
                goto cleanup;
            }
        }
        t_prev = t_k;
        t_last_sample = t_k;
        if (stop_requested) {
            sim_set_error("pyctrl-sim: stopped on request at t=%.17g (results are complete up to there)", t_k);
            rc = PYCTRL_SIM_ESTOPPED;
            goto cleanup;
        }
    }

    /* -- the stop time, if it is not a sample instant -- */
    if (stop_time > t_last_sample) {
        if (advance(&s, cvode, x, &t_prev, stop_time, r) != 0) {
            goto cleanup;
        }
        m->outputs(s.data, s.p, stop_time, xd, s.u, s.out);
        row = r->data + (size_t)r->rows * (size_t)r->cols;
        fill_row(&s, r, stop_time, xd, row);
        r->rows++;
        if (writer != NULL && sim_writer_row(writer, row) != 0) {
            goto cleanup;
        }
    }
    rc = PYCTRL_SIM_OK;

cleanup:
    if (ctrl != NULL) {
        ops->destroy(ctrl);
    }
    if (cvode != NULL && r != NULL) {
        add_counters(cvode, r);
    }
    if (writer != NULL) {
        /* Keep what was computed, also after a failure (.mat: only if
         * there is at least one row; an empty trajectory helps nobody). */
        if (r != NULL && r->rows > 0) {
            if (sim_writer_close(writer, r->data, r->rows) != 0 && rc == PYCTRL_SIM_OK) {
                rc = PYCTRL_SIM_EFAIL;
            }
        } else {
            sim_writer_abort(writer);
        }
    }
    CVodeFree(&cvode);
    if (ls != NULL) {
        SUNLinSolFree(ls);
    }
    if (jac != NULL) {
        SUNMatDestroy(jac);
    }
    if (x != NULL) {
        N_VDestroy(x);
    }
    if (sunctx != NULL) {
        SUNContext_Free(&sunctx);
    }
    free(s.p);
    free(s.u);
    free(s.out);
    free(s.cu);
    free(s.cy);
    free(s.columns);
    free(s.descriptions);
    free(s.param_names);
    free(s.param_descriptions);
    free((void *)s.strings);
    free(s.string_store);
    if (m != NULL && m->teardown != NULL) {
        m->teardown(s.data);
    }
    stop_requested = 0;
    if (result != NULL && started) {
        *result = r;
    } else {
        pyctrl_sim_result_free(r);
    }
    return rc;
}
