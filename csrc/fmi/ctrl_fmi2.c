/*
 * ctrl_fmi2.c - the FMI 2.0 Co-Simulation face of a Python controller FMU
 * (`pyctrl fmu export-controller`), over libpyctrl (ctrl_core.c).
 *
 *   - value references: inputs 0..nu-1, outputs nu..nu+ny-1, then the
 *     string parameters pyctrl_target and pyctrl_settings (fixed: settable
 *     until fmi2ExitInitializationMode, which creates the controller);
 *   - fmi2DoStep(t, h) calls exchange(t, u) once, or, with a sample period,
 *     at each sample instant in [t, t + h); the outputs are held between;
 *   - errors (a Python exception with its traceback, a bad call) are
 *     always logged (category logStatusError) and returned as fmi2Error;
 *   - fmi2GetFMUstate and the serialisation save the sampling position,
 *     inputs, outputs and the controller's pickled state (pyctrl_get_state).
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "fmi2Functions.h"

#include "ctrl_config.h"
#include "ctrl_core.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef enum { MODE_INSTANTIATED, MODE_INITIALIZATION, MODE_STEP, MODE_TERMINATED, MODE_ERROR } ctrl_mode;

typedef struct {
    unsigned magic; /* refuses a pointer that is not one of ours */
    ctrl_core core;
    char *name;
    fmi2CallbackLogger logger;
    fmi2ComponentEnvironment env;
    int logging_on;
    ctrl_mode mode;
    double start_time;
} instance;

#define INSTANCE_MAGIC 0x70794332u

static void log_to_host(void *env, int is_error, const char *message)
{
    instance *inst = env;
    char *escaped;
    size_t i, j;
    if (!inst->logger || (!is_error && !inst->logging_on))
        return;
    /* The message is the logger's format: a '%' (in a traceback, say)
     * becomes "%%".  Not "%s" with the text as an argument: hosts that
     * cannot read C varargs (fmpy's ctypes logger) would see only "%s". */
    escaped = malloc(2 * strlen(message) + 1);
    if (!escaped) {
        inst->logger(inst->env, inst->name, fmi2Error, "logStatusError", "pyctrl FMU: out of memory logging");
        return;
    }
    for (i = j = 0; message[i]; i++) {
        if (message[i] == '%')
            escaped[j++] = '%';
        escaped[j++] = message[i];
    }
    escaped[j] = '\0';
    inst->logger(inst->env, inst->name, is_error ? fmi2Error : fmi2OK, is_error ? "logStatusError" : "logAll",
                 escaped);
    free(escaped);
}

/* NULL for a pointer that is not a live instance of this FMU: the host
 * gets fmi2Error without a dereference of a stray pointer. */
static instance *checked(fmi2Component c, const char *fn)
{
    instance *inst = c;
    (void)fn;
    return inst && inst->magic == INSTANCE_MAGIC ? inst : NULL;
}

static fmi2Status fail(instance *inst, const char *fn, const char *why)
{
    char msg[512];
    snprintf(msg, sizeof msg, "%s: %s", fn, why);
    log_to_host(inst, 1, msg);
    return fmi2Error;
}

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t n, const fmi2String categories[])
{
    instance *inst = checked(c, "fmi2SetDebugLogging");
    (void)n;
    (void)categories;
    if (!inst)
        return fmi2Error;
    inst->logging_on = loggingOn != fmi2False;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible, fmi2Boolean loggingOn)
{
    instance *inst;
    (void)visible;
    if (!functions || !functions->logger)
        return NULL; /* no way to say anything: refuse (FMI 2.0 requires a logger) */
    inst = calloc(1, sizeof *inst);
    if (!inst) {
        functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                          "pyctrl FMU: out of memory");
        return NULL;
    }
    inst->magic = INSTANCE_MAGIC;
    inst->logger = functions->logger;
    inst->env = functions->componentEnvironment;
    inst->logging_on = loggingOn != fmi2False;
    inst->name = malloc(strlen(name ? name : "") + 1);
    if (inst->name)
        strcpy(inst->name, name ? name : "");
    if (type != fmi2CoSimulation || !guid || strcmp(guid, CTRL_GUID) != 0 || !inst->name) {
        char msg[512];
        snprintf(msg, sizeof msg, "fmi2Instantiate: %s",
                 !inst->name                  ? "out of memory"
                 : type != fmi2CoSimulation   ? "this FMU is for Co-Simulation only"
                                              : "the GUID differs from this FMU's (" CTRL_GUID ")");
        inst->logger(inst->env, name, fmi2Error, "logStatusError", msg); /* no '%' in msg */
        free(inst->name);
        free(inst);
        return NULL;
    }
    if (ctrl_core_init(&inst->core, resources, log_to_host, inst) != 0) {
        free(inst->name);
        free(inst);
        return NULL;
    }
    inst->mode = MODE_INSTANTIATED;
    return inst;
}

void fmi2FreeInstance(fmi2Component c)
{
    instance *inst = checked(c, "fmi2FreeInstance");
    if (!inst)
        return;
    ctrl_core_release(&inst->core);
    inst->magic = 0;
    free(inst->name);
    free(inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    instance *inst = checked(c, "fmi2SetupExperiment");
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (!inst)
        return fmi2Error;
    if (inst->mode != MODE_INSTANTIATED)
        return fail(inst, "fmi2SetupExperiment", "only allowed after fmi2Instantiate");
    inst->start_time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    instance *inst = checked(c, "fmi2EnterInitializationMode");
    if (!inst)
        return fmi2Error;
    if (inst->mode != MODE_INSTANTIATED)
        return fail(inst, "fmi2EnterInitializationMode", "only allowed after fmi2Instantiate");
    inst->mode = MODE_INITIALIZATION;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    instance *inst = checked(c, "fmi2ExitInitializationMode");
    if (!inst)
        return fmi2Error;
    if (inst->mode != MODE_INITIALIZATION)
        return fail(inst, "fmi2ExitInitializationMode", "only allowed in initialization mode");
    if (ctrl_core_start(&inst->core, inst->start_time) != 0) {
        inst->mode = MODE_ERROR;
        return fmi2Error;
    }
    inst->mode = MODE_STEP;
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    instance *inst = checked(c, "fmi2Terminate");
    if (!inst)
        return fmi2Error;
    inst->mode = MODE_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    instance *inst = checked(c, "fmi2Reset");
    if (!inst)
        return fmi2Error;
    ctrl_core_reset(&inst->core);
    if (ctrl_core_defaults(&inst->core) != 0)
        return fmi2Error;
    inst->mode = MODE_INSTANTIATED;
    inst->start_time = 0;
    return fmi2OK;
}

static fmi2Status bad_vr(instance *inst, const char *fn, fmi2ValueReference vr, const char *kind)
{
    char msg[256];
    snprintf(msg, sizeof msg, "value reference %u is not a %s variable of this FMU", (unsigned)vr, kind);
    return fail(inst, fn, msg);
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    instance *inst = checked(c, "fmi2GetReal");
    size_t i;
    if (!inst)
        return fmi2Error;
    if (nvr > 0 && (!vr || !value))
        return fail(inst, "fmi2GetReal", "vr or value is NULL");
    for (i = 0; i < nvr; i++) {
        if (vr[i] < CTRL_NU)
            value[i] = inst->core.u[vr[i]];
        else if (vr[i] < CTRL_NU + CTRL_NY)
            value[i] = inst->core.y[vr[i] - CTRL_NU];
        else
            return bad_vr(inst, "fmi2GetReal", vr[i], "Real");
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    instance *inst = checked(c, "fmi2SetReal");
    size_t i;
    if (!inst)
        return fmi2Error;
    if (nvr > 0 && (!vr || !value))
        return fail(inst, "fmi2SetReal", "vr or value is NULL");
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= CTRL_NU)
            return bad_vr(inst, "fmi2SetReal", vr[i], "Real input");
        inst->core.u[vr[i]] = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    instance *inst = checked(c, "fmi2GetString");
    size_t i;
    if (!inst)
        return fmi2Error;
    if (nvr > 0 && (!vr || !value))
        return fail(inst, "fmi2GetString", "vr or value is NULL");
    for (i = 0; i < nvr; i++) {
        if (!(value[i] = ctrl_core_get_string(&inst->core, vr[i])))
            return bad_vr(inst, "fmi2GetString", vr[i], "String");
    }
    return fmi2OK;
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    instance *inst = checked(c, "fmi2SetString");
    size_t i;
    if (!inst)
        return fmi2Error;
    if (nvr > 0 && (!vr || !value))
        return fail(inst, "fmi2SetString", "vr or value is NULL");
    for (i = 0; i < nvr; i++)
        if (ctrl_core_set_string(&inst->core, vr[i], value[i]) != 0)
            return fmi2Error;
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    instance *inst = checked(c, "fmi2GetInteger");
    (void)value;
    if (!inst)
        return fmi2Error;
    return nvr == 0 ? fmi2OK : bad_vr(inst, "fmi2GetInteger", vr ? vr[0] : 0, "Integer");
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    instance *inst = checked(c, "fmi2SetInteger");
    (void)value;
    if (!inst)
        return fmi2Error;
    return nvr == 0 ? fmi2OK : bad_vr(inst, "fmi2SetInteger", vr ? vr[0] : 0, "Integer");
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    instance *inst = checked(c, "fmi2GetBoolean");
    (void)value;
    if (!inst)
        return fmi2Error;
    return nvr == 0 ? fmi2OK : bad_vr(inst, "fmi2GetBoolean", vr ? vr[0] : 0, "Boolean");
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    instance *inst = checked(c, "fmi2SetBoolean");
    (void)value;
    if (!inst)
        return fmi2Error;
    return nvr == 0 ? fmi2OK : bad_vr(inst, "fmi2SetBoolean", vr ? vr[0] : 0, "Boolean");
}

/* ---- state --------------------------------------------------------------- */

typedef struct {
    unsigned magic;
    ctrl_state *s;
    ctrl_mode mode;
} saved;

#define SAVED_MAGIC 0x70794353u

static fmi2Status no_state(instance *inst, const char *fn)
{
    return fail(inst, fn, "this controller cannot save its state (canGetAndSetFMUstate is false: it is a function "
                          "target, sets pyctrl_checkpoint = False, or cannot be pickled)");
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    instance *inst = checked(c, "fmi2GetFMUstate");
    saved *st;
    if (!inst)
        return fmi2Error;
    if (!CTRL_CAN_STATE)
        return no_state(inst, "fmi2GetFMUstate");
    if (!FMUstate)
        return fail(inst, "fmi2GetFMUstate", "FMUstate is NULL");
    st = *FMUstate && ((saved *)*FMUstate)->magic == SAVED_MAGIC ? *FMUstate : calloc(1, sizeof *st);
    if (!st)
        return fail(inst, "fmi2GetFMUstate", "out of memory");
    ctrl_state_free(st->s); /* an older state handed back to be overwritten */
    st->s = NULL;
    if (ctrl_core_get_state(&inst->core, &st->s) != 0) {
        if (st != *FMUstate)
            free(st);
        return fmi2Error;
    }
    st->magic = SAVED_MAGIC;
    st->mode = inst->mode;
    *FMUstate = st;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    instance *inst = checked(c, "fmi2SetFMUstate");
    saved *st = FMUstate;
    if (!inst)
        return fmi2Error;
    if (!CTRL_CAN_STATE)
        return no_state(inst, "fmi2SetFMUstate");
    if (!st || st->magic != SAVED_MAGIC || !st->s)
        return fail(inst, "fmi2SetFMUstate", "FMUstate is not a state from fmi2GetFMUstate");
    if (ctrl_core_set_state(&inst->core, st->s) != 0)
        return fmi2Error;
    if (st->mode == MODE_STEP || st->mode == MODE_TERMINATED || st->mode == MODE_ERROR)
        inst->mode = inst->core.started ? MODE_STEP : inst->mode;
    else
        inst->mode = st->mode;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    instance *inst = checked(c, "fmi2FreeFMUstate");
    saved *st;
    if (!inst)
        return fmi2Error;
    if (!FMUstate || !*FMUstate)
        return fmi2OK;
    st = *FMUstate;
    if (st->magic != SAVED_MAGIC)
        return fail(inst, "fmi2FreeFMUstate", "FMUstate is not a state from fmi2GetFMUstate");
    ctrl_state_free(st->s);
    st->magic = 0;
    free(st);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    instance *inst = checked(c, "fmi2SerializedFMUstateSize");
    saved *st = FMUstate;
    if (!inst)
        return fmi2Error;
    if (!CTRL_CAN_STATE)
        return no_state(inst, "fmi2SerializedFMUstateSize");
    if (!st || st->magic != SAVED_MAGIC || !size)
        return fail(inst, "fmi2SerializedFMUstateSize", "FMUstate is not a state from fmi2GetFMUstate");
    *size = ctrl_state_size(st->s) + 1;
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte data[], size_t size)
{
    instance *inst = checked(c, "fmi2SerializeFMUstate");
    saved *st = FMUstate;
    if (!inst)
        return fmi2Error;
    if (!CTRL_CAN_STATE)
        return no_state(inst, "fmi2SerializeFMUstate");
    if (!st || st->magic != SAVED_MAGIC || !data)
        return fail(inst, "fmi2SerializeFMUstate", "FMUstate is not a state from fmi2GetFMUstate");
    if (size < ctrl_state_size(st->s) + 1)
        return fail(inst, "fmi2SerializeFMUstate", "the buffer is smaller than fmi2SerializedFMUstateSize said");
    data[0] = (fmi2Byte)st->mode; /* one byte of FMI 2 mode, then the core's state */
    ctrl_state_write(st->s, (unsigned char *)data + 1);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte data[], size_t size, fmi2FMUstate *FMUstate)
{
    instance *inst = checked(c, "fmi2DeSerializeFMUstate");
    saved *st;
    if (!inst)
        return fmi2Error;
    if (!CTRL_CAN_STATE)
        return no_state(inst, "fmi2DeSerializeFMUstate");
    if (!data || size < 1 || !FMUstate || (unsigned char)data[0] > MODE_ERROR)
        return fail(inst, "fmi2DeSerializeFMUstate", "the data is not a serialised state of this FMU");
    if (!(st = calloc(1, sizeof *st)))
        return fail(inst, "fmi2DeSerializeFMUstate", "out of memory");
    if (ctrl_state_read(&inst->core, (const unsigned char *)data + 1, size - 1, &st->s) != 0) {
        free(st);
        return fmi2Error;
    }
    st->magic = SAVED_MAGIC;
    st->mode = (ctrl_mode)(unsigned char)data[0];
    *FMUstate = st;
    return fmi2OK;
}

/* ---- stepping ------------------------------------------------------------ */

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    instance *inst = checked(c, "fmi2DoStep");
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!inst)
        return fmi2Error;
    if (inst->mode != MODE_STEP)
        return fail(inst, "fmi2DoStep", inst->mode == MODE_ERROR ? "the instance failed before; free or reset it"
                                                                 : "only allowed after initialisation");
    return ctrl_core_step(&inst->core, currentCommunicationPoint, communicationStepSize) == 0 ? fmi2OK
                                                                                              : fmi2Error;
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    instance *inst = checked(c, "fmi2CancelStep");
    return inst ? fail(inst, "fmi2CancelStep", "doStep never runs asynchronously here") : fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    instance *inst = checked(c, "fmi2GetStatus");
    (void)s;
    (void)value;
    return inst ? fail(inst, "fmi2GetStatus", "doStep never returns fmi2Pending here") : fmi2Error;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    instance *inst = checked(c, "fmi2GetRealStatus");
    (void)s;
    (void)value;
    return inst ? fail(inst, "fmi2GetRealStatus", "doStep is never cut short here") : fmi2Error;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    instance *inst = checked(c, "fmi2GetIntegerStatus");
    (void)s;
    (void)value;
    return inst ? fail(inst, "fmi2GetIntegerStatus", "no such status") : fmi2Error;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    instance *inst = checked(c, "fmi2GetBooleanStatus");
    (void)s;
    (void)value;
    return inst ? fail(inst, "fmi2GetBooleanStatus", "no such status") : fmi2Error;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    instance *inst = checked(c, "fmi2GetStringStatus");
    (void)s;
    (void)value;
    return inst ? fail(inst, "fmi2GetStringStatus", "no such status") : fmi2Error;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    instance *inst = checked(c, "fmi2SetRealInputDerivatives");
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return inst ? fail(inst, "fmi2SetRealInputDerivatives", "canInterpolateInputs is false") : fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    instance *inst = checked(c, "fmi2GetRealOutputDerivatives");
    (void)vr;
    (void)nvr;
    (void)order;
    (void)value;
    return inst ? fail(inst, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder is 0") : fmi2Error;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown,
                                        const fmi2Real dvKnown[], fmi2Real dvUnknown[])
{
    instance *inst = checked(c, "fmi2GetDirectionalDerivative");
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    return inst ? fail(inst, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative is false") : fmi2Error;
}
