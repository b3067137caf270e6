/*
 * ctrl_fmi3.c - the FMI 3.0 Co-Simulation face of a Python controller FMU
 * (`pyctrl fmu export-controller --fmi 3`), over libpyctrl (ctrl_core.c).
 * The same semantics as ctrl_fmi2.c: Float64 inputs 0..nu-1 and outputs
 * nu..nu+ny-1, the String parameters pyctrl_target and pyctrl_settings,
 * exchange at the communication point or at each sample instant inside a
 * step, errors logged with their traceback and returned as fmi3Error, and
 * the FMU state with its serialisation.  No event mode, no clocks, no
 * Model Exchange or Scheduled Execution: those entry points exist (a host
 * may look them all up) and return fmi3Error with a message.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "fmi3Functions.h"

#include "ctrl_config.h"
#include "ctrl_core.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef enum { MODE_INSTANTIATED, MODE_INITIALIZATION, MODE_STEP, MODE_TERMINATED, MODE_ERROR } ctrl_mode;

typedef struct {
    unsigned magic;
    ctrl_core core;
    char *name;
    fmi3LogMessageCallback logger;
    fmi3InstanceEnvironment env;
    int logging_on;
    ctrl_mode mode;
} instance;

#define INSTANCE_MAGIC 0x70794333u

static void log_to_host(void *env, int is_error, const char *message)
{
    instance *inst = env;
    if (!inst->logger || (!is_error && !inst->logging_on))
        return;
    inst->logger(inst->env, is_error ? fmi3Error : fmi3OK, is_error ? "logStatusError" : "logAll", message);
}

/* NULL for a pointer that is not a live instance of this FMU. */
static instance *checked(fmi3Instance c)
{
    instance *inst = c;
    return inst && inst->magic == INSTANCE_MAGIC ? inst : NULL;
}

static fmi3Status fail(instance *inst, const char *fn, const char *why)
{
    char msg[512];
    if (!inst)
        return fmi3Error;
    snprintf(msg, sizeof msg, "%s: %s", fn, why);
    log_to_host(inst, 1, msg);
    return fmi3Error;
}

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance c, fmi3Boolean loggingOn, size_t n, const fmi3String categories[])
{
    instance *inst = checked(c);
    (void)n;
    (void)categories;
    if (!inst)
        return fmi3Error;
    inst->logging_on = loggingOn != fmi3False;
    return fmi3OK;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String name, fmi3String token, fmi3String resourcePath,
                                         fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed, const fmi3ValueReference required[],
                                         size_t nRequired, fmi3InstanceEnvironment env,
                                         fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    instance *inst;
    const char *why = NULL;
    (void)visible;
    (void)earlyReturnAllowed;
    (void)required;
    (void)intermediateUpdate;
    if (!token || strcmp(token, CTRL_GUID) != 0)
        why = "fmi3InstantiateCoSimulation: the instantiation token differs from this FMU's (" CTRL_GUID ")";
    else if (eventModeUsed)
        why = "fmi3InstantiateCoSimulation: this FMU has no event mode (hasEventMode is false)";
    else if (nRequired > 0)
        why = "fmi3InstantiateCoSimulation: this FMU provides no intermediate update";
    if (why) {
        if (logMessage)
            logMessage(env, fmi3Error, "logStatusError", why);
        return NULL;
    }
    inst = calloc(1, sizeof *inst);
    if (inst)
        inst->name = malloc(strlen(name ? name : "") + 1);
    if (!inst || !inst->name) {
        if (logMessage)
            logMessage(env, fmi3Error, "logStatusError", "pyctrl FMU: out of memory");
        free(inst);
        return NULL;
    }
    strcpy(inst->name, name ? name : "");
    inst->magic = INSTANCE_MAGIC;
    inst->logger = logMessage;
    inst->env = env;
    inst->logging_on = loggingOn != fmi3False;
    if (ctrl_core_init(&inst->core, resourcePath, log_to_host, inst) != 0) {
        free(inst->name);
        free(inst);
        return NULL;
    }
    inst->mode = MODE_INSTANTIATED;
    return inst;
}

void fmi3FreeInstance(fmi3Instance c)
{
    instance *inst = checked(c);
    if (!inst)
        return;
    ctrl_core_release(&inst->core);
    inst->magic = 0;
    free(inst->name);
    free(inst);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance c, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    instance *inst = checked(c);
    (void)toleranceDefined;
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    if (!inst)
        return fmi3Error;
    if (inst->mode != MODE_INSTANTIATED)
        return fail(inst, "fmi3EnterInitializationMode", "only allowed after instantiation");
    inst->core.t_start = startTime;
    inst->core.now = startTime;
    inst->mode = MODE_INITIALIZATION;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance c)
{
    instance *inst = checked(c);
    if (!inst)
        return fmi3Error;
    if (inst->mode != MODE_INITIALIZATION)
        return fail(inst, "fmi3ExitInitializationMode", "only allowed in initialization mode");
    if (ctrl_core_start(&inst->core, inst->core.t_start) != 0) {
        inst->mode = MODE_ERROR;
        return fmi3Error;
    }
    inst->mode = MODE_STEP;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance c)
{
    instance *inst = checked(c);
    if (!inst)
        return fmi3Error;
    inst->mode = MODE_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance c)
{
    instance *inst = checked(c);
    if (!inst)
        return fmi3Error;
    ctrl_core_reset(&inst->core);
    if (ctrl_core_defaults(&inst->core) != 0)
        return fmi3Error;
    inst->core.t_start = 0;
    inst->mode = MODE_INSTANTIATED;
    return fmi3OK;
}

static fmi3Status bad_vr(instance *inst, const char *fn, fmi3ValueReference vr, const char *kind)
{
    char msg[256];
    snprintf(msg, sizeof msg, "value reference %u is not a %s variable of this FMU", (unsigned)vr, kind);
    return fail(inst, fn, msg);
}

fmi3Status fmi3GetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues)
{
    instance *inst = checked(c);
    size_t i;
    if (!inst)
        return fmi3Error;
    if (nvr > 0 && (!vr || !values || nValues < nvr))
        return fail(inst, "fmi3GetFloat64", "valueReferences or values is NULL or too short");
    for (i = 0; i < nvr; i++) {
        if (vr[i] < CTRL_NU)
            values[i] = inst->core.u[vr[i]];
        else if (vr[i] < CTRL_NU + CTRL_NY)
            values[i] = inst->core.y[vr[i] - CTRL_NU];
        else if (vr[i] == CTRL_VR_TIME)
            values[i] = inst->core.now;
        else
            return bad_vr(inst, "fmi3GetFloat64", vr[i], "Float64");
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[],
                          size_t nValues)
{
    instance *inst = checked(c);
    size_t i;
    if (!inst)
        return fmi3Error;
    if (nvr > 0 && (!vr || !values || nValues < nvr))
        return fail(inst, "fmi3SetFloat64", "valueReferences or values is NULL or too short");
    for (i = 0; i < nvr; i++) {
        if (vr[i] >= CTRL_NU)
            return bad_vr(inst, "fmi3SetFloat64", vr[i], "Float64 input");
        inst->core.u[vr[i]] = values[i];
    }
    return fmi3OK;
}

fmi3Status fmi3GetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, fmi3String values[],
                         size_t nValues)
{
    instance *inst = checked(c);
    size_t i;
    if (!inst)
        return fmi3Error;
    if (nvr > 0 && (!vr || !values || nValues < nvr))
        return fail(inst, "fmi3GetString", "valueReferences or values is NULL or too short");
    for (i = 0; i < nvr; i++)
        if (!(values[i] = ctrl_core_get_string(&inst->core, vr[i])))
            return bad_vr(inst, "fmi3GetString", vr[i], "String");
    return fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance c, const fmi3ValueReference vr[], size_t nvr, const fmi3String values[],
                         size_t nValues)
{
    instance *inst = checked(c);
    size_t i;
    if (!inst)
        return fmi3Error;
    if (nvr > 0 && (!vr || !values || nValues < nvr))
        return fail(inst, "fmi3SetString", "valueReferences or values is NULL or too short");
    for (i = 0; i < nvr; i++)
        if (ctrl_core_set_string(&inst->core, vr[i], values[i]) != 0)
            return fmi3Error;
    return fmi3OK;
}

/* ---- state --------------------------------------------------------------- */

typedef struct {
    unsigned magic;
    ctrl_state *s;
    ctrl_mode mode;
} saved;

#define SAVED_MAGIC 0x70794354u

static fmi3Status no_state(instance *inst, const char *fn)
{
    return fail(inst, fn, "this controller cannot save its state (canGetAndSetFMUState is false: it is a function "
                          "target, sets pyctrl_checkpoint = False, or cannot be pickled)");
}

fmi3Status fmi3GetFMUState(fmi3Instance c, fmi3FMUState *FMUState)
{
    instance *inst = checked(c);
    saved *st;
    if (!inst)
        return fmi3Error;
    if (!CTRL_CAN_STATE)
        return no_state(inst, "fmi3GetFMUState");
    if (!FMUState)
        return fail(inst, "fmi3GetFMUState", "FMUState is NULL");
    st = *FMUState && ((saved *)*FMUState)->magic == SAVED_MAGIC ? *FMUState : calloc(1, sizeof *st);
    if (!st)
        return fail(inst, "fmi3GetFMUState", "out of memory");
    ctrl_state_free(st->s);
    st->s = NULL;
    if (ctrl_core_get_state(&inst->core, &st->s) != 0) {
        if (st != *FMUState)
            free(st);
        return fmi3Error;
    }
    st->magic = SAVED_MAGIC;
    st->mode = inst->mode;
    *FMUState = st;
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance c, fmi3FMUState FMUState)
{
    instance *inst = checked(c);
    saved *st = FMUState;
    if (!inst)
        return fmi3Error;
    if (!CTRL_CAN_STATE)
        return no_state(inst, "fmi3SetFMUState");
    if (!st || st->magic != SAVED_MAGIC || !st->s)
        return fail(inst, "fmi3SetFMUState", "FMUState is not a state from fmi3GetFMUState");
    if (ctrl_core_set_state(&inst->core, st->s) != 0)
        return fmi3Error;
    if (st->mode == MODE_STEP || st->mode == MODE_TERMINATED || st->mode == MODE_ERROR)
        inst->mode = inst->core.started ? MODE_STEP : inst->mode;
    else
        inst->mode = st->mode;
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance c, fmi3FMUState *FMUState)
{
    instance *inst = checked(c);
    saved *st;
    if (!inst)
        return fmi3Error;
    if (!FMUState || !*FMUState)
        return fmi3OK;
    st = *FMUState;
    if (st->magic != SAVED_MAGIC)
        return fail(inst, "fmi3FreeFMUState", "FMUState is not a state from fmi3GetFMUState");
    ctrl_state_free(st->s);
    st->magic = 0;
    free(st);
    *FMUState = NULL;
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance c, fmi3FMUState FMUState, size_t *size)
{
    instance *inst = checked(c);
    saved *st = FMUState;
    if (!inst)
        return fmi3Error;
    if (!CTRL_CAN_STATE)
        return no_state(inst, "fmi3SerializedFMUStateSize");
    if (!st || st->magic != SAVED_MAGIC || !size)
        return fail(inst, "fmi3SerializedFMUStateSize", "FMUState is not a state from fmi3GetFMUState");
    *size = ctrl_state_size(st->s) + 1;
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance c, fmi3FMUState FMUState, fmi3Byte data[], size_t size)
{
    instance *inst = checked(c);
    saved *st = FMUState;
    if (!inst)
        return fmi3Error;
    if (!CTRL_CAN_STATE)
        return no_state(inst, "fmi3SerializeFMUState");
    if (!st || st->magic != SAVED_MAGIC || !data)
        return fail(inst, "fmi3SerializeFMUState", "FMUState is not a state from fmi3GetFMUState");
    if (size < ctrl_state_size(st->s) + 1)
        return fail(inst, "fmi3SerializeFMUState", "the buffer is smaller than fmi3SerializedFMUStateSize said");
    data[0] = (fmi3Byte)st->mode;
    ctrl_state_write(st->s, data + 1);
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance c, const fmi3Byte data[], size_t size, fmi3FMUState *FMUState)
{
    instance *inst = checked(c);
    saved *st;
    if (!inst)
        return fmi3Error;
    if (!CTRL_CAN_STATE)
        return no_state(inst, "fmi3DeserializeFMUState");
    if (!data || size < 1 || !FMUState || data[0] > MODE_ERROR)
        return fail(inst, "fmi3DeserializeFMUState", "the data is not a serialised state of this FMU");
    if (!(st = calloc(1, sizeof *st)))
        return fail(inst, "fmi3DeserializeFMUState", "out of memory");
    if (ctrl_state_read(&inst->core, data + 1, size - 1, &st->s) != 0) {
        free(st);
        return fmi3Error;
    }
    st->magic = SAVED_MAGIC;
    st->mode = (ctrl_mode)data[0];
    *FMUState = st;
    return fmi3OK;
}

/* ---- stepping ------------------------------------------------------------ */

fmi3Status fmi3DoStep(fmi3Instance c, fmi3Float64 t, fmi3Float64 h, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                      fmi3Boolean *eventHandlingNeeded, fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn,
                      fmi3Float64 *lastSuccessfulTime)
{
    instance *inst = checked(c);
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!inst)
        return fmi3Error;
    if (eventHandlingNeeded)
        *eventHandlingNeeded = fmi3False;
    if (terminateSimulation)
        *terminateSimulation = fmi3False;
    if (earlyReturn)
        *earlyReturn = fmi3False;
    if (inst->mode != MODE_STEP)
        return fail(inst, "fmi3DoStep", inst->mode == MODE_ERROR ? "the instance failed before; free or reset it"
                                                                 : "only allowed after initialisation");
    if (ctrl_core_step(&inst->core, t, h) != 0) {
        if (lastSuccessfulTime)
            *lastSuccessfulTime = t;
        return fmi3Error;
    }
    if (lastSuccessfulTime)
        *lastSuccessfulTime = t + h;
    return fmi3OK;
}

/* ---- what this FMU does not have ----------------------------------------- */

/* Every other entry point, with its standard signature; none reads its
 * arguments. */
#if defined(__GNUC__)
#pragma GCC diagnostic ignored "-Wunused-parameter"
#endif

#define NOT_HERE(fn, why) return fail(checked(instance), fn, why)
#define NO_VARS(fn, kind) return nValueReferences == 0 ? fmi3OK : bad_vr(checked(instance), fn, valueReferences[0], kind)
#define NO_TYPE(T, get, set, kind)                                                                               \
    fmi3Status get(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,     \
                   T values[], size_t nValues)                                                                   \
    {                                                                                                            \
        if (!checked(instance))                                                                                  \
            return fmi3Error;                                                                                    \
        NO_VARS(#get, kind);                                                                                     \
    }                                                                                                            \
    fmi3Status set(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,     \
                   const T values[], size_t nValues)                                                             \
    {                                                                                                            \
        if (!checked(instance))                                                                                  \
            return fmi3Error;                                                                                    \
        NO_VARS(#set, kind);                                                                                     \
    }

NO_TYPE(fmi3Float32, fmi3GetFloat32, fmi3SetFloat32, "Float32")
NO_TYPE(fmi3Int8, fmi3GetInt8, fmi3SetInt8, "Int8")
NO_TYPE(fmi3UInt8, fmi3GetUInt8, fmi3SetUInt8, "UInt8")
NO_TYPE(fmi3Int16, fmi3GetInt16, fmi3SetInt16, "Int16")
NO_TYPE(fmi3UInt16, fmi3GetUInt16, fmi3SetUInt16, "UInt16")
NO_TYPE(fmi3Int32, fmi3GetInt32, fmi3SetInt32, "Int32")
NO_TYPE(fmi3UInt32, fmi3GetUInt32, fmi3SetUInt32, "UInt32")
NO_TYPE(fmi3Int64, fmi3GetInt64, fmi3SetInt64, "Int64")
NO_TYPE(fmi3UInt64, fmi3GetUInt64, fmi3SetUInt64, "UInt64")
NO_TYPE(fmi3Boolean, fmi3GetBoolean, fmi3SetBoolean, "Boolean")

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         size_t valueSizes[], fmi3Binary values[], size_t nValues)
{
    NO_VARS("fmi3GetBinary", "Binary");
}
fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                         const size_t valueSizes[], const fmi3Binary values[], size_t nValues)
{
    NO_VARS("fmi3SetBinary", "Binary");
}
fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        fmi3Clock values[])
{
    NO_VARS("fmi3GetClock", "Clock");
}
fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference valueReferences[], size_t nValueReferences,
                        const fmi3Clock values[])
{
    NO_VARS("fmi3SetClock", "Clock");
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError", "this FMU is for Co-Simulation only");
    return NULL;
}
fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError", "this FMU is for Co-Simulation only");
    return NULL;
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance) { NOT_HERE("fmi3EnterEventMode", "hasEventMode is false"); }
fmi3Status fmi3EnterStepMode(fmi3Instance instance) { NOT_HERE("fmi3EnterStepMode", "hasEventMode is false"); }
fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{
    NOT_HERE("fmi3EnterConfigurationMode", "this FMU has no structural parameters");
}
fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{
    NOT_HERE("fmi3ExitConfigurationMode", "this FMU has no structural parameters");
}
fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    NOT_HERE("fmi3GetNumberOfVariableDependencies", "not provided");
}
fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies)
{
    NOT_HERE("fmi3GetVariableDependencies", "not provided");
}
fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    NOT_HERE("fmi3GetDirectionalDerivative", "providesDirectionalDerivatives is false");
}
fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    NOT_HERE("fmi3GetAdjointDerivative", "providesAdjointDerivatives is false");
}
fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
{
    NOT_HERE("fmi3GetIntervalDecimal", "this FMU has no clocks");
}
fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[])
{
    NOT_HERE("fmi3GetIntervalFraction", "this FMU has no clocks");
}
fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[])
{
    NOT_HERE("fmi3GetShiftDecimal", "this FMU has no clocks");
}
fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{
    NOT_HERE("fmi3GetShiftFraction", "this FMU has no clocks");
}
fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[])
{
    NOT_HERE("fmi3SetIntervalDecimal", "this FMU has no clocks");
}
fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[],
                                   const fmi3UInt64 resolutions[])
{
    NOT_HERE("fmi3SetIntervalFraction", "this FMU has no clocks");
}
fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[])
{
    NOT_HERE("fmi3SetShiftDecimal", "this FMU has no clocks");
}
fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    NOT_HERE("fmi3SetShiftFraction", "this FMU has no clocks");
}
fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
{
    NOT_HERE("fmi3EvaluateDiscreteStates", "this FMU has no event mode");
}
fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    NOT_HERE("fmi3UpdateDiscreteStates", "this FMU has no event mode");
}
fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    NOT_HERE("fmi3EnterContinuousTimeMode", "Co-Simulation only");
}
fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    NOT_HERE("fmi3CompletedIntegratorStep", "Co-Simulation only");
}
fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time) { NOT_HERE("fmi3SetTime", "Co-Simulation only"); }
fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    NOT_HERE("fmi3SetContinuousStates", "Co-Simulation only");
}
fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[],
                                             size_t nContinuousStates)
{
    NOT_HERE("fmi3GetContinuousStateDerivatives", "Co-Simulation only");
}
fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators)
{
    NOT_HERE("fmi3GetEventIndicators", "Co-Simulation only");
}
fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates)
{
    NOT_HERE("fmi3GetContinuousStates", "Co-Simulation only");
}
fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nContinuousStates)
{
    NOT_HERE("fmi3GetNominalsOfContinuousStates", "Co-Simulation only");
}
fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    NOT_HERE("fmi3GetNumberOfEventIndicators", "Co-Simulation only");
}
fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    NOT_HERE("fmi3GetNumberOfContinuousStates", "Co-Simulation only");
}
fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                    size_t nValueReferences, const fmi3Int32 orders[], fmi3Float64 values[],
                                    size_t nValues)
{
    NOT_HERE("fmi3GetOutputDerivatives", "maxOutputDerivativeOrder is 0");
}
fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    NOT_HERE("fmi3ActivateModelPartition", "Co-Simulation only");
}
