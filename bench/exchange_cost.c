/*
 * exchange_cost.c - what one pyctrl_exchange() costs, against a plain C call.
 *
 * nu = ny = 8.  The C baseline computes y = 2u + 1 through a function
 * pointer (as generated Modelica code calls an external function); the
 * Python controllers (bench/bench_controllers.py) do the same arithmetic,
 * or none (Identity) to show the coupling alone.  Prints one JSON object.
 * Run: bench/run_exchange_cost.sh (sets PYTHONPATH).
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#define _POSIX_C_SOURCE 200809L
#include "pyctrl.h"

#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#define NU 8

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int c_affine(double t, const double *u, int nu, double *y, int ny)
{
    int i;
    (void)t;
    for (i = 0; i < nu && i < ny; i++)
        y[i] = 2.0 * u[i] + 1.0;
    return 0;
}

int (*volatile c_call)(double, const double *, int, double *, int) = c_affine;

static double best_of(int reps, long n, pyctrl_controller *c)
{
    double u[NU], y[NU], best = 1e30;
    int r, i;
    long k;
    for (i = 0; i < NU; i++)
        u[i] = i;
    for (r = 0; r < reps; r++) {
        double t0 = now(), dt;
        for (k = 0; k < n; k++) {
            int rc = c ? pyctrl_exchange(c, (double)k, u, NU, y, NU) : c_call((double)k, u, NU, y, NU);
            if (rc != 0) {
                fprintf(stderr, "%s\n", pyctrl_last_error());
                exit(1);
            }
        }
        dt = (now() - t0) / (double)n;
        if (dt < best)
            best = dt;
    }
    return best * 1e9;
}

int main(int argc, char **argv)
{
    const char *targets[] = {"bench_controllers:Identity", "bench_controllers:Affine", "bench_controllers:AffineList"};
    long n = argc > 1 ? atol(argv[1]) : 1000000;
    size_t i;
    printf("{\"calls\": %ld, \"nu\": %d, \"ny\": %d, \"ns_per_call\": {\"c_function\": %.1f", n, NU, NU,
           best_of(5, n, NULL));
    for (i = 0; i < sizeof targets / sizeof targets[0]; i++) {
        pyctrl_controller *c = pyctrl_new(targets[i], "", NU, NU);
        if (!c) {
            fprintf(stderr, "%s\n", pyctrl_last_error());
            return 1;
        }
        best_of(1, n / 10, c); /* warm-up */
        printf(", \"%s\": %.1f", targets[i], best_of(5, n, c));
        pyctrl_free(c);
    }
    printf("}}\n");
    return 0;
}
