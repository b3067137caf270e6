/*
 * test_core.c - libpyctrl through its C ABI, as a Modelica tool calls it.
 *
 * Fixture controllers: tests/fixtures/pyctrl_fixtures/core.py.  Run by
 * ctest in an empty working directory (see core.cmake), with PYTHONPATH on
 * the source tree.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "pyctrl.h"

#include <dirent.h>
#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

int pyctrl_debug_interpreter_starts(void);
int pyctrl_debug_live_handles(void);

#define CHECK_LAST_ERROR() pyctrl_last_error()
#include "check.h"

static const char *F = "pyctrl_fixtures.core:";

static pyctrl_controller *make(const char *name, const char *settings, int nu, int ny)
{
    char target[256];
    snprintf(target, sizeof target, "%s%s", F, name);
    return pyctrl_new(target, settings, nu, ny);
}

static void test_state_in_memory(void)
{
    double u[2] = {1.5, 2.5}, y[3];
    pyctrl_controller *a = make("Counter", "", 2, 3);
    pyctrl_controller *b = make("Counter", "{\"start\": 100}", 2, 3);
    int i;
    CHECK(a && b, "Counter handles");
    if (!a || !b)
        goto cleanup;
    for (i = 1; i <= 5; i++) {
        CHECK(pyctrl_exchange(a, 60.0 * i, u, 2, y, 3) == 0, "exchange %d", i);
        CHECK(y[0] == (double)i, "call count %g, expected %d", y[0], i);
        CHECK(y[1] == 60.0 * i, "time %g", y[1]);
        CHECK(y[2] == 4.0, "sum(u) %g", y[2]);
    }
    CHECK(pyctrl_exchange(b, 0.0, u, 2, y, 3) == 0 && y[0] == 101.0, "second handle has its own state: %g", y[0]);
    CHECK(pyctrl_exchange(a, 0.0, u, 2, y, 3) == 0 && y[0] == 6.0, "first handle unaffected: %g", y[0]);
cleanup:
    pyctrl_free(a);
    pyctrl_free(b);
}

static void test_function_target(void)
{
    double u[3] = {1, 2, 3}, y[3];
    pyctrl_controller *c = make("echo", "{}", 3, 3);
    CHECK(c != NULL, "function target");
    CHECK(c && pyctrl_exchange(c, 0, u, 3, y, 3) == 0 && y[0] == 2 && y[2] == 6, "echo");
    pyctrl_free(c);
    c = make("echo", "{\"gain\": 2}", 3, 3);
    CHECK(c == NULL && HAS("function") && HAS("gain"), "a function takes no settings");
    c = pyctrl_new("hysteresis", "{\"low\": 20, \"high\": 21}", 1, 1);
    CHECK(c != NULL, "registered short name 'hysteresis'");
    if (c) {
        u[0] = 19.0;
        CHECK(pyctrl_exchange(c, 0, u, 1, y, 1) == 0 && y[0] == 1.0, "hysteresis on below 20: %g", y[0]);
        u[0] = 20.5;
        CHECK(pyctrl_exchange(c, 900, u, 1, y, 1) == 0 && y[0] == 1.0, "hysteresis holds: %g", y[0]);
        u[0] = 21.5;
        CHECK(pyctrl_exchange(c, 1800, u, 1, y, 1) == 0 && y[0] == 0.0, "hysteresis off above 21: %g", y[0]);
    }
    pyctrl_free(c);
}

static void test_interpreter_once(void)
{
    double u[2] = {0, 0}, y[3];
    int i, ok = 1;
    for (i = 0; i < 100; i++) {
        pyctrl_controller *c = make("Counter", "", 2, 3);
        if (!c || pyctrl_exchange(c, 0, u, 2, y, 3) != 0 || y[0] != 1.0)
            ok = 0;
        pyctrl_free(c);
    }
    CHECK(ok, "100 create/exchange/free cycles");
    CHECK(pyctrl_debug_interpreter_starts() == 1, "interpreter started %d times", pyctrl_debug_interpreter_starts());
    CHECK(pyctrl_debug_live_handles() == 0, "%d handles left live", pyctrl_debug_live_handles());
}

static void test_construction_errors(void)
{
    pyctrl_controller *c;
    c = pyctrl_new("no_such_module_xyz:Thing", "", 1, 1);
    CHECK(!c && HAS("no_such_module_xyz") && HAS("not found"), "module not found");
    c = make("NoSuchClass", "", 1, 1);
    CHECK(!c && HAS("NoSuchClass") && HAS("no attribute"), "attribute not found");
    c = make("RaisesInInit", "", 1, 1);
    CHECK(!c && HAS("boom in __init__") && HAS("core.py") && HAS("line"), "constructor raises, with traceback");
    c = make("Counter", "{\"start\": ", 2, 3);
    CHECK(!c && HAS("not valid JSON"), "settings not valid JSON");
    c = make("Counter", "[1, 2]", 2, 3);
    CHECK(!c && HAS("JSON object"), "settings not an object");
    c = make("Counter", "{\"no_such_setting\": 1}", 2, 3);
    CHECK(!c && HAS("no_such_setting"), "unknown setting names the key");
    c = make("Declared", "", 3, 1);
    CHECK(!c && HAS("declares 2 inputs") && HAS("nu=3"), "nu contradicts the declaration");
    c = make("Declared", "", 2, 2);
    CHECK(!c && HAS("declares 1 outputs") && HAS("ny=2"), "ny contradicts the declaration");
    c = make("Declared", "", 2, 1);
    CHECK(c != NULL, "matching declaration accepted");
    pyctrl_free(c);
    c = pyctrl_new("pyctrl_fixtures.core", "", 1, 1);
    CHECK(!c && HAS("registered"), "target without colon that is not registered");
}

static void test_bad_arguments(void)
{
    double u[1] = {0}, y[1] = {0};
    pyctrl_controller *c;
    CHECK(!pyctrl_new(NULL, "", 1, 1) && HAS("NULL"), "NULL target");
    CHECK(!pyctrl_new("", "", 1, 1) && HAS("empty"), "empty target");
    CHECK(!make("Counter", "", -1, 3) && HAS("nu=-1"), "negative nu");
    CHECK(!make("Counter", "", 2, 2000000000) && HAS("ny=2000000000"), "absurd ny");
    c = make("RaisesInExchange", "{\"fail_at\": 1e9}", 1, 1);
    CHECK(c != NULL, "RaisesInExchange");
    CHECK(pyctrl_exchange(c, 0, NULL, 1, y, 1) != 0 && HAS("u is NULL"), "NULL u");
    CHECK(pyctrl_exchange(c, 0, u, 1, NULL, 1) != 0 && HAS("y is NULL"), "NULL y");
    CHECK(pyctrl_exchange(c, 0, u, 2, y, 1) != 0 && HAS("nu=2"), "nu differs from construction");
    CHECK(pyctrl_exchange(NULL, 0, u, 1, y, 1) != 0 && HAS("not a live controller"), "NULL handle");
    pyctrl_free(c);
    CHECK(pyctrl_exchange(c, 5, u, 1, y, 1) != 0 && HAS("not a live controller"), "freed handle refused");
    pyctrl_free(c); /* a double free is detected and ignored */
    CHECK(HAS("already freed"), "double free reported");
    pyctrl_free(NULL);
}

static void test_exchange_errors(void)
{
    double u[1] = {0}, y[2] = {-7, -7};
    pyctrl_controller *c = make("RaisesInExchange", "{\"fail_at\": 3600}", 1, 1);
    CHECK(c != NULL, "RaisesInExchange");
    if (!c)
        return;
    CHECK(pyctrl_exchange(c, 0, u, 1, y, 1) == 0 && y[0] == 1.0, "works before");
    y[0] = -7;
    CHECK(pyctrl_exchange(c, 3600, u, 1, y, 1) != 0, "fails at 3600");
    CHECK(HAS("RaisesInExchange") && HAS("t=3600 s") && HAS("ValueError") && HAS("on purpose") && HAS("core.py") &&
              HAS("line") && HAS("_deep"),
          "message names target, time, exception and traceback");
    CHECK(y[0] == -7, "outputs untouched on failure");
    pyctrl_free(c);

    {
        struct {
            const char *kind;
            int ok;
            const char *text;
        } cases[] = {
            {"list", 1, NULL},           {"tuple", 1, NULL},       {"ints", 1, NULL},
            {"bools", 1, NULL},          {"numpy_scalars", 1, NULL}, {"array", 1, NULL},
            {"float32_array", 1, NULL},  {"strided", 1, NULL},     {"generator", 1, NULL},
            {"huge", 1, NULL},           {"huge_int", 0, "output 0"}, {"2d", 0, "shape (2, 2)"},
            {"none", 0, "None"},         {"three", 0, "returned 3 values, expected 2"},
            {"string", 0, "not a number"}, {"nan", 0, "non-finite"}, {"inf", 0, "non-finite"},
        };
        size_t i;
        for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
            char settings[64];
            snprintf(settings, sizeof settings, "{\"kind\": \"%s\"}", cases[i].kind);
            c = make("Returns", settings, 1, 2);
            y[0] = y[1] = -7;
            if (!c) {
                CHECK(0, "Returns(%s) not created", cases[i].kind);
                continue;
            }
            if (cases[i].ok) {
                CHECK(pyctrl_exchange(c, 0, u, 1, y, 2) == 0, "kind %s accepted", cases[i].kind);
                CHECK(fabs(y[0]) >= 1.0 && (y[1] == 2.0 || y[1] == 0.0 || y[1] == -1e308), "kind %s values %g %g",
                      cases[i].kind, y[0], y[1]);
            } else {
                CHECK(pyctrl_exchange(c, 120, u, 1, y, 2) != 0, "kind %s refused", cases[i].kind);
                CHECK(HAS(cases[i].text) && HAS("t=120 s"), "kind %s message has '%s'", cases[i].kind, cases[i].text);
                CHECK(y[0] == -7 && y[1] == -7, "kind %s: outputs untouched", cases[i].kind);
                /* After a failed exchange the handle is usable again. */
                CHECK(pyctrl_exchange(c, 240, u, 1, y, 2) != 0 && HAS("t=240 s"), "kind %s fails again cleanly",
                      cases[i].kind);
            }
            pyctrl_free(c);
        }
    }
    c = make("Returns", "{\"kind\": \"nan\", \"pyctrl_allow_nonfinite\": true}", 1, 2);
    CHECK(c && pyctrl_exchange(c, 0, u, 1, y, 2) == 0 && isnan(y[0]), "pyctrl_allow_nonfinite passes NaN");
    pyctrl_free(c);
    c = make("AllowsNonfinite", "", 1, 1);
    CHECK(c && pyctrl_exchange(c, 0, u, 1, y, 1) == 0 && isnan(y[0]), "allow_nonfinite class attribute");
    pyctrl_free(c);
    c = make("Returns", "{\"pyctrl_no_such\": true}", 1, 2);
    CHECK(!c && HAS("pyctrl_no_such"), "unknown reserved setting");

    c = make("RaisesInClose", "", 2, 3);
    CHECK(c != NULL, "RaisesInClose");
    pyctrl_free(c);
    CHECK(HAS("boom in close"), "close() error reported");
    CHECK(pyctrl_debug_live_handles() == 0, "%d handles left live", pyctrl_debug_live_handles());
}

/* ---- threads ---- */

struct worker {
    pyctrl_controller *c;
    int calls;
    int ok;
};

static void *run_counter(void *arg)
{
    struct worker *w = arg;
    double u[2] = {1, 2}, y[3];
    int i;
    w->ok = 1;
    for (i = 1; i <= w->calls; i++)
        if (pyctrl_exchange(w->c, i, u, 2, y, 3) != 0 || y[0] != (double)i)
            w->ok = 0;
    return NULL;
}

static void *run_shared(void *arg)
{
    struct worker *w = arg;
    double u[1] = {0}, y[1];
    int i;
    w->ok = 1;
    for (i = 0; i < w->calls; i++)
        if (pyctrl_exchange(w->c, i, u, 1, y, 1) != 0)
            w->ok = 0;
    return NULL;
}

static void test_threads(void)
{
    enum { N = 8 };
    pthread_t th[N];
    struct worker w[N];
    int i, all_ok = 1;
    for (i = 0; i < N; i++) {
        w[i].c = make("Counter", "", 2, 3);
        w[i].calls = 2000;
        pthread_create(&th[i], NULL, run_counter, &w[i]);
    }
    for (i = 0; i < N; i++) {
        pthread_join(th[i], NULL);
        all_ok &= w[i].ok;
        pyctrl_free(w[i].c);
    }
    CHECK(all_ok, "8 threads on 8 handles each saw 1..2000");

    {
        /* Two threads on one handle: calls are serialised even though the
         * controller releases the GIL inside exchange. */
        double u[1] = {0}, y[1];
        pyctrl_controller *c = make("Sleeper", "{\"seconds\": 0.0002}", 1, 1);
        w[0].c = w[1].c = c;
        w[0].calls = w[1].calls = 200;
        pthread_create(&th[0], NULL, run_shared, &w[0]);
        pthread_create(&th[1], NULL, run_shared, &w[1]);
        pthread_join(th[0], NULL);
        pthread_join(th[1], NULL);
        CHECK(w[0].ok && w[1].ok, "shared-handle calls succeeded");
        CHECK(pyctrl_exchange(c, 0, u, 1, y, 1) == 0 && y[0] == 401.0, "no lost update: %g calls seen, expected 401",
              y[0]);
        pyctrl_free(c);
    }
}

static void test_nothing_written(void)
{
    DIR *d = opendir(".");
    struct dirent *e;
    int entries = 0;
    if (!d)
        return;
    while ((e = readdir(d)) != NULL)
        if (strcmp(e->d_name, ".") != 0 && strcmp(e->d_name, "..") != 0) {
            fprintf(stderr, "unexpected file in working directory: %s\n", e->d_name);
            entries++;
        }
    closedir(d);
    CHECK(entries == 0, "%d files written in the working directory", entries);
}

int main(void)
{
    test_state_in_memory();
    test_function_target();
    test_interpreter_once();
    test_construction_errors();
    test_bad_arguments();
    test_exchange_errors();
    test_threads();
    test_nothing_written();
    printf("%d checks, %d failed\n", checks, failures);
    return failures ? 1 : 0;
}
