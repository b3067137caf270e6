/*
 * fmu_rules.h - the mapping of a pyctrl_model's variable table to FMI 2.0
 * variables, shared by the FMU glue (fmi2_cs.c) and the generator of
 * modelDescription.xml (model_description.c) so that the two can never
 * disagree on value references or on which parameters are tunable.
 *
 *   value reference = position in m->vars for numeric variables,
 *                     n_vars + i for string parameter i.
 *   A name used twice is exposed once (see fmu_variable_exposed); other
 *   states are locals.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#ifndef PYCTRL_FMU_RULES_H
#define PYCTRL_FMU_RULES_H

#include "pyctrl_model.h"

#include <string.h>

/*
 * Tunable (settable between steps) when the equations read the parameter
 * directly: a model with setup() may have derived its data block from p,
 * and *_start parameters only feed initial_state(), so changing either
 * after initialisation would silently do nothing; those are fixed.
 */
static inline int fmu_parameter_tunable(const pyctrl_model *m, const pyctrl_model_var *v)
{
    size_t n = strlen(v->name);
    if (v->causality != PYCTRL_PARAMETER || m->setup != NULL) {
        return 0;
    }
    return !(n >= 6 && strcmp(v->name + n - 6, "_start") == 0);
}

/*
 * 1 if this table row appears in modelDescription.xml.  A name used twice
 * is one variable seen from outside (pyctrl_model.h): a state that is also
 * an output is exposed as the output; an output that echoes an input of
 * the same name is exposed as the input (FMI forbids the duplicate name,
 * and only the input can be set).  O(n_vars): callers cache the answer.
 */
static inline int fmu_variable_exposed(const pyctrl_model *m, const pyctrl_model_var *v)
{
    if (v->causality == PYCTRL_STATE) {
        return pyctrl_model_var_find(m, PYCTRL_OUTPUT, v->name) == NULL;
    }
    if (v->causality == PYCTRL_OUTPUT) {
        return pyctrl_model_var_find(m, PYCTRL_INPUT, v->name) == NULL;
    }
    return 1;
}

#endif /* PYCTRL_FMU_RULES_H */
