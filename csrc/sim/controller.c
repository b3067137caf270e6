/*
 * controller.c - picks the controller implementation for a target string.
 * "native:<name>" runs C code in this library; every other target goes
 * through libpyctrl exactly as the Modelica ExternalObject does, so a
 * pyctrl-sim run exercises the same pyctrl_new/exchange/free path.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "sim_internal.h"

#include "pyctrl.h"

#include <stdio.h>
#include <string.h>

static void *python_create(const char *target, const char *settings, int nu, int ny)
{
    pyctrl_controller *c = pyctrl_new(target, settings, nu, ny);
    if (c == NULL) {
        sim_set_error("pyctrl_new(\"%s\") failed: %s", target, pyctrl_last_error());
    }
    return c;
}

static int python_exchange(void *h, double t, const double *u, int nu, double *y, int ny)
{
    return pyctrl_exchange(h, t, u, nu, y, ny);
}

static void python_destroy(void *h)
{
    pyctrl_free(h);
}

static const sim_controller_ops python_ops = {
    "python",
    python_create,
    python_exchange,
    pyctrl_last_error,
    python_destroy,
};

/* native_dhw.c: the neighbourhood reference (hysteresis on each tank top). */
extern const sim_controller_ops sim_native_dhw_reference_ops;
/* spawn_controller.c: "spawn:<target>", a new Python process per call (benchmark method 3). */
extern const sim_controller_ops sim_spawn_controller_ops;

/* Native controllers by name; a table so that adding one is one line. */
static const struct {
    const char *name;
    const sim_controller_ops *ops;
} natives[] = {
    {"native:hysteresis", &sim_native_hysteresis_ops},
    {"native:dhw_reference", &sim_native_dhw_reference_ops},
};

const sim_controller_ops *sim_controller_select(const char *target)
{
    size_t i;
    if (strncmp(target, "spawn:", 6) == 0) {
        return &sim_spawn_controller_ops;
    }
    if (strncmp(target, "native:", 7) != 0) {
        return &python_ops;
    }
    for (i = 0; i < sizeof natives / sizeof natives[0]; i++) {
        if (strcmp(natives[i].name, target) == 0) {
            return natives[i].ops;
        }
    }
    {
        char known[256] = "";
        size_t used = 0;
        for (i = 0; i < sizeof natives / sizeof natives[0] && used < sizeof known; i++) {
            int w = snprintf(known + used, sizeof known - used, "%s%s", i ? ", " : "", natives[i].name);
            used += w > 0 ? (size_t)w : 0;
        }
        sim_set_error("pyctrl-sim: unknown native controller \"%s\" (known: %s)", target, known);
    }
    return NULL;
}
