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

#define WHO "native:dhw_reference"
/* Layout of the interface: time and T_out, then 8 per-dwelling blocks. */
#define N_GLOBAL 2
#define N_PER_DWELLING 8

static void *dhw_create(const char *target, const char *settings, int nu, int ny)
{
    (void)target;
    if (ny < 1 || nu != N_GLOBAL + N_PER_DWELLING * ny) {
        sim_set_error(WHO ": expects the neighbourhood interface (nu = %d + %d * ny), got nu=%d ny=%d", N_GLOBAL,
                      N_PER_DWELLING, nu, ny);
        return NULL;
    }
    return sim_hysteresis_new(WHO, settings, 53.0, 55.0, ny);
}

static int dhw_exchange(void *p, double t, const double *u, int nu, double *y, int ny)
{
    sim_hysteresis *h = p;
    const int n = sim_hysteresis_size(h);
    (void)t;
    if (ny != n || nu != N_GLOBAL + N_PER_DWELLING * n) {
        sim_set_error(WHO ": exchange with nu=%d ny=%d, created for %d dwellings", nu, ny, n);
        return -1;
    }
    sim_hysteresis_step(h, u + N_GLOBAL, y); /* the T_top block comes first */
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
