/*
 * test_modelica_wrapper.c - checks the C wrappers that PyCtrl's Modelica
 * external functions call (modelica/PyCtrl/Resources/Include/pyctrl_modelica.h):
 * a failure reaches ModelicaFormatError with pyctrl_last_error()'s text
 * intact, and a good controller round-trips through PyCtrl_new,
 * PyCtrl_exchange and PyCtrl_free.
 *
 * ModelicaFormatError is this file's own (see modelica_stub/), and longjmps
 * back like OpenModelica's does, so the test sees exactly what a tool would.
 * Needs PYTHONPATH to hold the source tree's python/ (set by modelica.cmake).
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include <setjmp.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "pyctrl_modelica.h"

jmp_buf pyctrl_test_error_jump;
char pyctrl_test_error_text[65536];
int pyctrl_test_error_count = 0;

void ModelicaFormatError(const char *format, ...)
{
    va_list args;
    va_start(args, format);
    vsnprintf(pyctrl_test_error_text, sizeof pyctrl_test_error_text, format, args);
    va_end(args);
    pyctrl_test_error_count++;
    longjmp(pyctrl_test_error_jump, 1);
}

static int failures = 0;

#define CHECK(cond, ...)                                                  \
    do {                                                                  \
        if (!(cond)) {                                                    \
            failures++;                                                   \
            fprintf(stderr, "test_modelica_wrapper.c:%d: FAILED: %s: ", __LINE__, #cond); \
            fprintf(stderr, __VA_ARGS__);                                 \
            fputc('\n', stderr);                                          \
        }                                                                 \
    } while (0)

/* A target that cannot be imported: the constructor wrapper must not return,
 * and the error must carry libpyctrl's own text, which names the module. */
static void test_new_failure_reaches_modelica_error(void)
{
    /* volatile: changed between setjmp and longjmp, read after it */
    void *volatile ctrl = NULL;
    volatile int returned = 0;
    int before = pyctrl_test_error_count;

    pyctrl_test_error_text[0] = '\0';
    if (setjmp(pyctrl_test_error_jump) == 0) {
        ctrl = PyCtrl_new("no_such_module_xyz:Thing", "{}", 1, 1);
        returned = 1;
    }
    CHECK(!returned, "PyCtrl_new returned %p instead of raising", ctrl);
    CHECK(pyctrl_test_error_count == before + 1, "ModelicaFormatError called %d times, expected 1",
          pyctrl_test_error_count - before);
    CHECK(strstr(pyctrl_test_error_text, "no_such_module_xyz") != NULL,
          "message does not name the module: \"%s\"", pyctrl_test_error_text);
    CHECK(strncmp(pyctrl_test_error_text, "PyCtrl.Controller: ", 19) == 0,
          "message does not say which Modelica class failed: \"%s\"", pyctrl_test_error_text);
    /* Intact: no pyctrl call since the failure, so the library still holds
     * the same text, and it must appear whole, not cut or reformatted. */
    CHECK(pyctrl_last_error()[0] != '\0', "pyctrl_last_error() is empty after a failure");
    CHECK(strstr(pyctrl_test_error_text, pyctrl_last_error()) != NULL,
          "message \"%s\" does not contain pyctrl_last_error() \"%s\"", pyctrl_test_error_text,
          pyctrl_last_error());
    /* A tool may run the destructor of an object whose constructor failed. */
    PyCtrl_free(NULL);
}

/* Bad settings JSON: also a construction failure with the text intact. */
static void test_bad_settings(void)
{
    volatile int returned = 0;

    pyctrl_test_error_text[0] = '\0';
    if (setjmp(pyctrl_test_error_jump) == 0) {
        (void)PyCtrl_new("pyctrl.controllers:Hysteresis", "{\"low\": ", 1, 1);
        returned = 1;
    }
    CHECK(!returned, "PyCtrl_new accepted broken settings");
    CHECK(strstr(pyctrl_test_error_text, pyctrl_last_error()) != NULL && pyctrl_last_error()[0] != '\0',
          "message \"%s\" does not contain pyctrl_last_error()", pyctrl_test_error_text);
}

/* The Python hysteresis through the wrappers, as the Modelica block calls
 * it: rule from the common brief, element-wise, state kept between calls. */
static void test_round_trip_hysteresis(void)
{
    void *volatile ctrl = NULL;
    /* u[0] walks down through low, back up through high; u[1] stays high. */
    static const double u0[] = {20.5, 19.9, 20.5, 21.0, 21.1, 20.5, 19.0};
    static const double expect0[] = {0.0, 1.0, 1.0, 1.0, 0.0, 0.0, 1.0};
    double u[2], y[2];
    int k;
    volatile int failed_at = -1;

    pyctrl_test_error_text[0] = '\0';
    if (setjmp(pyctrl_test_error_jump) != 0) {
        CHECK(0, "wrapper raised during round trip (step %d): %s", failed_at, pyctrl_test_error_text);
        PyCtrl_free(ctrl);
        return;
    }
    ctrl = PyCtrl_new("pyctrl.controllers:Hysteresis", "{\"low\": 20, \"high\": 21}", 2, 2);
    CHECK(ctrl != NULL, "PyCtrl_new returned NULL without raising");
    for (k = 0; k < (int)(sizeof u0 / sizeof u0[0]); k++) {
        failed_at = k;
        u[0] = u0[k];
        u[1] = 25.0;
        y[0] = y[1] = -1.0;
        PyCtrl_exchange(ctrl, 900.0 * k, u, 2, y, 2);
        CHECK(y[0] == expect0[k], "step %d: u=%g gave y[0]=%g, expected %g", k, u0[k], y[0], expect0[k]);
        CHECK(y[1] == 0.0, "step %d: y[1]=%g, expected 0", k, y[1]);
    }
    failed_at = -1;

    /* A wrong input count is an exchange failure: it must raise with the
     * library's text, and the handle must stay usable and freeable. */
    {
        volatile int returned = 0;
        if (setjmp(pyctrl_test_error_jump) == 0) {
            PyCtrl_exchange(ctrl, 1e4, u, 1, y, 2);
            returned = 1;
        }
        CHECK(!returned, "PyCtrl_exchange accepted nu=1 for a controller built with nu=2");
        CHECK(strncmp(pyctrl_test_error_text, "PyCtrl.exchange: ", 17) == 0,
              "message does not say which Modelica function failed: \"%s\"", pyctrl_test_error_text);
        CHECK(strstr(pyctrl_test_error_text, pyctrl_last_error()) != NULL && pyctrl_last_error()[0] != '\0',
              "message \"%s\" does not contain pyctrl_last_error()", pyctrl_test_error_text);
    }
    if (setjmp(pyctrl_test_error_jump) == 0) {
        u[0] = 22.0;
        PyCtrl_exchange(ctrl, 2e4, u, 2, y, 2);
        CHECK(y[0] == 0.0, "after a failed call, u=22 gave y[0]=%g, expected 0", y[0]);
    } else {
        CHECK(0, "handle unusable after a failed call: %s", pyctrl_test_error_text);
    }
    PyCtrl_free(ctrl);
}

int main(void)
{
    test_new_failure_reaches_modelica_error();
    test_bad_settings();
    test_round_trip_hysteresis();
    if (failures != 0) {
        fprintf(stderr, "test_modelica_wrapper: %d check(s) failed\n", failures);
        return 1;
    }
    printf("test_modelica_wrapper: all checks passed\n");
    return 0;
}
