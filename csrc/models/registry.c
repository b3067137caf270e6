/*
 * registry.c - maps model names to the plant models compiled into
 * pyctrl-sim, plus the variable-table helpers every model shares.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "pyctrl_model.h"

#include <stddef.h>
#include <string.h>

/* Each model folder defines exactly one of these (csrc/models/<name>/model.c). */
extern const pyctrl_model pyctrl_model_room;
extern const pyctrl_model pyctrl_model_neighborhood;
extern const pyctrl_model pyctrl_model_building;
extern const pyctrl_model pyctrl_model_hydronic;

/* A static table rather than self-registration: no constructors run at
 * load time, and the order of --list-models is fixed. */
static const pyctrl_model *const registry[] = {
    &pyctrl_model_room,
    &pyctrl_model_neighborhood,
    &pyctrl_model_building,
    &pyctrl_model_hydronic,
};

int pyctrl_model_count(void)
{
    return (int)(sizeof registry / sizeof registry[0]);
}

const pyctrl_model *pyctrl_model_at(int i)
{
    if (i < 0 || i >= pyctrl_model_count()) {
        return NULL;
    }
    return registry[i];
}

const pyctrl_model *pyctrl_model_find(const char *name)
{
    int i;
    if (name == NULL) {
        return NULL;
    }
    for (i = 0; i < pyctrl_model_count(); i++) {
        if (strcmp(registry[i]->name, name) == 0) {
            return registry[i];
        }
    }
    return NULL;
}

void pyctrl_model_defaults(const pyctrl_model *m, double *p, double *u)
{
    int i;
    for (i = 0; i < m->n_vars; i++) {
        const pyctrl_model_var *v = &m->vars[i];
        if (v->causality == PYCTRL_PARAMETER && p != NULL) {
            p[v->index] = v->start;
        } else if (v->causality == PYCTRL_INPUT && u != NULL) {
            u[v->index] = v->start;
        }
    }
}

const pyctrl_model_var *pyctrl_model_var_find(const pyctrl_model *m, pyctrl_causality c, const char *name)
{
    int i;
    for (i = 0; i < m->n_vars; i++) {
        if (m->vars[i].causality == c && strcmp(m->vars[i].name, name) == 0) {
            return &m->vars[i];
        }
    }
    return NULL;
}

const pyctrl_model_var *pyctrl_model_var_at(const pyctrl_model *m, pyctrl_causality c, int index)
{
    int i;
    for (i = 0; i < m->n_vars; i++) {
        if (m->vars[i].causality == c && m->vars[i].index == index) {
            return &m->vars[i];
        }
    }
    return NULL;
}

int pyctrl_model_set_parameter(const pyctrl_model *m, double *p, const char *name, double value)
{
    const pyctrl_model_var *v = pyctrl_model_var_find(m, PYCTRL_PARAMETER, name);
    if (v == NULL) {
        return -1;
    }
    p[v->index] = value;
    return 0;
}

int pyctrl_model_string_param_index(const pyctrl_model *m, const char *name)
{
    int i;
    for (i = 0; i < m->n_string_params; i++)
        if (strcmp(m->string_params[i], name) == 0)
            return i;
    return -1;
}
