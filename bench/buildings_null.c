/*
 * buildings_null.c - Buildings' three Python symbols with no Python at all,
 * for bench/buildings_calls.py (method omc_buildings_nopython).
 *
 * The benchmark's law (the 20/21 degC hysteresis of buildings_hysteresis.py)
 * in C, behind the same Modelica block as omc_buildings and omc_dropin: what
 * that block costs per call without any Python, so that the Python part of
 * the other two can be told from the Modelica part (Buildings' exchange
 * function reads PYTHONPATH and builds strings at every call).
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include <stdlib.h>

#define API __attribute__((visibility("default")))

typedef struct {
    size_t n;
    unsigned char *on; /* one flag per value, off before the first call */
} flags;

API void *initPythonMemory(void) { return calloc(1, sizeof(flags)); }

API void freePythonMemory(void *object)
{
    flags *f = object;
    if (f) {
        free(f->on);
        free(f);
    }
}

API void pythonExchangeValuesNoModelica(const char *moduleName, const char *functionName, const char *pythonPath,
                                        const double *dblValWri, size_t nDblWri, double *dblValRea, size_t nDblRea,
                                        const int *intValWri, size_t nIntWri, int *intValRea, size_t nIntRea,
                                        const char **strValWri, size_t nStrWri,
                                        void (*ModelicaFormatError)(const char *string, ...), void *memory,
                                        int passPythonObject)
{
    flags *f = memory;
    size_t i;
    (void)moduleName, (void)pythonPath, (void)intValWri, (void)nIntWri, (void)intValRea, (void)nIntRea;
    (void)strValWri, (void)nStrWri, (void)passPythonObject;
    if (!f || nDblRea != nDblWri) {
        ModelicaFormatError("buildings_null: %s needs as many doubles out as in", functionName);
        return;
    }
    if (f->n != nDblWri) {
        unsigned char *on = calloc(nDblWri ? nDblWri : 1, 1);
        if (!on) {
            ModelicaFormatError("buildings_null: out of memory");
            return;
        }
        free(f->on);
        f->on = on;
        f->n = nDblWri;
    }
    for (i = 0; i < nDblWri; i++) {
        double x = dblValWri[i];
        if (x < 20.0)
            f->on[i] = 1;
        else if (x > 21.0)
            f->on[i] = 0;
        dblValRea[i] = f->on[i] ? 1.0 : 0.0;
    }
}
