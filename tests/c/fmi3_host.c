/*
 * fmi3_host.c - a small FMI 3.0 Co-Simulation host in C, without Python:
 * the non-Python FMI 3 host of tests/test_fmu_controller.py.  It dlopens
 * the binary of an unzipped FMU.
 *
 *   fmi3_host DIR MODEL_ID TOKEN IN_VRS OUT_VRS MODE N H [U]
 *
 * As fmi2_host.c: every input is set to U (default 19) before each step;
 * MODE is "run" (prints "y <t> <outputs...>" after each of N steps),
 * "cycles" (N times instantiate, initialise, one step, free) or "state"
 * (N steps, save, N more, restore, N again, then the serialised state in
 * a new instance, N again; "state same" if all three runs agree).  Every
 * log message is printed as "LOG <status> <category> <message>".
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#define _POSIX_C_SOURCE 200809L
#include "fmi3Functions.h"

#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message)
{
    (void)env;
    printf("LOG %d %s %s\n", (int)status, category ? category : "", message ? message : "");
    fflush(stdout);
}

static struct {
    fmi3InstantiateCoSimulationTYPE *instantiate;
    fmi3FreeInstanceTYPE *free_instance;
    fmi3EnterInitializationModeTYPE *enter;
    fmi3ExitInitializationModeTYPE *exit_;
    fmi3SetFloat64TYPE *set;
    fmi3GetFloat64TYPE *get;
    fmi3DoStepTYPE *do_step;
    fmi3GetFMUStateTYPE *get_state;
    fmi3SetFMUStateTYPE *set_state;
    fmi3FreeFMUStateTYPE *free_state;
    fmi3SerializedFMUStateSizeTYPE *ser_size;
    fmi3SerializeFMUStateTYPE *serialize;
    fmi3DeserializeFMUStateTYPE *deserialize;
} f;

static char resources[4200], token[256];
static fmi3ValueReference in_vr[64], out_vr[64];
static size_t n_in, n_out;
static double u_value = 19.0;

static int bind(void *lib, const char *name, void *slot)
{
    void *sym = dlsym(lib, name);
    memcpy(slot, &sym, sizeof sym); /* ISO C: no object-to-function pointer cast */
    return sym ? 0 : -1;
}

static size_t parse_vrs(const char *text, fmi3ValueReference *out)
{
    size_t n = 0;
    char *end;
    if (strcmp(text, "-") == 0)
        return 0;
    while (*text && n < 64) {
        out[n++] = (fmi3ValueReference)strtoul(text, &end, 10);
        if (end == text)
            break;
        text = *end == ',' ? end + 1 : end;
    }
    return n;
}

static fmi3Instance start(void)
{
    fmi3Instance c = f.instantiate("host", token, resources, fmi3False, fmi3False, fmi3False, fmi3False, NULL, 0,
                                   NULL, logger, NULL);
    if (!c) {
        printf("FAILED fmi3InstantiateCoSimulation\n");
        return NULL;
    }
    if (f.enter(c, fmi3False, 0.0, 0.0, fmi3False, 0.0) > fmi3Warning || f.exit_(c) > fmi3Warning) {
        printf("FAILED initialisation\n");
        return NULL;
    }
    return c;
}

static int steps(fmi3Instance c, int k0, int n, double h, double *y, int print)
{
    double u[64], out[64], last;
    fmi3Boolean event, terminate, early;
    int k;
    size_t i;
    for (i = 0; i < n_in; i++)
        u[i] = u_value;
    for (k = k0; k < k0 + n; k++) {
        if (n_in && f.set(c, in_vr, n_in, u, n_in) > fmi3Warning) {
            printf("FAILED fmi3SetFloat64\n");
            return -1;
        }
        if (f.do_step(c, k * h, h, fmi3True, &event, &terminate, &early, &last) > fmi3Warning) {
            printf("FAILED fmi3DoStep at t=%g\n", k * h);
            return -1;
        }
        if (n_out && f.get(c, out_vr, n_out, out, n_out) > fmi3Warning) {
            printf("FAILED fmi3GetFloat64\n");
            return -1;
        }
        if (y)
            memcpy(y + (size_t)(k - k0) * n_out, out, n_out * sizeof *out);
        if (print) {
            printf("y %.17g", last);
            for (i = 0; i < n_out; i++)
                printf(" %.17g", out[i]);
            printf("\n");
        }
    }
    return 0;
}

int main(int argc, char **argv)
{
    char path[4200];
    void *lib;
    fmi3Instance c;
    int n;
    double h;
    const char *mode;
    if (argc < 9) {
        fprintf(stderr, "usage: fmi3_host DIR MODEL_ID TOKEN IN_VRS OUT_VRS MODE N H [U]\n");
        return 2;
    }
    snprintf(path, sizeof path, "%s/binaries/x86_64-linux/%s.so", argv[1], argv[2]);
    snprintf(resources, sizeof resources, "%s/resources/", argv[1]);
    snprintf(token, sizeof token, "%s", argv[3]);
    n_in = parse_vrs(argv[4], in_vr);
    n_out = parse_vrs(argv[5], out_vr);
    mode = argv[6];
    n = atoi(argv[7]);
    h = atof(argv[8]);
    if (argc > 9)
        u_value = atof(argv[9]);
    if (!(lib = dlopen(path, RTLD_NOW | RTLD_LOCAL))) {
        printf("FAILED dlopen %s\n", dlerror());
        return 1;
    }
    if (bind(lib, "fmi3InstantiateCoSimulation", &f.instantiate) || bind(lib, "fmi3FreeInstance", &f.free_instance) ||
        bind(lib, "fmi3EnterInitializationMode", &f.enter) || bind(lib, "fmi3ExitInitializationMode", &f.exit_) ||
        bind(lib, "fmi3SetFloat64", &f.set) || bind(lib, "fmi3GetFloat64", &f.get) ||
        bind(lib, "fmi3DoStep", &f.do_step) || bind(lib, "fmi3GetFMUState", &f.get_state) ||
        bind(lib, "fmi3SetFMUState", &f.set_state) || bind(lib, "fmi3FreeFMUState", &f.free_state) ||
        bind(lib, "fmi3SerializedFMUStateSize", &f.ser_size) || bind(lib, "fmi3SerializeFMUState", &f.serialize) ||
        bind(lib, "fmi3DeserializeFMUState", &f.deserialize)) {
        printf("FAILED dlsym\n");
        return 1;
    }
    if (strcmp(mode, "cycles") == 0) {
        int i;
        for (i = 0; i < n; i++) {
            if (!(c = start()) || steps(c, 0, 1, h, NULL, 0) != 0) {
                printf("cycles %d\n", i);
                return 1;
            }
            f.free_instance(c);
        }
        printf("cycles %d\n", n);
        return 0;
    }
    if (!(c = start()))
        return 1;
    if (strcmp(mode, "run") == 0) {
        int rc = steps(c, 0, n, h, NULL, 1);
        f.free_instance(c);
        return rc ? 1 : 0;
    }
    if (strcmp(mode, "state") == 0) {
        size_t cells = (size_t)n * (n_out ? n_out : 1), size;
        double *a = calloc(cells, sizeof *a), *b = calloc(cells, sizeof *b), *d = calloc(cells, sizeof *d);
        fmi3FMUState s = NULL, s2 = NULL;
        fmi3Instance c2;
        fmi3Byte *bytes;
        int same;
        if (!a || !b || !d || steps(c, 0, n, h, NULL, 0) != 0 || f.get_state(c, &s) > fmi3Warning ||
            steps(c, n, n, h, a, 0) != 0 || f.set_state(c, s) > fmi3Warning || steps(c, n, n, h, b, 0) != 0) {
            printf("FAILED save, step, restore\n");
            return 1;
        }
        if (f.ser_size(c, s, &size) > fmi3Warning || !(bytes = malloc(size)) ||
            f.serialize(c, s, bytes, size) > fmi3Warning) {
            printf("FAILED fmi3SerializeFMUState\n");
            return 1;
        }
        f.free_state(c, &s);
        f.free_instance(c);
        if (!(c2 = start()) || f.deserialize(c2, bytes, size, &s2) > fmi3Warning || f.set_state(c2, s2) > fmi3Warning ||
            steps(c2, n, n, h, d, 0) != 0) {
            printf("FAILED fmi3DeserializeFMUState\n");
            return 1;
        }
        f.free_state(c2, &s2);
        f.free_instance(c2);
        same = memcmp(a, b, cells * sizeof *a) == 0 && memcmp(a, d, cells * sizeof *a) == 0;
        printf("state %s\n", same ? "same" : "differs");
        free(bytes);
        free(a);
        free(b);
        free(d);
        return 0;
    }
    fprintf(stderr, "fmi3_host: unknown mode %s\n", mode);
    return 2;
}
