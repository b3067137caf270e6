/*
 * ranges.c - the values a model parameter or command may take.
 *
 * A model lists the ranges that need its own knowledge (a fraction, a
 * layer number, a command) in pyctrl_model.ranges.  Every other parameter
 * gets the default of its unit, which says what is physically possible:
 *
 *   > 0    capacities (J/K, J/(kg.K), J/(m3.K)), densities (kg/m3),
 *          conductivities (W/(m.K)), resistances (K/W), lengths (m),
 *          volumes (m3), mass flows (kg/s)
 *   >= 0   conductances (W/K, W/(m2.K)), powers (W), areas (m2),
 *          air change rates (1/h)
 *   -100 .. 200 degC  temperatures
 *
 * and any finite number otherwise.  A negative heat capacity or a zero
 * resistance would make the ODE meaningless or unstable, and CVODE would
 * then fail far from the cause; refusing them at the start names it.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "ranges.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

static const struct {
    const char *unit;
    double min, max;
    int min_open;
} by_unit[] = {
    {"J/K", 0.0, HUGE_VAL, 1},      {"J/(kg.K)", 0.0, HUGE_VAL, 1}, {"J/(m3.K)", 0.0, HUGE_VAL, 1},
    {"kg/m3", 0.0, HUGE_VAL, 1},    {"W/(m.K)", 0.0, HUGE_VAL, 1},  {"K/W", 0.0, HUGE_VAL, 1},
    {"m", 0.0, HUGE_VAL, 1},        {"m3", 0.0, HUGE_VAL, 1},       {"kg/s", 0.0, HUGE_VAL, 1},
    {"W/K", 0.0, HUGE_VAL, 0},      {"W/(m2.K)", 0.0, HUGE_VAL, 0}, {"W", 0.0, HUGE_VAL, 0},
    {"m2", 0.0, HUGE_VAL, 0},       {"1/h", 0.0, HUGE_VAL, 0},      {"degC", -100.0, 200.0, 0},
};

static int name_matches(const char *pattern, const char *name)
{
    size_t n = strlen(pattern);
    if (n > 0 && pattern[n - 1] == '*') {
        return strncmp(pattern, name, n - 1) == 0;
    }
    return strcmp(pattern, name) == 0;
}

int sim_range_of(const pyctrl_model *m, const pyctrl_model_var *v, pyctrl_model_range *out)
{
    int i;
    for (i = 0; i < m->n_ranges; i++) {
        if (name_matches(m->ranges[i].name, v->name)) {
            *out = m->ranges[i];
            out->name = v->name;
            return 1;
        }
    }
    if (v->causality != PYCTRL_PARAMETER) {
        return 0;
    }
    for (i = 0; i < (int)(sizeof by_unit / sizeof by_unit[0]); i++) {
        if (strcmp(by_unit[i].unit, v->unit) == 0) {
            out->name = v->name;
            out->min = by_unit[i].min;
            out->max = by_unit[i].max;
            out->min_open = by_unit[i].min_open;
            return 1;
        }
    }
    return 0;
}

int sim_range_contains(const pyctrl_model_range *r, double x)
{
    if (r->min_open ? !(x > r->min) : !(x >= r->min)) {
        return 0;
    }
    return x <= r->max;
}

void sim_range_text(const pyctrl_model_range *r, char *buf, size_t cap)
{
    char lo[32], hi[32];
    snprintf(lo, sizeof lo, "%g", r->min);
    snprintf(hi, sizeof hi, isinf(r->max) ? "inf" : "%g", r->max);
    snprintf(buf, cap, "%s%s, %s%s", r->min_open ? "(" : "[", lo, hi, isinf(r->max) ? ")" : "]");
}
