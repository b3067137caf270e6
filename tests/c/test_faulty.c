/*
 * test_faulty.c - faulty Python controllers behind the C ABI in a C host
 * (the interpreter embedded, as in a Modelica executable).
 *
 * Fixtures: tests/fixtures/pyctrl_fixtures/faulty.py.  For each fault: the
 * call fails with a message naming the exception, the handle fails the
 * same way again (or works again when the fault is intermittent), another
 * handle keeps working, pyctrl_free works, and a new handle works after.
 * Threads: one handle holds the GIL for 0.5 s while another thread's
 * handle waits (hard hold) or interleaves (Python busy loop), then proceeds.
 * Run by ctest (faulty.cmake); also under ASan/UBSan (tools/sanitize.sh).
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#define _POSIX_C_SOURCE 200809L
#include "pyctrl.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

int pyctrl_debug_live_handles(void);

#define CHECK_LAST_ERROR() pyctrl_last_error()
#include "check.h"

static double now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* A healthy handle exchanging once: Counter returns [calls, t, sum(u)]. */
static int good_call(pyctrl_controller *good, double expected_calls)
{
    double u[2] = {1, 2}, y[3] = {0, 0, 0};
    return pyctrl_exchange(good, 0.0, u, 2, y, 3) == 0 && y[0] == expected_calls && y[2] == 3.0;
}

static void test_exchange_faults(void)
{
    static const struct {
        const char *target;
        const char *settings;
        const char *text;
    } cases[] = {
        {"pyctrl_fixtures.faulty:KeyboardInterrupts", "", "KeyboardInterrupt: faulty: KeyboardInterrupt at t="},
        {"pyctrl_fixtures.faulty:SystemExits", "{\"code\": 3}", "SystemExit: 3"},
        {"pyctrl_fixtures.faulty:CallsSysExit", "", "SystemExit: faulty: sys.exit called"},
        {"pyctrl_fixtures.faulty:Recurses", "", "RecursionError: maximum recursion depth exceeded"},
        {"pyctrl_fixtures.faulty:RaisesUnprintable", "", "_Unprintable"},
        {"pyctrl_fixtures.faulty:RaisesHugeMessage", "", "ValueError: faulty: huge xxx"},
    };
    pyctrl_controller *good = pyctrl_new("pyctrl_fixtures.core:Counter", "", 2, 3);
    double calls = 0;
    size_t i;
    CHECK(good != NULL, "Counter");
    if (!good)
        return;
    for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        double u[1] = {19.0}, y[1] = {-7.0};
        int k;
        pyctrl_controller *c = pyctrl_new(cases[i].target, cases[i].settings, 1, 1);
        CHECK(c != NULL, "%s created", cases[i].target);
        if (!c)
            continue;
        for (k = 0; k < 3; k++) {
            CHECK(pyctrl_exchange(c, 60.0 * k, u, 1, y, 1) != 0, "%s call %d fails", cases[i].target, k);
            CHECK(HAS(cases[i].text) && HAS("exchange raised") && HAS(cases[i].target), "%s call %d message",
                  cases[i].target, k);
            CHECK(y[0] == -7.0, "outputs untouched");
            CHECK(good_call(good, ++calls), "another handle still works after %s", cases[i].target);
        }
        pyctrl_free(c);
    }
    /* Intermittent faults: the same handle works again between them. */
    for (i = 0; i < 3; i++) {
        double u[1] = {19.0}, y[1];
        int k, pattern_ok = 1;
        pyctrl_controller *c = pyctrl_new(cases[i].target, "{\"every\": 2}", 1, 1);
        CHECK(c != NULL, "%s every=2", cases[i].target);
        for (k = 1; c && k <= 6; k++) {
            y[0] = -7.0;
            int rc = pyctrl_exchange(c, k, u, 1, y, 1);
            if ((k % 2 == 0) != (rc != 0) || (rc == 0 && y[0] != 1.0))
                pattern_ok = 0;
        }
        CHECK(pattern_ok, "%s: fails at even calls only, works in between", cases[i].target);
        pyctrl_free(c);
    }
    pyctrl_free(good);
}

static void test_init_and_close_faults(void)
{
    static const char *init_kinds[] = {"KeyboardInterrupt", "SystemExit", "RecursionError"};
    static const char *close_kinds[] = {"OSError", "KeyboardInterrupt", "SystemExit"};
    char settings[64], expect[64];
    double u[1] = {22.0}, y[1];
    size_t i;
    for (i = 0; i < 3; i++) {
        snprintf(settings, sizeof settings, "{\"kind\": \"%s\"}", init_kinds[i]);
        CHECK(pyctrl_new("pyctrl_fixtures.faulty:InitRaises", settings, 1, 1) == NULL && HAS(init_kinds[i]) &&
                  HAS("cannot create controller"),
              "__init__ raising %s", init_kinds[i]);
    }
    for (i = 0; i < 3; i++) {
        pyctrl_controller *c;
        snprintf(settings, sizeof settings, "{\"kind\": \"%s\"}", close_kinds[i]);
        c = pyctrl_new("pyctrl_fixtures.faulty:CloseRaises", settings, 1, 1);
        CHECK(c && pyctrl_exchange(c, 0, u, 1, y, 1) == 0 && y[0] == 0.0, "CloseRaises works");
        pyctrl_free(c);
        snprintf(expect, sizeof expect, "%s: faulty: ", close_kinds[i]);
        CHECK(HAS("close() raised") && HAS(expect), "close() raising %s is reported", close_kinds[i]);
    }
    CHECK(pyctrl_debug_live_handles() == 0, "%d handles left", pyctrl_debug_live_handles());
}

/* ---- one handle holds the GIL, another thread's handle waits ---- */

struct holder {
    pyctrl_controller *c;
    int rc;
    double held;
};

struct waiter {
    pyctrl_controller *c;
    volatile int *stop;
    int ok, calls;
    double max_latency;
};

static void *hold(void *arg)
{
    struct holder *h = arg;
    double u[1] = {19.0}, y[2] = {0, 0};
    h->rc = pyctrl_exchange(h->c, 0.0, u, 1, y, 2);
    h->held = y[1];
    return NULL;
}

static void *wait_and_go(void *arg)
{
    struct waiter *w = arg;
    double u[2] = {1, 2}, y[3];
    w->ok = 1;
    while (!*w->stop) {
        double t0 = now(), t1;
        if (pyctrl_exchange(w->c, 0.0, u, 2, y, 3) != 0 || y[0] != (double)(w->calls + 1))
            w->ok = 0;
        t1 = now();
        w->calls++;
        if (t1 - t0 > w->max_latency)
            w->max_latency = t1 - t0;
    }
    return NULL;
}

static void run_gil(int hard)
{
    char settings[96];
    struct holder h = {0};
    struct waiter w = {0};
    volatile int stop = 0;
    pthread_t th_w, th_h;
    snprintf(settings, sizeof settings, "{\"seconds\": 0.5, \"hard\": %s}", hard ? "true" : "false");
    h.c = pyctrl_new("pyctrl_fixtures.faulty:HoldsGILReport", settings, 1, 2);
    w.c = pyctrl_new("pyctrl_fixtures.core:Counter", "", 2, 3);
    CHECK(h.c && w.c, "GIL handles");
    if (!h.c || !w.c)
        goto cleanup;
    w.stop = &stop;
    pthread_create(&th_w, NULL, wait_and_go, &w);
    {
        struct timespec ts = {0, 20000000}; /* let the waiter get going first */
        nanosleep(&ts, NULL);
    }
    pthread_create(&th_h, NULL, hold, &h);
    pthread_join(th_h, NULL);
    {
        struct timespec ts = {0, 50000000}; /* and keep going after the hold */
        nanosleep(&ts, NULL);
    }
    stop = 1;
    pthread_join(th_w, NULL);
    CHECK(h.rc == 0 && h.held >= 0.2, "holder: rc %d, held %g s", h.rc, h.held);
    CHECK(w.ok && w.calls > 10, "the waiting handle proceeded correctly: %d calls, ok %d", w.calls, w.ok);
    /* Latencies mean nothing where threads do not run freely (valgrind runs
     * them one at a time): tools/valgrind.sh sets PYCTRL_TEST_NO_TIMING. */
    if (getenv("PYCTRL_TEST_NO_TIMING"))
        goto cleanup;
    if (hard)
        CHECK(w.max_latency >= 0.5 * h.held, "hard hold: the other handle waited (%.3f s of a %.3f s hold)",
              w.max_latency, h.held);
    else
        CHECK(w.max_latency < 0.5 * h.held, "Python busy loop: the other handle interleaved (max wait %.3f s of %.3f)",
              w.max_latency, h.held);
cleanup:
    pyctrl_free(h.c);
    pyctrl_free(w.c);
}

int main(void)
{
    test_exchange_faults();
    test_init_and_close_faults();
    run_gil(1);
    run_gil(0);
    CHECK(pyctrl_debug_live_handles() == 0, "%d handles left", pyctrl_debug_live_handles());
    printf("%d checks, %d failed\n", checks, failures);
    return failures ? 1 : 0;
}
