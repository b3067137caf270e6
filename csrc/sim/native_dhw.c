/*
 * native_dhw.c - "native:dhw_reference", the neighbourhood's reference
 * control in C: a hysteresis on each DHW tank's top temperature, on below
 * `low` (53 degC), off above `high` (55 degC), per dwelling.  It reads the
 * neighbourhood interface (python/pyctrl/neighborhood/interface.py):
 *
 *   u = [time, T_out, T_top[1..n], T_bottom[1..n], ... 8 blocks of n]
 *   y = [dhw_cmd[1..n]]
 *
 * and gives the same commands as the Python reference controller, so the
 * two runs coincide; it is also the baseline for the plant's speed.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "sim_internal.h"

#include <stdlib.h>
#include <string.h>

#define WHO "native:dhw_reference"
/* Layout of the interface: time and T_out, then 8 per-dwelling blocks. */
#define N_GLOBAL 2
#define N_PER_DWELLING 8

typedef struct dhw_reference {
    double low;
    double high;
    int n;
    unsigned char on[]; /* one state per dwelling */
} dhw_reference;

static void *dhw_create(const char *target, const char *settings, int nu, int ny)
{
    sim_json_member members[8];
    double low = 53.0, high = 55.0;
    int initial = 0;
    int count, i;
    dhw_reference *h;

    (void)target;
    if (ny < 1 || nu != N_GLOBAL + N_PER_DWELLING * ny) {
        sim_set_error(WHO ": expects the neighbourhood interface (nu = %d + %d * ny), got nu=%d ny=%d", N_GLOBAL,
                      N_PER_DWELLING, nu, ny);
        return NULL;
    }
    count = sim_json_parse_flat(WHO, settings, members, (int)(sizeof members / sizeof members[0]));
    if (count < 0) {
        return NULL;
    }
    for (i = 0; i < count; i++) {
        const sim_json_member *m = &members[i];
        if (strcmp(m->key, "low") == 0 || strcmp(m->key, "high") == 0) {
            if (m->is_bool) {
                sim_set_error(WHO ": settings key \"%s\": expected a number, got a boolean", m->key);
                return NULL;
            }
            *(m->key[0] == 'l' ? &low : &high) = m->value;
        } else if (strcmp(m->key, "initial") == 0) {
            if (!m->is_bool) {
                sim_set_error(WHO ": settings key \"initial\": expected true or false, got %g", m->value);
                return NULL;
            }
            initial = m->value != 0.0;
        } else {
            sim_set_error(WHO ": unknown settings key \"%s\" (known: low, high, initial)", m->key);
            return NULL;
        }
    }
    if (!(low < high)) {
        sim_set_error(WHO ": settings: low must be < high, got low=%.17g and high=%.17g", low, high);
        return NULL;
    }
    h = malloc(sizeof *h + (size_t)ny);
    if (h == NULL) {
        sim_set_error(WHO ": out of memory for %d dwellings", ny);
        return NULL;
    }
    h->low = low;
    h->high = high;
    h->n = ny;
    memset(h->on, initial ? 1 : 0, (size_t)ny);
    return h;
}

static int dhw_exchange(void *p, double t, const double *u, int nu, double *y, int ny)
{
    dhw_reference *h = p;
    const double *t_top = u + N_GLOBAL;
    int i;
    (void)t;
    if (ny != h->n || nu != N_GLOBAL + N_PER_DWELLING * h->n) {
        sim_set_error(WHO ": exchange with nu=%d ny=%d, created for %d dwellings", nu, ny, h->n);
        return -1;
    }
    for (i = 0; i < h->n; i++) {
        if (t_top[i] < h->low) {
            h->on[i] = 1;
        } else if (t_top[i] > h->high) {
            h->on[i] = 0;
        }
        y[i] = h->on[i] ? 1.0 : 0.0;
    }
    return 0;
}

static const char *dhw_last_error(void)
{
    return sim_get_error();
}

static void dhw_destroy(void *p)
{
    free(p);
}

const sim_controller_ops sim_native_dhw_reference_ops = {
    "native",
    dhw_create,
    dhw_exchange,
    dhw_last_error,
    dhw_destroy,
};
