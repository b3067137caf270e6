/*
 * fmi2_cs.c - FMI 2.0 Co-Simulation glue around one pyctrl_model with
 * CVODE inside (csrc/sim/integrator.c, the solver pyctrl-sim uses), so that
 * the same model sources run in pyctrl-sim and as an FMU (benchmark method
 * 4).  The model and the GUID come from fmu_config.h, written by
 * `pyctrl fmu export` next to these sources:
 *
 *   #define PYCTRL_FMU_MODEL "room"
 *   #define PYCTRL_FMU_GUID  "{...}"
 *
 * Semantics, chosen to match pyctrl-sim sample by sample:
 *   - fmi2ExitInitializationMode runs setup(), initial_state() and the
 *     start-time update(), and creates CVODE at the start time;
 *   - fmi2DoStep restarts CVODE first if an input or a tunable parameter
 *     changed since the last step (and at the first step), exactly where
 *     pyctrl-sim restarts after an exchange, then integrates to t + h
 *     without stepping past it;
 *   - outputs are evaluated from (t, x, u) when read, so they show the
 *     inputs set since the last step (post-event values).
 *
 * Errors are returned as fmi2Error and always logged through the logger
 * callback (category logStatusError), whatever fmi2SetDebugLogging says:
 * an error without a message helps nobody.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "fmi2Functions.h"

#include "fmu_config.h"
#include "fmu_rules.h"
#include "integrator.h"
#include "pyctrl_model.h"
#include "ranges.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define DEFAULT_TOLERANCE 1e-6

typedef enum {
    MODE_INSTANTIATED,
    MODE_INITIALIZATION,
    MODE_STEP,
    MODE_TERMINATED,
    MODE_ERROR
} fmu_mode;

typedef struct fmu_instance {
    const pyctrl_model *m;
    char *name;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    int logging_on;
    fmu_mode mode;

    double *p;
    double *u;
    double *x0;            /* initial state, valid when initial_valid */
    double *out;
    char **strings;        /* owned copies, "" when not set */
    void *data;            /* what setup() made */
    int initial_valid;     /* data and x0 reflect the current p and strings */
    int out_valid;         /* out reflects the current (t, x, u) */
    int needs_reinit;      /* an input or tunable parameter changed since the last step */

    double t_start;
    double tolerance;
    double t;              /* time before the first step */
    sim_integrator *integ;
} fmu_instance;

/* ---- logging ---- */

#if defined(__GNUC__)
__attribute__((format(printf, 4, 5)))
#endif
static void log_msg(const fmu_instance *c, fmi2Status status, const char *category, const char *fmt, ...)
{
    char text[2048], escaped[4096];
    size_t i, j = 0;
    va_list ap;
    if (c == NULL || c->logger == NULL) {
        return;
    }
    if (status < fmi2Error && !c->logging_on) {
        return;
    }
    va_start(ap, fmt);
    vsnprintf(text, sizeof text, fmt, ap);
    va_end(ap);
    /* The logger's message is a printf format: a '%' in a path would make
     * a C logger read arguments that are not there. */
    for (i = 0; text[i] != '\0' && j + 2 < sizeof escaped; i++) {
        escaped[j++] = text[i];
        if (text[i] == '%') {
            escaped[j++] = '%';
        }
    }
    escaped[j] = '\0';
    c->logger(c->env, c->name, status, category, escaped);
}

#define LOG_ERROR(c, ...) log_msg((c), fmi2Error, "logStatusError", __VA_ARGS__)
#define LOG_EVENT(c, ...) log_msg((c), fmi2OK, "logEvents", __VA_ARGS__)

static char *copy_string(const char *s)
{
    size_t n = strlen(s) + 1;
    char *copy = malloc(n);
    if (copy != NULL) {
        memcpy(copy, s, n);
    }
    return copy;
}

/* fmi2Error and the instance unusable, for failures that leave it in an
 * unknown state (solver or model failures). */
static fmi2Status fail(fmu_instance *c)
{
    c->mode = MODE_ERROR;
    return fmi2Error;
}

static int check_mode(fmu_instance *c, const char *function, unsigned allowed)
{
    static const char *const names[] = {"instantiated", "initialization", "step", "terminated", "error"};
    if (c == NULL) {
        return -1;
    }
    if ((allowed & (1u << c->mode)) == 0) {
        LOG_ERROR(c, "%s: not allowed in %s mode", function, names[c->mode]);
        return -1;
    }
    return 0;
}

#define IN_INSTANTIATED (1u << MODE_INSTANTIATED)
#define IN_INITIALIZATION (1u << MODE_INITIALIZATION)
#define IN_STEP (1u << MODE_STEP)
#define IN_TERMINATED (1u << MODE_TERMINATED)
#define IN_ERROR (1u << MODE_ERROR)
#define BEFORE_STEP (IN_INSTANTIATED | IN_INITIALIZATION)
#define ANY_MODE (BEFORE_STEP | IN_STEP | IN_TERMINATED | IN_ERROR)

/* ---- model state ---- */

static void drop_data(fmu_instance *c)
{
    if (c->m->teardown != NULL && c->data != NULL) {
        c->m->teardown(c->data);
    }
    c->data = NULL;
    c->initial_valid = 0;
}

/* setup() and initial_state() for the current parameters, if not done yet. */
static int ensure_initial(fmu_instance *c, const char *function)
{
    if (c->initial_valid) {
        return 0;
    }
    drop_data(c);
    if (c->m->setup != NULL) {
        char err[1024];
        err[0] = '\0';
        if (c->m->setup(c->p, (const char *const *)c->strings, &c->data, err, (int)sizeof err) != 0) {
            c->data = NULL;
            LOG_ERROR(c, "%s: model %s: %s", function, c->m->name, err[0] ? err : "setup failed");
            return -1;
        }
    }
    if (c->m->initial_state(c->data, c->p, c->t_start, c->x0) != 0) {
        LOG_ERROR(c, "%s: model %s: initial state could not be computed from the parameters", function,
                  c->m->name);
        return -1;
    }
    c->initial_valid = 1;
    c->out_valid = 0;
    return 0;
}

static const double *current_state(fmu_instance *c)
{
    return c->integ != NULL ? sim_integrator_state(c->integ) : c->x0;
}

static double current_time(const fmu_instance *c)
{
    return c->integ != NULL ? sim_integrator_time(c->integ) : c->t;
}

static int ensure_outputs(fmu_instance *c, const char *function)
{
    if (c->out_valid) {
        return 0;
    }
    if (c->integ == NULL && ensure_initial(c, function) != 0) {
        return -1;
    }
    if (c->m->outputs(c->data, c->p, current_time(c), current_state(c), c->u, c->out) != 0) {
        LOG_ERROR(c, "%s: model %s: outputs could not be evaluated at t=%.17g", function, c->m->name,
                  current_time(c));
        return -1;
    }
    c->out_valid = 1;
    return 0;
}

static void reset_values(fmu_instance *c)
{
    int i;
    pyctrl_model_defaults(c->m, c->p, c->u);
    for (i = 0; i < c->m->n_string_params; i++) {
        free(c->strings[i]);
        c->strings[i] = NULL;
    }
    c->t_start = 0.0;
    c->t = 0.0;
    c->tolerance = DEFAULT_TOLERANCE;
}

/* ---- inquiry, logging ---- */

const char *fmi2GetTypesPlatform(void)
{
    return fmi2TypesPlatform;
}

const char *fmi2GetVersion(void)
{
    return fmi2Version;
}

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    fmu_instance *c = comp;
    size_t i;
    if (check_mode(c, "fmi2SetDebugLogging", ANY_MODE) != 0) {
        return fmi2Error;
    }
    for (i = 0; i < nCategories; i++) {
        if (categories[i] == NULL ||
            (strcmp(categories[i], "logStatusError") != 0 && strcmp(categories[i], "logEvents") != 0)) {
            LOG_ERROR(c, "fmi2SetDebugLogging: unknown log category \"%s\" (known: logStatusError, logEvents)",
                      categories[i] != NULL ? categories[i] : "(null)");
            return fmi2Error;
        }
    }
    c->logging_on = loggingOn != fmi2False;
    return fmi2OK;
}

/* ---- creation and destruction ---- */

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    fmu_instance *c;
    const pyctrl_model *m = pyctrl_model_find(PYCTRL_FMU_MODEL);
    fmu_instance bootstrap; /* to log before the instance exists */
    (void)fmuResourceLocation;
    (void)visible;

    memset(&bootstrap, 0, sizeof bootstrap);
    bootstrap.name = (char *)(instanceName != NULL ? instanceName : "?");
    bootstrap.logger = functions != NULL ? functions->logger : NULL;
    bootstrap.env = functions != NULL ? functions->componentEnvironment : NULL;
    if (m == NULL) {
        LOG_ERROR(&bootstrap, "fmi2Instantiate: model %s is not compiled into this FMU", PYCTRL_FMU_MODEL);
        return NULL;
    }
    if (instanceName == NULL || instanceName[0] == '\0') {
        LOG_ERROR(&bootstrap, "fmi2Instantiate: instanceName must not be empty");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        LOG_ERROR(&bootstrap, "fmi2Instantiate: this FMU of model %s supports only Co-Simulation", m->name);
        return NULL;
    }
    if (fmuGUID == NULL || strcmp(fmuGUID, PYCTRL_FMU_GUID) != 0) {
        LOG_ERROR(&bootstrap, "fmi2Instantiate: GUID %s does not match this binary's %s (modelDescription.xml "
                  "from another build?)", fmuGUID != NULL ? fmuGUID : "(null)", PYCTRL_FMU_GUID);
        return NULL;
    }

    c = calloc(1, sizeof *c);
    if (c == NULL) {
        LOG_ERROR(&bootstrap, "fmi2Instantiate: out of memory");
        return NULL;
    }
    c->m = m;
    c->logger = bootstrap.logger;
    c->env = bootstrap.env;
    c->logging_on = loggingOn != fmi2False;
    c->name = copy_string(instanceName);
    c->p = calloc((size_t)m->n_params + 1, sizeof(double));
    c->u = calloc((size_t)m->n_inputs + 1, sizeof(double));
    c->x0 = calloc((size_t)m->n_states + 1, sizeof(double));
    c->out = calloc((size_t)m->n_outputs + 1, sizeof(double));
    c->strings = calloc((size_t)m->n_string_params + 1, sizeof *c->strings);
    if (c->name == NULL || c->p == NULL || c->u == NULL || c->x0 == NULL || c->out == NULL || c->strings == NULL) {
        LOG_ERROR(&bootstrap, "fmi2Instantiate: out of memory");
        fmi2FreeInstance(c);
        return NULL;
    }
    reset_values(c);
    c->mode = MODE_INSTANTIATED;
    LOG_EVENT(c, "fmi2Instantiate: model %s, %d states", m->name, m->n_states);
    return c;
}

void fmi2FreeInstance(fmi2Component comp)
{
    fmu_instance *c = comp;
    int i;
    if (c == NULL) {
        return;
    }
    sim_integrator_free(c->integ);
    if (c->m != NULL) {
        drop_data(c);
        if (c->strings != NULL) {
            for (i = 0; i < c->m->n_string_params; i++) {
                free(c->strings[i]);
            }
        }
    }
    free(c->strings);
    free(c->p);
    free(c->u);
    free(c->x0);
    free(c->out);
    free(c->name);
    free(c);
}

/* ---- initialisation, termination, reset ---- */

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    fmu_instance *c = comp;
    (void)stopTimeDefined;
    (void)stopTime;
    if (check_mode(c, "fmi2SetupExperiment", IN_INSTANTIATED) != 0) {
        return fmi2Error;
    }
    if (toleranceDefined && !(tolerance > 0.0 && isfinite(tolerance))) {
        LOG_ERROR(c, "fmi2SetupExperiment: tolerance must be > 0, got %g", tolerance);
        return fmi2Error;
    }
    if (!isfinite(startTime)) {
        LOG_ERROR(c, "fmi2SetupExperiment: startTime must be finite, got %g", startTime);
        return fmi2Error;
    }
    c->tolerance = toleranceDefined ? tolerance : DEFAULT_TOLERANCE;
    c->t_start = startTime;
    c->t = startTime;
    c->initial_valid = 0; /* initial_state() may depend on t0 */
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp)
{
    fmu_instance *c = comp;
    if (check_mode(c, "fmi2EnterInitializationMode", IN_INSTANTIATED) != 0) {
        return fmi2Error;
    }
    c->mode = MODE_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp)
{
    fmu_instance *c = comp;
    char err[1024];
    if (check_mode(c, "fmi2ExitInitializationMode", IN_INITIALIZATION) != 0) {
        return fmi2Error;
    }
    if (ensure_initial(c, "fmi2ExitInitializationMode") != 0) {
        return fail(c);
    }
    if (c->m->update != NULL && c->m->update(c->data, c->p, c->t_start, c->x0, c->u) < 0) {
        LOG_ERROR(c, "fmi2ExitInitializationMode: model %s: discrete update failed at t=%.17g", c->m->name,
                  c->t_start);
        return fail(c);
    }
    c->integ = sim_integrator_new(c->m, c->data, c->p, c->u, c->t_start, c->x0, c->tolerance,
                                  SIM_INTEGRATOR_ATOL, SIM_METHOD_AUTO, err, sizeof err);
    if (c->integ == NULL) {
        LOG_ERROR(c, "fmi2ExitInitializationMode: %s", err);
        return fail(c);
    }
    /* The first step restarts, as pyctrl-sim does after its first exchange. */
    c->needs_reinit = 1;
    c->out_valid = 0;
    c->mode = MODE_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp)
{
    fmu_instance *c = comp;
    if (check_mode(c, "fmi2Terminate", IN_STEP | IN_ERROR) != 0) {
        return fmi2Error;
    }
    c->mode = MODE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp)
{
    fmu_instance *c = comp;
    if (check_mode(c, "fmi2Reset", ANY_MODE) != 0) {
        return fmi2Error;
    }
    sim_integrator_free(c->integ);
    c->integ = NULL;
    drop_data(c);
    reset_values(c);
    c->out_valid = 0;
    c->needs_reinit = 0;
    c->mode = MODE_INSTANTIATED;
    return fmi2OK;
}

/* ---- values ---- */

static const pyctrl_model_var *real_variable(fmu_instance *c, const char *function, fmi2ValueReference vr)
{
    if (vr >= (fmi2ValueReference)c->m->n_vars) {
        LOG_ERROR(c, "%s: unknown value reference %u (model %s has Real value references 0..%d)", function,
                  (unsigned)vr, c->m->name, c->m->n_vars - 1);
        return NULL;
    }
    return &c->m->vars[vr];
}

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    fmu_instance *c = comp;
    size_t i;
    if (check_mode(c, "fmi2GetReal", BEFORE_STEP | IN_STEP | IN_TERMINATED) != 0) {
        return fmi2Error;
    }
    for (i = 0; i < nvr; i++) {
        const pyctrl_model_var *v = real_variable(c, "fmi2GetReal", vr[i]);
        if (v == NULL) {
            return fmi2Error;
        }
        switch (v->causality) {
        case PYCTRL_PARAMETER: value[i] = c->p[v->index]; break;
        case PYCTRL_INPUT: value[i] = c->u[v->index]; break;
        case PYCTRL_STATE:
            if (c->integ == NULL && ensure_initial(c, "fmi2GetReal") != 0) {
                return fmi2Error;
            }
            value[i] = current_state(c)[v->index];
            break;
        case PYCTRL_OUTPUT:
            if (ensure_outputs(c, "fmi2GetReal") != 0) {
                return fmi2Error;
            }
            value[i] = c->out[v->index];
            break;
        }
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    fmu_instance *c = comp;
    size_t i;
    if (check_mode(c, "fmi2SetReal", BEFORE_STEP | IN_STEP) != 0) {
        return fmi2Error;
    }
    /* Checked first so that a refused call changes nothing. */
    for (i = 0; i < nvr; i++) {
        const pyctrl_model_var *v = real_variable(c, "fmi2SetReal", vr[i]);
        if (v == NULL) {
            return fmi2Error;
        }
        if (v->causality == PYCTRL_STATE || v->causality == PYCTRL_OUTPUT) {
            LOG_ERROR(c, "fmi2SetReal: %s (value reference %u) is %s and cannot be set", v->name, (unsigned)vr[i],
                      v->causality == PYCTRL_STATE ? "a state" : "an output");
            return fmi2Error;
        }
        if (v->causality == PYCTRL_PARAMETER && c->mode == MODE_STEP && !fmu_parameter_tunable(c->m, v)) {
            LOG_ERROR(c, "fmi2SetReal: parameter %s (value reference %u) is fixed: set it before "
                      "fmi2ExitInitializationMode", v->name, (unsigned)vr[i]);
            return fmi2Error;
        }
        if (!isfinite(value[i])) {
            LOG_ERROR(c, "fmi2SetReal: %s (value reference %u) must be finite, got %g", v->name, (unsigned)vr[i],
                      value[i]);
            return fmi2Error;
        }
        if (v->causality == PYCTRL_PARAMETER) {
            /* The ranges pyctrl-sim checks (ranges.h): a negative capacity would
             * only show later, as a CVODE failure far from its cause. */
            pyctrl_model_range r;
            if (sim_range_of(c->m, v, &r) && !sim_range_contains(&r, value[i])) {
                char text[80];
                sim_range_text(&r, text, sizeof text);
                LOG_ERROR(c, "fmi2SetReal: parameter %s (value reference %u) = %.17g is outside its range %s%s%s "
                          "(model %s: %s)", v->name, (unsigned)vr[i], value[i], text, v->unit[0] ? " " : "",
                          v->unit, c->m->name, v->description);
                return fmi2Error;
            }
        }
    }
    for (i = 0; i < nvr; i++) {
        const pyctrl_model_var *v = &c->m->vars[vr[i]];
        double *slot = v->causality == PYCTRL_PARAMETER ? &c->p[v->index] : &c->u[v->index];
        if (*slot != value[i]) {
            *slot = value[i];
            c->out_valid = 0;
            if (c->mode == MODE_STEP) {
                c->needs_reinit = 1; /* the right-hand side jumps here */
            } else if (v->causality == PYCTRL_PARAMETER) {
                c->initial_valid = 0;
            }
        }
    }
    return fmi2OK;
}

static int string_index(fmu_instance *c, const char *function, fmi2ValueReference vr)
{
    const fmi2ValueReference first = (fmi2ValueReference)c->m->n_vars;
    if (vr < first || vr >= first + (fmi2ValueReference)c->m->n_string_params) {
        if (c->m->n_string_params > 0) {
            LOG_ERROR(c, "%s: unknown value reference %u (model %s has String value references %d..%d)", function,
                      (unsigned)vr, c->m->name, c->m->n_vars, c->m->n_vars + c->m->n_string_params - 1);
        } else {
            LOG_ERROR(c, "%s: unknown value reference %u (model %s has no String variables)", function,
                      (unsigned)vr, c->m->name);
        }
        return -1;
    }
    return (int)(vr - first);
}

fmi2Status fmi2GetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    fmu_instance *c = comp;
    size_t i;
    if (check_mode(c, "fmi2GetString", BEFORE_STEP | IN_STEP | IN_TERMINATED) != 0) {
        return fmi2Error;
    }
    for (i = 0; i < nvr; i++) {
        int k = string_index(c, "fmi2GetString", vr[i]);
        if (k < 0) {
            return fmi2Error;
        }
        value[i] = c->strings[k] != NULL ? c->strings[k] : "";
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    fmu_instance *c = comp;
    size_t i;
    if (check_mode(c, "fmi2SetString", BEFORE_STEP) != 0) {
        return fmi2Error;
    }
    for (i = 0; i < nvr; i++) {
        if (string_index(c, "fmi2SetString", vr[i]) < 0) {
            return fmi2Error;
        }
    }
    for (i = 0; i < nvr; i++) {
        int k = string_index(c, "fmi2SetString", vr[i]);
        char *copy = copy_string(value[i] != NULL ? value[i] : "");
        if (copy == NULL) {
            LOG_ERROR(c, "fmi2SetString: out of memory");
            return fmi2Error;
        }
        free(c->strings[k]);
        c->strings[k] = copy;
        c->initial_valid = 0; /* setup() reads the strings */
    }
    return fmi2OK;
}

/* The model has no Integer or Boolean variables: any reference is unknown. */
static fmi2Status no_such_type(fmu_instance *c, const char *function, const char *type,
                               const fmi2ValueReference vr[], size_t nvr)
{
    if (check_mode(c, function, ANY_MODE) != 0) {
        return fmi2Error;
    }
    if (nvr == 0) {
        return fmi2OK;
    }
    LOG_ERROR(c, "%s: unknown value reference %u (model %s has no %s variables)", function, (unsigned)vr[0],
              c->m->name, type);
    return fmi2Error;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    (void)value;
    return no_such_type(c, "fmi2GetInteger", "Integer", vr, nvr);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    (void)value;
    return no_such_type(c, "fmi2GetBoolean", "Boolean", vr, nvr);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    (void)value;
    return no_such_type(c, "fmi2SetInteger", "Integer", vr, nvr);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    (void)value;
    return no_such_type(c, "fmi2SetBoolean", "Boolean", vr, nvr);
}

/* ---- stepping ---- */

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    fmu_instance *c = comp;
    double t, t_end;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (check_mode(c, "fmi2DoStep", IN_STEP) != 0) {
        return fmi2Error;
    }
    t = sim_integrator_time(c->integ);
    /* The master's clock, accumulated in its own arithmetic, may differ
     * from ours by rounding, never by more. */
    if (fabs(currentCommunicationPoint - t) > 1e-9 * fmax(1.0, fabs(t))) {
        LOG_ERROR(c, "fmi2DoStep: currentCommunicationPoint %.17g is not the FMU's time %.17g", currentCommunicationPoint,
                  t);
        return fmi2Error;
    }
    if (!(communicationStepSize >= 0.0) || !isfinite(communicationStepSize)) {
        LOG_ERROR(c, "fmi2DoStep: communicationStepSize must be >= 0, got %g", communicationStepSize);
        return fmi2Error;
    }
    if (c->needs_reinit) {
        if (sim_integrator_reinit(c->integ) != 0) {
            LOG_ERROR(c, "fmi2DoStep: %s", sim_integrator_error(c->integ));
            return fail(c);
        }
        LOG_EVENT(c, "fmi2DoStep: CVODE restarted at t=%.17g (inputs changed)", t);
        c->needs_reinit = 0;
    }
    t_end = currentCommunicationPoint + communicationStepSize;
    if (t_end > t && sim_integrator_advance(c->integ, t_end) != 0) {
        LOG_ERROR(c, "fmi2DoStep: %s", sim_integrator_error(c->integ));
        return fail(c);
    }
    c->out_valid = 0;
    return fmi2OK;
}

/* ---- not supported: fmi2Error with a message ---- */

static fmi2Status unsupported(fmi2Component comp, const char *function, const char *why)
{
    fmu_instance *c = comp;
    if (c != NULL) {
        LOG_ERROR(c, "%s is not supported by this FMU (%s)", function, why);
    }
    return fmi2Error;
}

#define NO_STATE "canGetAndSetFMUstate=\"false\""

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    (void)FMUstate;
    return unsupported(c, "fmi2GetFMUstate", NO_STATE);
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    (void)FMUstate;
    return unsupported(c, "fmi2SetFMUstate", NO_STATE);
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    (void)FMUstate;
    return unsupported(c, "fmi2FreeFMUstate", NO_STATE);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    (void)FMUstate;
    (void)size;
    return unsupported(c, "fmi2SerializedFMUstateSize", "canSerializeFMUstate=\"false\"");
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
{
    (void)FMUstate;
    (void)serializedState;
    (void)size;
    return unsupported(c, "fmi2SerializeFMUstate", "canSerializeFMUstate=\"false\"");
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    (void)serializedState;
    (void)size;
    (void)FMUstate;
    return unsupported(c, "fmi2DeSerializeFMUstate", "canSerializeFMUstate=\"false\"");
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    return unsupported(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative=\"false\"");
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives", "canInterpolateInputs=\"false\"");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder=\"0\"");
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    return unsupported(c, "fmi2CancelStep", "fmi2DoStep never returns fmi2Pending");
}

#define SYNCHRONOUS "fmi2DoStep is synchronous and never returns fmi2Pending or fmi2Discard"

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetStatus", SYNCHRONOUS);
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetRealStatus", SYNCHRONOUS);
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetIntegerStatus", SYNCHRONOUS);
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetBooleanStatus", SYNCHRONOUS);
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    (void)s;
    (void)value;
    return unsupported(c, "fmi2GetStringStatus", SYNCHRONOUS);
}
