/*
 * run.c - the pyctrl_sim_run() loop: what Modelica-generated code does for
 * a plant + sampled controller, with SUNDIALS CVODE (integrator.c: BDF,
 * Newton, dense or banded).
 *
 *   init:    parameters (defaults, --initial-state file, --param), x0
 *            (initial_state() or the file), controller = create(target, settings)
 *   sample k (t_k = start + k*period while t_k <= stop):
 *            integrate to t_k (never past the event),
 *            u = measurements(t_k), y = exchange(t_k, u), inputs = y,
 *            record the post-event row, restart CVODE (inputs jumped)
 *   end:     integrate to stop if it is not a sample, record it, write the
 *            --final-state file, destroy the controller (always, also on error)
 *
 * Controller "none" makes no exchange: the inputs keep their start values
 * or those of the --initial-state file (a master process then commands
 * the plant through state files, one process per step).
 *
 * The per-sample path does no allocation and no formatting besides the
 * CSV row: every buffer is sized before the first sample.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "pyctrl_sim.h"

#include "integrator.h"
#include "pyctrl.h"
#include "pyctrl_model.h"
#include "ranges.h"
#include "sim_internal.h"
#include "state_file.h"

#include <errno.h>
#include <float.h>
#include <limits.h>
#include <math.h>
#include <pthread.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

/* The controller target that makes no exchange (inputs are held). */
#define SIM_NO_CONTROLLER "none"

struct pyctrl_sim_result {
    int rows;
    int cols;
    int cap;
    const char **names;   /* static strings from the model's table */
    double *data;         /* rows x cols, row-major */
    long steps;
    long rhs_evals;
    long exchanges;
    long rejected;
    long events;
    const char *integrator; /* static: sim_method_name() */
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
    char *file_store;      /* copies of the --initial-state strings they point into */
    double *x0;            /* the state at the start (initial_state() or the file) */
    void *data;            /* what the model's setup() made, or NULL */
} sim_state;

static volatile sig_atomic_t stop_requested;

/* Where the run reports what it does; a private copy unless a supervisor
 * shares one (pyctrl_sim_set_progress), so the loop never tests for NULL. */
static pyctrl_sim_progress own_progress;
static pyctrl_sim_progress *progress = &own_progress;

void pyctrl_sim_request_stop(void)
{
    stop_requested = 1;
}

void sim_clear_stop_request(void)
{
    stop_requested = 0;
}

void pyctrl_sim_set_progress(pyctrl_sim_progress *p)
{
    progress = p != NULL ? p : &own_progress;
}

/* The shared page is the supervisor's view of the parent's run: a fork
 * child of the controller must not report into it, nor inherit a stop
 * request meant for the parent (a run of its own would stop at once). */
void sim_progress_after_fork(void)
{
    progress = &own_progress;
    stop_requested = 0;
}

/* A settings error is bad input (exit 2), not a failing controller: the
 * Python side raises SettingsError (or a class rejects a keyword), the
 * native controllers say "settings". */
static int is_settings_error(const sim_controller_ops *ops, const char *message)
{
    if (strcmp(ops->kind, "python") == 0) {
        return strstr(message, "SettingsError: ") != NULL ||
               strstr(message, "got an unexpected keyword argument") != NULL;
    }
    return strstr(message, "settings") != NULL;
}

/* After the exchange: a command the model cannot take.  Non-finite
 * commands stop the run (-1, message set); commands outside their range
 * are saturated by the model and reported once per command. */
static int check_commands(const pyctrl_model *m, const char *controller, double t, const double *cy,
                          const pyctrl_model_range *ranges, const int *has_range, int *warned)
{
    int i;
    for (i = 0; i < m->n_commands; i++) {
        const pyctrl_model_var *v;
        if (isfinite(cy[i]) && (!has_range[i] || warned[i] || sim_range_contains(&ranges[i], cy[i]))) {
            continue; /* the usual case, at every sample: no table search */
        }
        v = pyctrl_model_var_at(m, PYCTRL_INPUT, m->commands[i]);
        if (!isfinite(cy[i])) {
            sim_set_error("pyctrl-sim: controller %s at t=%.17g s set command %s = %g, which model %s cannot "
                          "take (allowed: a number in its range)",
                          controller, t, v->name, cy[i], m->name);
            return -1;
        }
        if (has_range[i] && !warned[i] && !sim_range_contains(&ranges[i], cy[i])) {
            char text[80];
            sim_range_text(&ranges[i], text, sizeof text);
            fprintf(stderr,
                    "pyctrl-sim: warning: controller %s at t=%.17g s set command %s = %g, outside its range %s; "
                    "model %s saturates it (further warnings for %s suppressed)\n",
                    controller, t, v->name, cy[i], text, m->name, v->name);
            warned[i] = 1;
        }
    }
    return 0;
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

int pyctrl_sim_result_counter(const pyctrl_sim_result *r, const char *name, long *value)
{
    if (r == NULL || name == NULL || value == NULL) {
        return -1;
    }
    if (strcmp(name, "steps") == 0) {
        *value = r->steps;
    } else if (strcmp(name, "rhs_evals") == 0) {
        *value = r->rhs_evals;
    } else if (strcmp(name, "exchanges") == 0) {
        *value = r->exchanges;
    } else if (strcmp(name, "rejected_steps") == 0) {
        *value = r->rejected;
    } else if (strcmp(name, "events") == 0) {
        *value = r->events;
    } else {
        return -1;
    }
    return 0;
}

const char *pyctrl_sim_result_integrator(const pyctrl_sim_result *r)
{
    return r != NULL && r->integrator != NULL ? r->integrator : "";
}

/* The method pyctrl_sim_set_integrator() chose for the runs that follow. */
static sim_method run_method = SIM_METHOD_AUTO;

int pyctrl_sim_set_integrator(const char *name)
{
    if (sim_method_parse(name, &run_method) != 0) {
        sim_set_error("pyctrl-sim: unknown integrator '%s' (auto, cvode or blocks)", name != NULL ? name : "(null)");
        return -1;
    }
    return 0;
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

/* ---- the run ---- */

static void fill_row(const sim_state *s, int cols, double t, const double *x, double *row)
{
    int c;
    for (c = 0; c < cols; c++) {
        const column *col = &s->columns[c];
        switch (col->source) {
        case SRC_TIME: row[c] = t; break;
        case SRC_STATE: row[c] = x[col->index]; break;
        case SRC_OUTPUT: row[c] = s->out[col->index]; break;
        case SRC_INPUT: row[c] = s->u[col->index]; break;
        }
    }
}

static void keep_row(const int *keep, int cols, const double *full, double *row)
{
    int c;
    for (c = 0; c < cols; c++) {
        row[c] = full[keep[c]];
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
        /* An output that repeats a state, an input or the time (the
         * neighbourhood's interface measures all three) is shown once. */
        if (pyctrl_model_var_find(m, PYCTRL_STATE, v->name) != NULL ||
            pyctrl_model_var_find(m, PYCTRL_INPUT, v->name) != NULL || strcmp(v->name, "time") == 0) {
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

static void add_counters(const sim_integrator *it, pyctrl_sim_result *r)
{
    sim_integrator_stats st;
    sim_integrator_get_stats(it, &st);
    r->steps = st.steps;
    r->rhs_evals = st.rhs_evals;
    r->rejected = st.rejected;
    r->events = st.events;
    r->integrator = sim_method_name(st.method);
}

int pyctrl_sim_run(const char *model, const char *controller, const char *settings, double start_time,
                   double stop_time, double period, double rtol, const char *params, const char *output,
                   pyctrl_sim_result **result)
{
    return pyctrl_sim_run_state(model, controller, settings, start_time, stop_time, period, rtol, params, output,
                                NULL, NULL, result);
}

int pyctrl_sim_run_state(const char *model, const char *controller, const char *settings, double start_time,
                         double stop_time, double period, double rtol, const char *params, const char *output,
                         const char *initial_state, const char *final_state, pyctrl_sim_result **result)
{
    return pyctrl_sim_run_columns(model, controller, settings, start_time, stop_time, period, rtol, params, output,
                                  initial_state, final_state, NULL, result);
}

/* keep[i] = the full row's index of result column i, for the names in
 * columns ("time" first, always); returns the count, or -1 with the error
 * set for a name the row does not have or one given twice. */
static int select_columns(const pyctrl_model *m, const char *columns, const char **names, int n_all, int *keep,
                          const char **kept_names)
{
    const char *s = columns;
    int n = 1, c;
    keep[0] = 0;
    kept_names[0] = names[0];
    while (*s != '\0') {
        const char *comma = strchr(s, ',');
        size_t len = comma != NULL ? (size_t)(comma - s) : strlen(s);
        while (len > 0 && *s == ' ') {
            s++;
            len--;
        }
        while (len > 0 && s[len - 1] == ' ') {
            len--;
        }
        if (len > 0) {
            int found = -1, dup = 0, i;
            for (c = 0; c < n_all; c++) {
                if (strlen(names[c]) == len && strncmp(names[c], s, len) == 0) {
                    found = c;
                    break;
                }
            }
            if (found < 0) {
                sim_set_error("pyctrl-sim: column \"%.*s\" asked for is not in the result of model %s (see "
                              "--describe: states, outputs and inputs)",
                              (int)len, s, m->name);
                return -1;
            }
            for (i = 0; i < n; i++) {
                dup |= keep[i] == found;
            }
            if (!dup) { /* "time" and repeats are kept once */
                keep[n] = found;
                kept_names[n] = names[found];
                n++;
            }
        }
        if (comma == NULL) {
            break;
        }
        s = comma + 1;
    }
    return n;
}

int pyctrl_sim_run_columns(const char *model, const char *controller, const char *settings, double start_time,
                           double stop_time, double period, double rtol, const char *params, const char *output,
                           const char *initial_state, const char *final_state, const char *columns,
                           pyctrl_sim_result **result)
{
    const pyctrl_model *m = NULL;
    const sim_controller_ops *ops = NULL;
    sim_state s;
    pyctrl_sim_result *r = NULL;
    sim_writer *writer = NULL;
    sim_integrator *integ = NULL;
    void *ctrl = NULL;
    const double *xd;
    double *row, *full = NULL;
    int *keep = NULL, n_all = 0;
    const char **all_names = NULL;
    double n_samples_d, t_prev, t_last_sample, t_file = 0.0;
    long k, n_samples;
    int rc = PYCTRL_SIM_EINVAL;
    int started = 0, have_controller;
    int i, ncols_max, jumped;
    char err[1024];
    pyctrl_model_range *command_ranges = NULL;
    int *command_has_range = NULL, *command_warned = NULL;
    int python_controller = 0;
    /* A fork child of the controller that returns into this loop is not the run (forks.c). */
    const pid_t run_pid = getpid();
    double t_close;
    char final_path[SIM_PATH_CAP];

    memset(&s, 0, sizeof s);
    sim_fork_guard_arm();
    progress->phase = PYCTRL_SIM_PHASE_SETUP;
    progress->rows = 0;
    progress->time = start_time;
    progress->last_row_time = start_time;
    sim_clear_error();
    if (result != NULL) {
        *result = NULL;
    }
    if (initial_state != NULL && initial_state[0] == '\0') {
        initial_state = NULL;
    }
    if (final_state != NULL && final_state[0] == '\0') {
        final_state = NULL;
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
    if ((initial_state != NULL && sim_state_file_supported(m, "--initial-state") != 0) ||
        (final_state != NULL && sim_state_file_supported(m, "--final-state") != 0)) {
        goto cleanup;
    }
    /* Written after the controller ran, which may have changed directory (paths.c). */
    if (final_state != NULL) {
        if (sim_absolute_path(final_state, final_path, sizeof final_path) != 0) {
            sim_set_error("pyctrl-sim: --final-state %s: %s", final_state,
                          errno == ENAMETOOLONG ? "the path is too long" : strerror(errno));
            goto cleanup;
        }
        final_state = final_path;
    }

    /* -- the state to start from: defaults, then the file, then --param -- */
    s.m = m;
    s.p = calloc((size_t)m->n_params + 1, sizeof(double));
    s.u = calloc((size_t)m->n_inputs + 1, sizeof(double));
    s.x0 = calloc((size_t)m->n_states + 1, sizeof(double));
    s.strings = calloc((size_t)m->n_string_params + 1, sizeof *s.strings);
    s.string_store = malloc(params != NULL ? strlen(params) + 1 : 1);
    if (s.p == NULL || s.u == NULL || s.x0 == NULL || s.strings == NULL || s.string_store == NULL) {
        sim_set_error("pyctrl-sim: out of memory setting up model %s", m->name);
        goto cleanup;
    }
    pyctrl_model_defaults(m, s.p, s.u);
    for (i = 0; i < m->n_string_params; i++) {
        s.strings[i] = "";
    }
    if (initial_state != NULL) {
        if (sim_state_file_read(initial_state, m, &t_file, s.x0, s.u, s.p, s.strings, &s.file_store) != 0) {
            goto cleanup;
        }
        /* The file's time is the start; an explicit --start-time must agree
         * (within rounding of a time printed by another program). */
        if (isnan(start_time)) {
            start_time = t_file;
        } else if (fabs(start_time - t_file) > 1e-9 * fmax(1.0, fabs(t_file))) {
            sim_set_error("pyctrl-sim: --start-time %.17g differs from time = %.17g in --initial-state %s",
                          start_time, t_file, initial_state);
            goto cleanup;
        } else {
            start_time = t_file;
        }
    }
    if (apply_params(m, s.p, s.strings, s.string_store, params) != 0) {
        goto cleanup;
    }
    if (sim_check_parameters(m, s.p) != 0) {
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
    if (run_method == SIM_METHOD_BLOCKS && m->n_blocks <= 0) {
        sim_set_error("pyctrl-sim: --integrator blocks: model %s declares no independent blocks of states (use "
                      "auto or cvode)",
                      m->name);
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
    have_controller = strcmp(controller, SIM_NO_CONTROLLER) != 0;
    if (have_controller) {
        ops = sim_controller_select(controller);
        if (ops == NULL) {
            goto cleanup;
        }
    }

    /* -- allocate everything the loop needs -- */
    s.out = calloc((size_t)m->n_outputs + 1, sizeof(double));
    s.cu = calloc((size_t)m->n_measurements + 1, sizeof(double));
    s.cy = calloc((size_t)m->n_commands + 1, sizeof(double));
    s.columns = calloc((size_t)ncols_max, sizeof *s.columns);
    s.descriptions = calloc((size_t)ncols_max, sizeof *s.descriptions);
    s.param_names = calloc((size_t)m->n_params + 1, sizeof *s.param_names);
    s.param_descriptions = calloc((size_t)m->n_params + 1, sizeof *s.param_descriptions);
    r = calloc(1, sizeof *r);
    command_ranges = calloc((size_t)m->n_commands + 1, sizeof *command_ranges);
    command_has_range = calloc((size_t)m->n_commands + 1, sizeof *command_has_range);
    command_warned = calloc((size_t)m->n_commands + 1, sizeof *command_warned);
    if (s.out == NULL || s.cu == NULL || s.cy == NULL || s.columns == NULL || s.descriptions == NULL ||
        s.param_names == NULL || s.param_descriptions == NULL || r == NULL || command_ranges == NULL ||
        command_has_range == NULL || command_warned == NULL) {
        sim_set_error("pyctrl-sim: out of memory setting up model %s", m->name);
        goto cleanup;
    }
    r->names = calloc((size_t)ncols_max, sizeof *r->names);
    if (r->names == NULL) {
        sim_set_error("pyctrl-sim: out of memory setting up model %s", m->name);
        goto cleanup;
    }
    all_names = calloc((size_t)ncols_max, sizeof *all_names);
    keep = calloc((size_t)ncols_max, sizeof *keep);
    full = calloc((size_t)ncols_max, sizeof *full);
    if (all_names == NULL || keep == NULL || full == NULL) {
        sim_set_error("pyctrl-sim: out of memory setting up model %s", m->name);
        goto cleanup;
    }
    n_all = build_columns(m, s.columns, all_names, s.descriptions);
    if (columns != NULL && columns[0] != '\0') {
        r->cols = select_columns(m, columns, all_names, n_all, keep, r->names);
        if (r->cols < 0) {
            r->cols = 0;
            goto cleanup;
        }
    } else {
        for (i = 0; i < n_all; i++) {
            keep[i] = i;
            r->names[i] = all_names[i];
        }
        r->cols = n_all;
    }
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
    for (i = 0; i < m->n_commands; i++) {
        command_has_range[i] =
            sim_range_of(m, pyctrl_model_var_at(m, PYCTRL_INPUT, m->commands[i]), &command_ranges[i]);
    }

    if (m->setup != NULL) {
        err[0] = '\0';
        if (m->setup(s.p, s.strings, &s.data, err, (int)sizeof err) != 0) {
            sim_set_error("pyctrl-sim: model %s: %s", m->name, err[0] ? err : "setup failed");
            goto cleanup;
        }
    }

    /* The output's temporary file is created before the controller and the
     * solver exist, so that a bad path fails fast without starting Python;
     * the output itself is replaced only once the run has started. */
    if (output != NULL && output[0] != '\0') {
        writer = sim_writer_open(output, n_all, all_names, s.descriptions, m->n_params, s.param_names,
                                 s.param_descriptions, s.p, start_time);
        if (writer == NULL) {
            goto cleanup;
        }
    }

    /* -- solver -- */
    rc = PYCTRL_SIM_EFAIL;
    if (initial_state == NULL) {
        if (m->initial_state(s.data, s.p, start_time, s.x0) != 0) {
            sim_set_error("pyctrl-sim: model %s: initial state could not be computed from the parameters", m->name);
            goto cleanup;
        }
        if (m->update != NULL && m->update(s.data, s.p, start_time, s.x0, s.u) < 0) {
            sim_set_error("pyctrl-sim: model %s: discrete update failed at t=%.17g", m->name, start_time);
            goto cleanup;
        }
    }
    integ = sim_integrator_new(m, s.data, s.p, s.u, start_time, s.x0, rtol, SIM_INTEGRATOR_ATOL, run_method, err,
                               sizeof err);
    if (integ == NULL) {
        sim_set_error("pyctrl-sim: %s", err);
        goto cleanup;
    }
    xd = sim_integrator_state(integ);

    /* -- controller (initialisation, like the ExternalObject constructor) -- */
    if (have_controller) {
        progress->phase = PYCTRL_SIM_PHASE_CREATE;
        ctrl = ops->create(controller, settings, m->n_measurements, m->n_commands);
        sim_leave_if_forked(run_pid, controller, "while being created", start_time);
        if (ctrl == NULL) {
            if (is_settings_error(ops, sim_get_error())) {
                rc = PYCTRL_SIM_EINVAL;
            }
            goto cleanup;
        }
        python_controller = strcmp(ops->kind, "python") == 0;
        /* pyctrl-sim owns the signals: let its handler reach a Python
         * controller that sleeps or loops (see signals.c). */
        if (python_controller && sim_signals_own_python()) {
            pyctrl_interrupt_prepare();
        }
    }
    started = 1;
    progress->phase = PYCTRL_SIM_PHASE_INTEGRATE;

    /* -- samples -- */
    t_prev = start_time;
    t_last_sample = start_time;
    for (k = 0; k < n_samples; k++) {
        double t_k = start_time + (double)k * period;
        if (t_k > stop_time) {
            t_k = stop_time; /* only within the rounding slack above */
        }
        progress->time = t_k;
        if (t_k > t_prev && sim_integrator_advance(integ, t_k) != 0) {
            sim_set_error("pyctrl-sim: %s", sim_integrator_error(integ));
            goto cleanup;
        }
        jumped = 0;
        if (have_controller) {
            if (m->outputs(s.data, s.p, t_k, xd, s.u, s.out) != 0) {
                sim_set_error("pyctrl-sim: model %s: outputs could not be evaluated at t=%.17g", m->name, t_k);
                goto cleanup;
            }
            for (i = 0; i < m->n_measurements; i++) {
                s.cu[i] = s.out[m->measurements[i]];
            }
            progress->phase = PYCTRL_SIM_PHASE_EXCHANGE;
            sim_in_python_exchange = python_controller;
            i = ops->exchange(ctrl, t_k, s.cu, m->n_measurements, s.cy, m->n_commands);
            sim_leave_if_forked(run_pid, controller, "in its exchange", t_k);
            sim_in_python_exchange = 0;
            progress->phase = PYCTRL_SIM_PHASE_INTEGRATE;
            if (i != 0) {
                /* A native controller's message lives in the buffer that
                 * sim_set_error writes: copy it out first. */
                char why[12288];
                snprintf(why, sizeof why, "%s", ops->last_error());
                if (stop_requested) {
                    /* The signal interrupted the controller (KeyboardInterrupt):
                     * that is the stop, not a controller failure. */
                    sim_set_error("pyctrl-sim: stopped on request at t=%.17g, in the controller's exchange "
                                  "(results are complete up to the sample before)",
                                  t_k);
                    rc = PYCTRL_SIM_ESTOPPED;
                    goto cleanup;
                }
                sim_set_error("pyctrl-sim: controller %s failed at t=%.17g: %s", controller, t_k, why);
                goto cleanup;
            }
            r->exchanges++;
            if (check_commands(m, controller, t_k, s.cy, command_ranges, command_has_range, command_warned) != 0) {
                goto cleanup;
            }
            for (i = 0; i < m->n_commands; i++) {
                /* != also catches a NaN command: that restarts too. */
                if (!(s.u[m->commands[i]] == s.cy[i])) {
                    jumped = 1;
                }
                s.u[m->commands[i]] = s.cy[i];
            }
        }
        /* Post-event values: outputs that depend on the inputs changed. */
        if (m->outputs(s.data, s.p, t_k, xd, s.u, s.out) != 0) {
            sim_set_error("pyctrl-sim: model %s: outputs could not be evaluated at t=%.17g", m->name, t_k);
            goto cleanup;
        }
        row = r->data + (size_t)r->rows * (size_t)r->cols;
        fill_row(&s, n_all, t_k, xd, full);
        keep_row(keep, r->cols, full, row);
        r->rows++;
        if (writer != NULL && sim_writer_row(writer, full) != 0) {
            goto cleanup;
        }
        progress->rows = r->rows;
        progress->last_row_time = t_k;
        /* An input jumped: the right-hand side is discontinuous at t_k, so
         * the BDF history is invalid and CVODE must restart (what a
         * Modelica tool does after an event).  If every input kept its
         * value, the ODE is smooth through t_k and restarting would only
         * cost steps (order 1, tiny h), so the history is kept. */
        if ((jumped || k == 0) && sim_integrator_reinit(integ) != 0) {
            sim_set_error("pyctrl-sim: %s", sim_integrator_error(integ));
            goto cleanup;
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
        if (sim_integrator_advance(integ, stop_time) != 0) {
            sim_set_error("pyctrl-sim: %s", sim_integrator_error(integ));
            goto cleanup;
        }
        m->outputs(s.data, s.p, stop_time, xd, s.u, s.out);
        row = r->data + (size_t)r->rows * (size_t)r->cols;
        fill_row(&s, n_all, stop_time, xd, full);
        keep_row(keep, r->cols, full, row);
        r->rows++;
        if (writer != NULL && sim_writer_row(writer, full) != 0) {
            goto cleanup;
        }
        progress->rows = r->rows;
        progress->last_row_time = stop_time;
    }
    /* The state to continue from: the integrator's time is stop_time here
     * (or the last sample, when they coincide within rounding). */
    if (final_state != NULL &&
        sim_state_file_write(final_state, m, sim_integrator_time(integ), xd, s.u, s.p, s.strings, s.out) != 0) {
        goto cleanup;
    }
    rc = PYCTRL_SIM_OK;

cleanup:
    progress->phase = PYCTRL_SIM_PHASE_FINISH;
    if (ctrl != NULL) {
        /* An interrupt that reached Python after the exchange returned
         * would otherwise surface in the controller's close(). */
        if (python_controller && sim_python_interrupted) {
            pyctrl_interrupt_discard();
        }
        t_close = progress->time;
        ops->destroy(ctrl);
        sim_leave_if_forked(run_pid, controller, "while being closed", t_close);
    }
    sim_python_interrupted = 0;
    if (integ != NULL && r != NULL) {
        add_counters(integ, r);
    }
    if (writer != NULL) {
        /* A run that started replaces the output with what it computed,
         * also after a failure or a stop, so that no earlier result is
         * left looking current; one that did not start leaves it alone. */
        if (started) {
            if (sim_writer_close(writer) != 0 && (rc == PYCTRL_SIM_OK || rc == PYCTRL_SIM_ESTOPPED)) {
                rc = PYCTRL_SIM_EFAIL;
            }
        } else {
            sim_writer_abort(writer);
        }
    }
    free(full);
    free(keep);
    free((void *)all_names);
    free(command_ranges);
    free(command_has_range);
    free(command_warned);
    sim_integrator_free(integ);
    free(s.p);
    free(s.u);
    free(s.x0);
    free(s.out);
    free(s.cu);
    free(s.cy);
    free(s.columns);
    free(s.descriptions);
    free(s.param_names);
    free(s.param_descriptions);
    free((void *)s.strings);
    free(s.string_store);
    free(s.file_store);
    if (m != NULL && m->teardown != NULL) {
        m->teardown(s.data);
    }
    stop_requested = 0;
    progress->phase = PYCTRL_SIM_PHASE_DONE;
    if (result != NULL && started) {
        *result = r;
    } else {
        pyctrl_sim_result_free(r);
    }
    return rc;
}

/* Called before a run: a parameter outside its range (ranges.h) is named here, not by CVODE later. */
int sim_check_parameters(const pyctrl_model *m, const double *p)
{
    int i;
    for (i = 0; i < m->n_vars; i++) {
        const pyctrl_model_var *v = &m->vars[i];
        pyctrl_model_range r;
        if (v->causality != PYCTRL_PARAMETER || !sim_range_of(m, v, &r)) {
            continue;
        }
        if (!sim_range_contains(&r, p[v->index])) {
            char text[80];
            sim_range_text(&r, text, sizeof text);
            sim_set_error("pyctrl-sim: --param %s=%.17g is outside its range %s%s%s (model %s: %s)", v->name,
                          p[v->index], text, v->unit[0] ? " " : "", v->unit, m->name, v->description);
            return -1;
        }
    }
    return 0;
}
