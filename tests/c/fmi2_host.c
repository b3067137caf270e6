/*
 * fmi2_host.c - a small FMI 2.0 Co-Simulation host in C, without Python:
 * the non-Python host of tests/test_fmu_controller.py and the C-host half
 * of bench/fmu_controller_vs_pythonfmu.py.  It dlopens the binary of an
 * unzipped FMU, so it loads any FMI 2.0 CS FMU (pyctrl's or PythonFMU's).
 *
 *   fmi2_host DIR MODEL_ID GUID IN_VRS OUT_VRS MODE N H [U]
 *
 * IN_VRS/OUT_VRS: comma-separated value references ("-" for none); every
 * input is set to U (default 19) before each step.  MODE:
 *   run     N steps of H s; prints "y <t> <outputs...>" after each
 *   cycles  N times instantiate, initialise, one step, free; "cycles <done>"
 *   bench   N steps; "ns_per_step <x>" (wall clock, after 100 warm-up steps)
 *   state   N steps, save, N more (recorded), restore, N again, then the
 *           serialised state in a new instance, N again; "state same" if
 *           all three runs agree
 * Every logger call is printed as "LOG <status> <category> <message>".
 * Exit status: 0, or 1 when an FMI call failed (its name is printed).
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#define _POSIX_C_SOURCE 200809L
#include "fmi2Functions.h"

#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    va_list ap;
    (void)env;
    (void)name;
    printf("LOG %d %s ", (int)status, category ? category : "");
    va_start(ap, message);
    vprintf(message, ap);
    va_end(ap);
    printf("\n");
    fflush(stdout);
}

static struct {
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *free_instance;
    fmi2SetupExperimentTYPE *setup;
    fmi2EnterInitializationModeTYPE *enter;
    fmi2ExitInitializationModeTYPE *exit_;
    fmi2SetRealTYPE *set_real;
    fmi2GetRealTYPE *get_real;
    fmi2DoStepTYPE *do_step;
    fmi2GetFMUstateTYPE *get_state;
    fmi2SetFMUstateTYPE *set_state;
    fmi2FreeFMUstateTYPE *free_state;
    fmi2SerializedFMUstateSizeTYPE *ser_size;
    fmi2SerializeFMUstateTYPE *serialize;
    fmi2DeSerializeFMUstateTYPE *deserialize;
} f;

static const fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
static char resources[4200], guid[256], model[256];
static fmi2ValueReference in_vr[64], out_vr[64];
static size_t n_in, n_out;
static double u_value = 19.0;

static int bind(void *lib, const char *name, void *slot)
{
    void *sym = dlsym(lib, name);
    memcpy(slot, &sym, sizeof sym); /* ISO C: no object-to-function pointer cast */
    return sym ? 0 : -1;
}

static size_t parse_vrs(const char *text, fmi2ValueReference *out)
{
    size_t n = 0;
    char *end;
    if (strcmp(text, "-") == 0)
        return 0;
    while (*text && n < 64) {
        out[n++] = (fmi2ValueReference)strtoul(text, &end, 10);
        text = *end == ',' ? end + 1 : end;
        if (end == text && *end != ',')
            break;
    }
    return n;
}

#define CHECK(call, what)                                                                                        \
    do {                                                                                                         \
        if ((call) > fmi2Warning) {                                                                              \
            printf("FAILED %s\n", what);                                                                         \
            return NULL;                                                                                         \
        }                                                                                                        \
    } while (0)

static fmi2Component start(void)
{
    fmi2Component c = f.instantiate("host", fmi2CoSimulation, guid, resources, &callbacks, fmi2False, fmi2False);
    if (!c) {
        printf("FAILED fmi2Instantiate\n");
        return NULL;
    }
    CHECK(f.setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment");
    CHECK(f.enter(c), "fmi2EnterInitializationMode");
    CHECK(f.exit_(c), "fmi2ExitInitializationMode");
    return c;
}

/* Steps k0..k0+n-1 of h; the outputs after each into y (n * n_out), if given. */
static int steps(fmi2Component c, int k0, int n, double h, double *y, int print)
{
    double u[64], out[64];
    int k;
    size_t i;
    for (i = 0; i < n_in; i++)
        u[i] = u_value;
    for (k = k0; k < k0 + n; k++) {
        if (n_in && f.set_real(c, in_vr, n_in, u) > fmi2Warning) {
            printf("FAILED fmi2SetReal\n");
            return -1;
        }
        if (f.do_step(c, k * h, h, fmi2True) > fmi2Warning) {
            printf("FAILED fmi2DoStep at t=%g\n", k * h);
            return -1;
        }
        if (n_out && f.get_real(c, out_vr, n_out, out) > fmi2Warning) {
            printf("FAILED fmi2GetReal\n");
            return -1;
        }
        if (y)
            memcpy(y + (size_t)(k - k0) * n_out, out, n_out * sizeof *out);
        if (print) {
            printf("y %.17g", (k + 1) * h);
            for (i = 0; i < n_out; i++)
                printf(" %.17g", out[i]);
            printf("\n");
        }
    }
    return 0;
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

int main(int argc, char **argv)
{
    char path[4200];
    void *lib;
    fmi2Component c;
    int n;
    double h;
    const char *mode;
    if (argc < 9) {
        fprintf(stderr, "usage: fmi2_host DIR MODEL_ID GUID IN_VRS OUT_VRS MODE N H [U]\n");
        return 2;
    }
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", argv[1], argv[2]);
    snprintf(resources, sizeof resources, "file://%s/resources", argv[1]);
    snprintf(model, sizeof model, "%s", argv[2]);
    snprintf(guid, sizeof guid, "%s", argv[3]);
    n_in = parse_vrs(argv[4], in_vr);
    n_out = parse_vrs(argv[5], out_vr);
    mode = argv[6];
    n = atoi(argv[7]);
    h = atof(argv[8]);
    if (argc > 9)
        u_value = atof(argv[9]);
    lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        printf("FAILED dlopen %s\n", dlerror());
        return 1;
    }
    if (bind(lib, "fmi2Instantiate", &f.instantiate) || bind(lib, "fmi2FreeInstance", &f.free_instance) ||
        bind(lib, "fmi2SetupExperiment", &f.setup) || bind(lib, "fmi2EnterInitializationMode", &f.enter) ||
        bind(lib, "fmi2ExitInitializationMode", &f.exit_) || bind(lib, "fmi2SetReal", &f.set_real) ||
        bind(lib, "fmi2GetReal", &f.get_real) || bind(lib, "fmi2DoStep", &f.do_step) ||
        bind(lib, "fmi2GetFMUstate", &f.get_state) || bind(lib, "fmi2SetFMUstate", &f.set_state) ||
        bind(lib, "fmi2FreeFMUstate", &f.free_state) || bind(lib, "fmi2SerializedFMUstateSize", &f.ser_size) ||
        bind(lib, "fmi2SerializeFMUstate", &f.serialize) || bind(lib, "fmi2DeSerializeFMUstate", &f.deserialize)) {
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
    if (strcmp(mode, "bench") == 0) {
        double t0;
        if (steps(c, 0, 100, h, NULL, 0) != 0)
            return 1;
        t0 = now();
        if (steps(c, 100, n, h, NULL, 0) != 0)
            return 1;
        printf("ns_per_step %.1f\n", (now() - t0) * 1e9 / n);
        f.free_instance(c);
        return 0;
    }
    if (strcmp(mode, "state") == 0) {
        double *a = calloc((size_t)n * (n_out ? n_out : 1), sizeof *a), *b = calloc((size_t)n * (n_out ? n_out : 1), sizeof *b);
        double *d = calloc((size_t)n * (n_out ? n_out : 1), sizeof *d);
        fmi2FMUstate s = NULL, s2 = NULL;
        fmi2Component c2;
        size_t size;
        fmi2Byte *bytes;
        if (steps(c, 0, n, h, NULL, 0) != 0)
            return 1;
        if (f.get_state(c, &s) > fmi2Warning) {
            printf("FAILED fmi2GetFMUstate\n");
            return 1;
        }
        if (steps(c, n, n, h, a, 0) != 0)
            return 1;
        if (f.set_state(c, s) > fmi2Warning) {
            printf("FAILED fmi2SetFMUstate\n");
            return 1;
        }
        if (steps(c, n, n, h, b, 0) != 0)
            return 1;
        if (f.ser_size(c, s, &size) > fmi2Warning || !(bytes = malloc(size)) ||
            f.serialize(c, s, bytes, size) > fmi2Warning) {
            printf("FAILED fmi2SerializeFMUstate\n");
            return 1;
        }
        f.free_state(c, &s);
        f.free_instance(c);
        if (!(c2 = start()))
            return 1;
        if (f.deserialize(c2, bytes, size, &s2) > fmi2Warning || f.set_state(c2, s2) > fmi2Warning) {
            printf("FAILED fmi2DeSerializeFMUstate\n");
            return 1;
        }
        if (steps(c2, n, n, h, d, 0) != 0)
            return 1;
        f.free_state(c2, &s2);
        f.free_instance(c2);
        printf("state %s\n", memcmp(a, b, (size_t)n * n_out * sizeof *a) == 0 &&
                                     memcmp(a, d, (size_t)n * n_out * sizeof *a) == 0
                                 ? "same"
                                 : "differs");
        printf("last %.17g %.17g\n", n_out ? a[(size_t)(n - 1) * n_out] : 0.0,
               n_out ? d[(size_t)(n - 1) * n_out] : 0.0);
        free(bytes);
        free(a);
        free(b);
        free(d);
        return 0;
    }
    fprintf(stderr, "fmi2_host: unknown mode %s\n", mode);
    return 2;
}
