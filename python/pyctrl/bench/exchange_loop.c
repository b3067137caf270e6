/*
 * exchange_loop.c - the C loop of `pyctrl bench micro`: what one
 * pyctrl_exchange() costs when called from C, as Modelica-generated code
 * calls it, with the coupling benchmark's controller (3 zone temperatures
 * in, 3 commands out).  Compiled on the fly by pyctrl.bench.micro against
 * the libpyctrl in use, so no ctypes or cffi overhead enters the figure.
 *
 *   exchange_loop TARGET SETTINGS N REPEAT  ->  {"ns_per_call": [..]} on stdout
 *
 * The inputs alternate below and above the hysteresis band so the
 * controller's state changes at every call (no branch is always skipped).
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#define _POSIX_C_SOURCE 200809L
#include "pyctrl.h"

#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define N_IO 3

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

int main(int argc, char **argv)
{
    pyctrl_controller *c = NULL;
    double u[N_IO], y[N_IO];
    long n, k;
    int reps, r, i, status = 1;

    if (argc != 5) {
        fprintf(stderr, "usage: exchange_loop TARGET SETTINGS N REPEAT\n");
        return 2;
    }
    n = atol(argv[3]);
    reps = atoi(argv[4]);
    if (n < 1 || reps < 1) {
        fprintf(stderr, "exchange_loop: N and REPEAT must be >= 1\n");
        return 2;
    }
    c = pyctrl_new(argv[1], argv[2], N_IO, N_IO);
    if (c == NULL) {
        fprintf(stderr, "exchange_loop: pyctrl_new(\"%s\") failed: %s\n", argv[1], pyctrl_last_error());
        goto cleanup;
    }
    printf("{\"ns_per_call\": [");
    for (r = 0; r < reps; r++) {
        double t0 = now();
        for (k = 0; k < n; k++) {
            for (i = 0; i < N_IO; i++) {
                u[i] = (k & 1) ? 21.5 : 19.5;
            }
            if (pyctrl_exchange(c, (double)k * 60.0, u, N_IO, y, N_IO) != 0) {
                fprintf(stderr, "exchange_loop: exchange %ld failed: %s\n", k, pyctrl_last_error());
                goto cleanup;
            }
        }
        printf("%s%.1f", r ? ", " : "", (now() - t0) / (double)n * 1e9);
    }
    printf("]}\n");
    status = 0;

cleanup:
    pyctrl_free(c);
    return status;
}
