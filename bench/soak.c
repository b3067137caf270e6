/*
 * soak.c - long runs of libpyctrl, watching resident memory.
 *
 *   soak one    N   N exchanges on one handle
 *   soak many   N   N exchanges spread round-robin over 100 handles
 *   soak cycles N   N create/exchange/free cycles
 *
 * Each phase warms up on the first tenth, then samples the resident set
 * size (/proc/self/statm) ten times; it prints one JSON object per phase
 * with the growth after warm-up.  Exit status 1 if any call failed or the
 * growth exceeds the limit given with --limit-kib (default 1024).
 * Controller: the built-in "hysteresis" (nu = ny = 1), whose output
 * alternates as the input swings, so every call does real work.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#define _POSIX_C_SOURCE 200809L
#include "pyctrl.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#define MANY 100

static long rss_kib(void)
{
    long pages = 0, resident = 0;
    FILE *f = fopen("/proc/self/statm", "r");
    if (!f)
        return -1;
    if (fscanf(f, "%ld %ld", &pages, &resident) != 2)
        resident = -1;
    fclose(f);
    return resident < 0 ? -1 : resident * (sysconf(_SC_PAGESIZE) / 1024);
}

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

/* One unit of work of the phase; returns 0 on success. */
static int step(const char *mode, pyctrl_controller **h, long k)
{
    double u[1], y[1];
    u[0] = (k / 7) % 2 ? 19.0 : 22.0;
    if (strcmp(mode, "cycles") == 0) {
        pyctrl_controller *c = pyctrl_new("hysteresis", "{\"low\": 20, \"high\": 21}", 1, 1);
        int rc = c ? pyctrl_exchange(c, (double)k, u, 1, y, 1) : -1;
        pyctrl_free(c);
        return rc;
    }
    return pyctrl_exchange(h[strcmp(mode, "many") == 0 ? k % MANY : 0], (double)k, u, 1, y, 1);
}

int main(int argc, char **argv)
{
    pyctrl_controller *h[MANY] = {0};
    const char *mode;
    long n, k, warm, rss0, rss_max = 0, rss_end;
    long limit = 1024;
    double t0, t1;
    int i, nh, failed = 0;

    if (argc < 3 || (strcmp(argv[1], "one") && strcmp(argv[1], "many") && strcmp(argv[1], "cycles"))) {
        fprintf(stderr, "usage: soak one|many|cycles N [--limit-kib K]\n");
        return 2;
    }
    mode = argv[1];
    n = atol(argv[2]);
    if (argc >= 5 && strcmp(argv[3], "--limit-kib") == 0)
        limit = atol(argv[4]);
    nh = strcmp(mode, "many") == 0 ? MANY : strcmp(mode, "one") == 0 ? 1 : 0;
    for (i = 0; i < nh; i++)
        if (!(h[i] = pyctrl_new("hysteresis", "{\"low\": 20, \"high\": 21}", 1, 1))) {
            fprintf(stderr, "%s\n", pyctrl_last_error());
            return 1;
        }
    warm = n / 10;
    for (k = 0; k < warm; k++)
        failed |= step(mode, h, k) != 0;
    rss0 = rss_kib();
    t0 = now();
    for (k = warm; k < n && !failed; k++) {
        failed |= step(mode, h, k) != 0;
        if ((k - warm) % ((n - warm) / 10 + 1) == 0) {
            long r = rss_kib();
            if (r > rss_max)
                rss_max = r;
        }
    }
    t1 = now();
    rss_end = rss_kib();
    if (rss_end > rss_max)
        rss_max = rss_end;
    if (failed)
        fprintf(stderr, "soak %s: call %ld failed: %s\n", mode, k, pyctrl_last_error());
    for (i = 0; i < nh; i++)
        pyctrl_free(h[i]);
    printf("{\"mode\": \"%s\", \"calls\": %ld, \"handles\": %d, \"rss_after_warmup_kib\": %ld, "
           "\"rss_max_kib\": %ld, \"growth_kib\": %ld, \"us_per_call\": %.3f, \"failed\": %d}\n",
           mode, n, nh ? nh : 1, rss0, rss_max, rss_max - rss0, 1e6 * (t1 - t0) / (double)(n - warm), failed);
    return failed || rss_max - rss0 > limit ? 1 : 0;
}
