/*
 * native_hysteresis.c - "native:hysteresis", a C twin of the Python
 * pyctrl.controllers.Hysteresis: the same settings (low, high, initial) and
 * the same element-wise law, so that runs with either must coincide.  It
 * also gives pyctrl-sim a controller-overhead baseline with no Python.
 *
 *   if u[i] < low: on[i] = true; elif u[i] > high: on[i] = false
 *   y[i] = 1.0 if on[i] else 0.0
 *
 * The law and its settings are shared with native:dhw_reference
 * (native_dhw.c) through sim_hysteresis_*.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "sim_internal.h"

#include <stdlib.h>
#include <string.h>

#define WHO "native:hysteresis"

struct sim_hysteresis {
    double low;
    double high;
    int n;
    unsigned char on[]; /* one state per element */
};

sim_hysteresis *sim_hysteresis_new(const char *who, const char *settings, double low, double high, int n)
{
    sim_json_member members[8];
    int initial = 0;
    int count, i;
    sim_hysteresis *h;

    count = sim_json_parse_flat(who, settings, members, (int)(sizeof members / sizeof members[0]));
    if (count < 0) {
        return NULL;
    }
    for (i = 0; i < count; i++) {
        const sim_json_member *m = &members[i];
        if (strcmp(m->key, "low") == 0 || strcmp(m->key, "high") == 0) {
            if (m->is_bool) {
                sim_set_error("%s: settings key \"%s\": expected a number, got a boolean", who, m->key);
                return NULL;
            }
            *(m->key[0] == 'l' ? &low : &high) = m->value;
        } else if (strcmp(m->key, "initial") == 0) {
            if (!m->is_bool) {
                sim_set_error("%s: settings key \"initial\": expected true or false, got %g", who, m->value);
                return NULL;
            }
            initial = m->value != 0.0;
        } else {
            sim_set_error("%s: unknown settings key \"%s\" (known: low, high, initial)", who, m->key);
            return NULL;
        }
    }
    /* Same rule as the Python controllers: an empty or inverted band is a
     * settings mistake, not a controller. */
    if (!(low < high)) {
        sim_set_error("%s: settings: low must be < high, got low=%.17g and high=%.17g", who, low, high);
        return NULL;
    }
    h = malloc(sizeof *h + (size_t)n);
    if (h == NULL) {
        sim_set_error("%s: out of memory for %d elements", who, n);
        return NULL;
    }
    h->low = low;
    h->high = high;
    h->n = n;
    memset(h->on, initial ? 1 : 0, (size_t)n);
    return h;
}

void sim_hysteresis_step(sim_hysteresis *h, const double *u, double *y)
{
    int i;
    for (i = 0; i < h->n; i++) {
        if (u[i] < h->low) {
            h->on[i] = 1;
        } else if (u[i] > h->high) {
            h->on[i] = 0;
        }
        y[i] = h->on[i] ? 1.0 : 0.0;
    }
}

int sim_hysteresis_size(const sim_hysteresis *h)
{
    return h->n;
}

static void *hysteresis_create(const char *target, const char *settings, int nu, int ny)
{
    (void)target;
    if (nu != ny) {
        sim_set_error(WHO ": works element-wise and needs as many outputs as inputs, got nu=%d ny=%d", nu, ny);
        return NULL;
    }
    return sim_hysteresis_new(WHO, settings, 20.0, 21.0, nu);
}

static int hysteresis_exchange(void *p, double t, const double *u, int nu, double *y, int ny)
{
    sim_hysteresis *h = p;
    (void)t;
    if (nu != h->n || ny != h->n) {
        sim_set_error(WHO ": exchange with nu=%d ny=%d, created with %d", nu, ny, h->n);
        return -1;
    }
    sim_hysteresis_step(h, u, y);
    return 0;
}

static const char *hysteresis_last_error(void)
{
    return sim_get_error();
}

static void hysteresis_destroy(void *p)
{
    free(p);
}

const sim_controller_ops sim_native_hysteresis_ops = {
    "native",
    hysteresis_create,
    hysteresis_exchange,
    hysteresis_last_error,
    hysteresis_destroy,
};
