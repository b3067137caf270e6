/*
 * test_sim_run.c - libpyctrl_sim through its C API (pyctrl_sim.h): the room
 * with native:hysteresis for a week, the switching law, result rows and
 * columns, CSV and .mat files read back, argument errors, and the Python
 * Hysteresis giving the same trajectory as the native one.
 *
 *   test_sim_run                     run every test (files go to the cwd)
 *   test_sim_run --check-csv FILE N  check a pyctrl-sim room CSV of N rows
 *                                    (used by ctest after a CLI run)
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "pyctrl_sim.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define CHECK_LAST_ERROR() pyctrl_sim_last_error()
#include "check.h"

#define WEEK 604800.0
#define PI 3.14159265358979323846

/* A table: column names + row-major data, from the API or a CSV file. */
typedef struct table {
    int rows;
    int cols;
    char names[16][32];
    double *data;
} table;

static int col_of(const table *t, const char *name)
{
    int c;
    for (c = 0; c < t->cols; c++) {
        if (strcmp(t->names[c], name) == 0) {
            return c;
        }
    }
    return -1;
}

static double at(const table *t, int row, int col)
{
    return t->data[(size_t)row * (size_t)t->cols + (size_t)col];
}

static void table_from_result(table *t, const pyctrl_sim_result *r)
{
    int c;
    t->rows = pyctrl_sim_result_rows(r);
    t->cols = pyctrl_sim_result_cols(r);
    for (c = 0; c < t->cols && c < 16; c++) {
        snprintf(t->names[c], sizeof t->names[c], "%s", pyctrl_sim_result_name(r, c));
    }
    t->data = (double *)pyctrl_sim_result_data(r);
}

/* Reads a pyctrl-sim CSV; returns 0 and a malloc'ed t->data. */
static int table_from_csv(table *t, const char *path)
{
    char line[4096];
    FILE *fp = fopen(path, "r");
    int cap = 1024;
    if (fp == NULL) {
        return -1;
    }
    memset(t, 0, sizeof *t);
    if (fgets(line, sizeof line, fp) == NULL) {
        fclose(fp);
        return -1;
    }
    {
        char *tok = strtok(line, ",\n");
        while (tok != NULL && t->cols < 16) {
            snprintf(t->names[t->cols++], sizeof t->names[0], "%s", tok);
            tok = strtok(NULL, ",\n");
        }
    }
    t->data = malloc((size_t)cap * (size_t)t->cols * sizeof(double));
    while (t->data != NULL && fgets(line, sizeof line, fp) != NULL) {
        char *p = line, *end;
        int c;
        if (t->rows == cap) {
            double *bigger = realloc(t->data, (size_t)cap * 2 * (size_t)t->cols * sizeof(double));
            if (bigger == NULL) {
                break;
            }
            t->data = bigger;
            cap *= 2;
        }
        for (c = 0; c < t->cols; c++) {
            t->data[(size_t)t->rows * (size_t)t->cols + (size_t)c] = strtod(p, &end);
            if (end == p || (c + 1 < t->cols && *end != ',') || (c + 1 == t->cols && *end != '\n')) {
                fprintf(stderr, "%s: malformed row %d: %s", path, t->rows + 1, line);
                fclose(fp);
                return -1;
            }
            p = end + 1;
        }
        t->rows++;
    }
    fclose(fp);
    return t->data != NULL ? 0 : -1;
}

/* The brief's room + hysteresis (low 20, high 21, initial off), checked on
 * post-exchange rows: y follows the law, Q = Q_h*y, T_out is the sine,
 * the room heats from 18 degC and then stays near the band. */
static void check_room_week(const table *t, int expect_rows, double period)
{
    int ct = col_of(t, "time"), ca = col_of(t, "T_a"), cw = col_of(t, "T_w"), co = col_of(t, "T_out");
    int cq = col_of(t, "Q"), cy = col_of(t, "y");
    int i, switches = 0, on_rows = 0;
    double prev_y = 0.0, min_late = 1e300, max_late = -1e300;

    CHECK(t->rows == expect_rows, "rows %d, expected %d", t->rows, expect_rows);
    CHECK(t->cols == 6, "cols %d", t->cols);
    CHECK(ct == 0 && ca > 0 && cw > 0 && co > 0 && cq > 0 && cy > 0, "columns time,T_a,T_w,T_out,Q,y");
    if (t->rows != expect_rows || ct != 0 || ca < 0 || cw < 0 || co < 0 || cq < 0 || cy < 0) {
        return;
    }
    CHECK(at(t, 0, ca) == 18.0 && at(t, 0, cw) == 18.0, "start 18/18, got %g/%g", at(t, 0, ca), at(t, 0, cw));
    CHECK(at(t, 0, cy) == 1.0, "18 degC < 20: heater on at t=0");
    for (i = 0; i < t->rows; i++) {
        double time = at(t, i, ct), Ta = at(t, i, ca), y = at(t, i, cy);
        double expect_y = Ta < 20.0 ? 1.0 : Ta > 21.0 ? 0.0 : prev_y;
        double Tout = 5.0 + 5.0 * sin(2.0 * PI * (time - 32400.0) / 86400.0);
        CHECK(fabs(time - period * i) < 1e-9, "row %d at t=%.17g", i, time);
        CHECK(y == expect_y, "row %d t=%g T_a=%.6f: y=%g, expected %g", i, time, Ta, y, expect_y);
        CHECK(at(t, i, cq) == 3000.0 * y, "row %d: Q=%g with y=%g", i, at(t, i, cq), y);
        CHECK(fabs(at(t, i, co) - Tout) < 1e-9, "row %d: T_out=%.17g, expected %.17g", i, at(t, i, co), Tout);
        CHECK(Ta > 17.9 && Ta < 23.0, "row %d: T_a=%g out of any sane range", i, Ta);
        if (i > 0 && y != prev_y) {
            switches++;
        }
        if (time >= 86400.0) {
            min_late = Ta < min_late ? Ta : min_late;
            max_late = Ta > max_late ? Ta : max_late;
        }
        on_rows += y == 1.0;
        prev_y = y;
        if (failures > 20) {
            return;
        }
    }
    /* Overshoot per sample is about Q_h/C_a*period = 1.35 K at 900 s. */
    CHECK(min_late > 18.5 && min_late < 20.0, "after a day T_a dips below 20 but not far: min %g", min_late);
    CHECK(max_late > 21.0 && max_late < 22.5, "after a day T_a rises above 21 but not far: max %g", max_late);
    CHECK(switches > 50, "the heater switches often in a week: %d", switches);
    CHECK(on_rows > t->rows / 4 && on_rows < t->rows, "heater on in %d of %d rows", on_rows, t->rows);
}

static void test_room_native_week(void)
{
    pyctrl_sim_result *r = NULL;
    table t;
    long steps = -1, nfe = -1, nex = -1;
    int rc = pyctrl_sim_run("room", "native:hysteresis", NULL, 0.0, WEEK, 900.0, 1e-6, NULL, NULL, &r);
    CHECK(rc == 0, "rc %d", rc);
    CHECK(r != NULL, "result");
    if (r == NULL) {
        return;
    }
    table_from_result(&t, r);
    check_room_week(&t, 673, 900.0);
    CHECK(strcmp(pyctrl_sim_result_name(r, 0), "time") == 0, "column 0 is time");
    CHECK(pyctrl_sim_result_name(r, -1) == NULL && pyctrl_sim_result_name(r, 6) == NULL, "out of range names");
    CHECK(pyctrl_sim_result_stats(r, &steps, &nfe, &nex) == 0, "stats");
    CHECK(nex == 673 && steps > 673 && nfe >= steps, "stats: %ld exchanges, %ld steps, %ld rhs", nex, steps, nfe);
    pyctrl_sim_result_free(r);
    pyctrl_sim_result_free(NULL);
    CHECK(pyctrl_sim_result_stats(NULL, NULL, NULL, NULL) == -1, "stats of NULL");
}

/* Tighter tolerance must agree with the default one to well below the
 * band width: the integration is converged, not an artefact of rtol. */
static void test_room_tolerance(void)
{
    pyctrl_sim_result *a = NULL, *b = NULL;
    int rca = pyctrl_sim_run("room", "native:hysteresis", "{}", 0.0, 86400.0, 900.0, 1e-6, "", "", &a);
    int rcb = pyctrl_sim_run("room", "native:hysteresis", "{}", 0.0, 86400.0, 900.0, 1e-10, "", "", &b);
    CHECK(rca == 0 && rcb == 0, "rc %d %d", rca, rcb);
    if (a != NULL && b != NULL && pyctrl_sim_result_rows(a) == pyctrl_sim_result_rows(b)) {
        const double *da = pyctrl_sim_result_data(a), *db = pyctrl_sim_result_data(b);
        int n = pyctrl_sim_result_rows(a) * pyctrl_sim_result_cols(a), i;
        double worst = 0.0;
        for (i = 0; i < n; i++) {
            double d = fabs(da[i] - db[i]);
            worst = d > worst ? d : worst;
        }
        CHECK(worst < 1e-3, "rtol 1e-6 vs 1e-10 differ by %g", worst);
    }
    pyctrl_sim_result_free(a);
    pyctrl_sim_result_free(b);
}

static void test_sampling_edges(void)
{
    pyctrl_sim_result *r = NULL;
    int rc;

    /* stop not a sample instant: samples 0, 300, 600, 900 and the stop row */
    rc = pyctrl_sim_run("room", "native:hysteresis", NULL, 0.0, 1000.0, 300.0, 1e-6, NULL, NULL, &r);
    CHECK(rc == 0 && pyctrl_sim_result_rows(r) == 5, "rc %d rows %d", rc, pyctrl_sim_result_rows(r));
    if (rc == 0 && pyctrl_sim_result_rows(r) == 5) {
        const double *d = pyctrl_sim_result_data(r);
        int nc = pyctrl_sim_result_cols(r);
        CHECK(d[3 * nc] == 900.0 && d[4 * nc] == 1000.0, "last rows at 900 and 1000: %g %g", d[3 * nc], d[4 * nc]);
        CHECK(d[4 * nc + nc - 1] == d[3 * nc + nc - 1], "y held after the last sample");
        CHECK(d[4 * nc + 1] > d[3 * nc + 1], "still heating between 900 and 1000 s");
    }
    pyctrl_sim_result_free(r);

    /* start_time: the first sample and the integration start there */
    r = NULL;
    rc = pyctrl_sim_run("room", "native:hysteresis", NULL, 100.0, 1000.0, 300.0, 1e-6, NULL, NULL, &r);
    CHECK(rc == 0 && pyctrl_sim_result_rows(r) == 4, "rc %d rows %d", rc, pyctrl_sim_result_rows(r));
    if (rc == 0 && pyctrl_sim_result_rows(r) == 4) {
        const double *d = pyctrl_sim_result_data(r);
        int nc = pyctrl_sim_result_cols(r);
        CHECK(d[0] == 100.0 && d[nc] == 400.0 && d[3 * nc] == 1000.0, "times 100, 400, ..., 1000");
        CHECK(d[1] == 18.0, "T_a starts at T_a_start at the start time");
    }
    pyctrl_sim_result_free(r);

    /* start == stop: one sample */
    r = NULL;
    rc = pyctrl_sim_run("room", "native:hysteresis", NULL, 5.0, 5.0, 300.0, 1e-6, NULL, NULL, &r);
    CHECK(rc == 0 && pyctrl_sim_result_rows(r) == 1, "rc %d rows %d", rc, pyctrl_sim_result_rows(r));
    pyctrl_sim_result_free(r);
}

static void test_params_and_settings(void)
{
    pyctrl_sim_result *r = NULL;
    int rc, i;

    /* No heater power: the heater is commanded on but the room cools. */
    rc = pyctrl_sim_run("room", "native:hysteresis", NULL, 0.0, 86400.0, 900.0, 1e-6, " Q_h = 0 , T_a_start=19.5",
                        NULL, &r);
    CHECK(rc == 0, "rc %d", rc);
    if (rc == 0) {
        const double *d = pyctrl_sim_result_data(r);
        int nc = pyctrl_sim_result_cols(r), n = pyctrl_sim_result_rows(r);
        CHECK(d[1] == 19.5, "T_a_start override: %g", d[1]);
        for (i = 0; i < n; i++) {
            CHECK(d[i * nc + 4] == 0.0 && d[i * nc + 5] == 1.0, "row %d: Q = 0 while y = 1", i);
        }
        CHECK(d[nc + 1] < 19.5 && d[(n - 1) * nc + 1] < 18.0, "the unheated room cools: %g after a day",
              d[(n - 1) * nc + 1]);
    }
    pyctrl_sim_result_free(r);

    /* Settings: a narrower band at a lower level, initially on. */
    r = NULL;
    rc = pyctrl_sim_run("room", "native:hysteresis", "{\"low\": 18.5, \"high\": 19, \"initial\": true}", 0.0,
                        2.0 * 86400.0, 900.0, 1e-6, "T_a_start=18.7", NULL, &r);
    CHECK(rc == 0, "rc %d", rc);
    if (rc == 0) {
        const double *d = pyctrl_sim_result_data(r);
        int nc = pyctrl_sim_result_cols(r), n = pyctrl_sim_result_rows(r), switches = 0;
        double prev = 1.0;
        CHECK(d[5] == 1.0, "initial=true and 18.5 <= 18.7 <= 19: stays on");
        for (i = 0; i < n; i++) {
            double Ta = d[i * nc + 1], y = d[i * nc + 5];
            double want = Ta < 18.5 ? 1.0 : Ta > 19.0 ? 0.0 : prev;
            CHECK(y == want, "row %d T_a=%g: y=%g, expected %g with low=18.5 high=19", i, Ta, y, want);
            switches += y != prev;
            prev = y;
        }
        CHECK(switches > 10, "switches around the lower band: %d", switches);
    }
    pyctrl_sim_result_free(r);
}

static void expect_error(int rc, int want_rc, pyctrl_sim_result *r, const char *text, const char *what)
{
    CHECK(rc == want_rc, "%s: rc %d, expected %d", what, rc, want_rc);
    CHECK(HAS(text), "%s: message should contain \"%s\"", what, text);
    CHECK(r == NULL, "%s: no result before the run started", what);
    pyctrl_sim_result_free(r);
}

static void test_errors(void)
{
    pyctrl_sim_result *r = (pyctrl_sim_result *)&r; /* must be overwritten with NULL */
    int rc;

    rc = pyctrl_sim_run("nope", "native:hysteresis", NULL, 0, 10, 1, 1e-6, NULL, NULL, &r);
    expect_error(rc, PYCTRL_SIM_EINVAL, r, "unknown model \"nope\"", "unknown model");
    r = NULL;
    rc = pyctrl_sim_run("room", "native:hysteresis", NULL, 0, 10, 0, 1e-6, NULL, NULL, &r);
    expect_error(rc, PYCTRL_SIM_EINVAL, r, "--period must be > 0, got 0", "period 0");
    r = NULL;
    rc = pyctrl_sim_run("room", "native:hysteresis", NULL, 0, 10, -1, 1e-6, NULL, NULL, &r);
    expect_error(rc, PYCTRL_SIM_EINVAL, r, "--period must be > 0, got -1", "period -1");
    r = NULL;
    rc = pyctrl_sim_run("room", "native:hysteresis", NULL, 20, 10, 1, 1e-6, NULL, NULL, &r);
    expect_error(rc, PYCTRL_SIM_EINVAL, r, "--start-time 20 is after --stop-time 10", "start after stop");
    r = NULL;
    rc = pyctrl_sim_run("room", "native:hysteresis", NULL, 0, 10, 1, 0.0, NULL, NULL, &r);
    expect_error(rc, PYCTRL_SIM_EINVAL, r, "--rtol must be > 0", "rtol 0");
    r = NULL;
    rc = pyctrl_sim_run("room", "native:hysteresis", NULL, 0, 10, 1, 1e-6, "C_x=1", NULL, &r);
    expect_error(rc, PYCTRL_SIM_EINVAL, r, "no parameter \"C_x\"", "unknown parameter");
    r = NULL;
    rc = pyctrl_sim_run("room", "native:hysteresis", NULL, 0, 10, 1, 1e-6, "C_a=big", NULL, &r);
    expect_error(rc, PYCTRL_SIM_EINVAL, r, "--param C_a: value \"big\" is not a finite number", "bad value");
    r = NULL;
    rc = pyctrl_sim_run("room", "native:hysteresis", NULL, 0, 10, 1, 1e-6, "C_a", NULL, &r);
    expect_error(rc, PYCTRL_SIM_EINVAL, r, "expected name=value", "no '='");
    r = NULL;
    rc = pyctrl_sim_run("room", "native:nothing", NULL, 0, 10, 1, 1e-6, NULL, NULL, &r);
    expect_error(rc, PYCTRL_SIM_EINVAL, r, "unknown native controller \"native:nothing\"", "unknown native");
    r = NULL;
    rc = pyctrl_sim_run("room", "", NULL, 0, 10, 1, 1e-6, NULL, NULL, &r);
    expect_error(rc, PYCTRL_SIM_EINVAL, r, "--controller is required", "empty controller");
    r = NULL;
    rc = pyctrl_sim_run("room", "native:hysteresis", NULL, 0, 10, 1, 1e-6, NULL, "no-such-dir/x.csv", &r);
    expect_error(rc, PYCTRL_SIM_EINVAL, r, "cannot create no-such-dir/x.csv", "missing directory");
    r = NULL;
    rc = pyctrl_sim_run("room", "native:hysteresis", NULL, 0, 10, 1, 1e-6, NULL, "x.txt", &r);
    expect_error(rc, PYCTRL_SIM_EINVAL, r, "use a .csv or .mat", "unknown extension");

    /* Controller initialisation failures: the settings are checked per key, and a bad
     * setting is bad input (PYCTRL_SIM_EINVAL, exit 2 in pyctrl-sim). */
    r = NULL;
    rc = pyctrl_sim_run("room", "native:hysteresis", "{\"lo\": 1}", 0, 10, 1, 1e-6, NULL, NULL, &r);
    expect_error(rc, PYCTRL_SIM_EINVAL, r, "unknown settings key \"lo\"", "unknown key");
    r = NULL;
    rc = pyctrl_sim_run("room", "native:hysteresis", "{\"low\": \"20\"}", 0, 10, 1, 1e-6, NULL, NULL, &r);
    expect_error(rc, PYCTRL_SIM_EINVAL, r, "key \"low\": expected a number or true/false, got a string", "string");
    r = NULL;
    rc = pyctrl_sim_run("room", "native:hysteresis", "{\"high\": true}", 0, 10, 1, 1e-6, NULL, NULL, &r);
    expect_error(rc, PYCTRL_SIM_EINVAL, r, "key \"high\": expected a number, got a boolean", "bool high");
    r = NULL;
    rc = pyctrl_sim_run("room", "native:hysteresis", "{\"initial\": 1}", 0, 10, 1, 1e-6, NULL, NULL, &r);
    expect_error(rc, PYCTRL_SIM_EINVAL, r, "key \"initial\": expected true or false, got 1", "numeric initial");
    r = NULL;
    rc = pyctrl_sim_run("room", "native:hysteresis", "{\"low\": 21, \"high\": 21}", 0, 10, 1, 1e-6, NULL, NULL, &r);
    expect_error(rc, PYCTRL_SIM_EINVAL, r, "low must be < high, got low=21 and high=21", "empty band");
    r = NULL;
    rc = pyctrl_sim_run("room", "native:hysteresis", "{\"low\": [1]}", 0, 10, 1, 1e-6, NULL, NULL, &r);
    expect_error(rc, PYCTRL_SIM_EINVAL, r, "got an array", "array");
    r = NULL;
    rc = pyctrl_sim_run("room", "native:hysteresis", "[1]", 0, 10, 1, 1e-6, NULL, NULL, &r);
    expect_error(rc, PYCTRL_SIM_EINVAL, r, "settings must be a JSON object", "not an object");
    r = NULL;
    rc = pyctrl_sim_run("room", "native:hysteresis", "{\"low\": 1} x", 0, 10, 1, 1e-6, NULL, NULL, &r);
    expect_error(rc, PYCTRL_SIM_EINVAL, r, "unexpected text after the object", "trailing text");
    r = NULL;
    rc = pyctrl_sim_run("room", "native:hysteresis", "{\"low\": 1e}", 0, 10, 1, 1e-6, NULL, NULL, &r);
    expect_error(rc, PYCTRL_SIM_EINVAL, r, "key \"low\": expected a number", "bad number");

    /* A success clears the message. */
    rc = pyctrl_sim_run("room", "native:hysteresis", NULL, 0, 10, 1, 1e-6, NULL, NULL, NULL);
    CHECK(rc == 0 && pyctrl_sim_last_error()[0] == '\0', "rc %d, message cleared", rc);
}

static void test_describe(void)
{
    const char *j = pyctrl_sim_describe("room");
    CHECK(j != NULL, "describe room");
    if (j != NULL) {
        CHECK(strstr(j, "\"name\": \"room\"") != NULL, "name");
        CHECK(strstr(j, "{\"name\": \"C_a\", \"causality\": \"parameter\", \"unit\": \"J/K\", \"start\": 2000000,") !=
                  NULL,
              "C_a entry: %s", j);
        CHECK(strstr(j, "\"measurements\": [\"T_a\"], \"commands\": [\"y\"]") != NULL, "measurements/commands");
        CHECK(pyctrl_sim_describe("room") == j, "cached");
    }
    CHECK(pyctrl_sim_describe("nope") == NULL && HAS("unknown model \"nope\""), "unknown model");
    CHECK(pyctrl_sim_model_count() >= 1 && strcmp(pyctrl_sim_model_name(0), "room") == 0, "registry");
    CHECK(pyctrl_sim_model_name(-1) == NULL && pyctrl_sim_model_name(1000) == NULL, "out of range");
}

static void test_csv_file(void)
{
    pyctrl_sim_result *r = NULL;
    table t;
    int rc = pyctrl_sim_run("room", "native:hysteresis", NULL, 0.0, WEEK, 900.0, 1e-6, NULL, "sim_room.csv", &r);
    CHECK(rc == 0, "rc %d", rc);
    if (rc != 0 || table_from_csv(&t, "sim_room.csv") != 0) {
        CHECK(0, "sim_room.csv readable");
        pyctrl_sim_result_free(r);
        return;
    }
    check_room_week(&t, 673, 900.0);
    CHECK(t.rows == pyctrl_sim_result_rows(r) &&
              memcmp(t.data, pyctrl_sim_result_data(r), sizeof(double) * (size_t)t.rows * (size_t)t.cols) == 0,
          "the CSV holds exactly the result values (%%.17g round-trips)");
    free(t.data);
    pyctrl_sim_result_free(r);
}

/* Walks the v4 matrices of a .mat file; checks the trajectory layout. */
static void test_mat_file(void)
{
    pyctrl_sim_result *r = NULL;
    FILE *fp;
    int32_t h[5];
    char name[64];
    int seen = 0, rows_ok = 0;
    int rc = pyctrl_sim_run("room", "native:hysteresis", NULL, 0.0, 86400.0, 900.0, 1e-6, "Q_h=2500",
                            "sim_room.mat", &r);
    CHECK(rc == 0, "rc %d", rc);
    fp = fopen("sim_room.mat.tmp", "rb");
    CHECK(fp == NULL, "no .tmp left behind");
    if (fp != NULL) {
        fclose(fp);
    }
    fp = fopen("sim_room.mat", "rb");
    CHECK(fp != NULL, "sim_room.mat exists");
    if (fp == NULL || r == NULL) {
        pyctrl_sim_result_free(r);
        return;
    }
    while (fread(h, sizeof h[0], 5, fp) == 5) {
        size_t elem = h[0] == 0 ? 8 : h[0] == 20 ? 4 : 1;
        size_t n = (size_t)h[1] * (size_t)h[2];
        long skip;
        CHECK(h[3] == 0 && h[4] > 0 && h[4] < (int)sizeof name, "header of matrix %d", seen);
        if (h[4] <= 0 || h[4] >= (int)sizeof name || fread(name, 1, (size_t)h[4], fp) != (size_t)h[4]) {
            break;
        }
        skip = (long)(n * elem);
        if (seen == 0) {
            char aclass[44];
            CHECK(strcmp(name, "Aclass") == 0 && h[0] == 51 && h[1] == 4 && h[2] == 11, "Aclass first");
            if (fread(aclass, 1, 44, fp) == 44) {
                /* column-major 4 x 11: row 3 is "binTrans" */
                char row3[9];
                int k;
                for (k = 0; k < 8; k++) {
                    row3[k] = aclass[k * 4 + 3];
                }
                row3[8] = '\0';
                CHECK(strcmp(row3, "binTrans") == 0, "Aclass row 4 '%s'", row3);
            }
            skip = 0;
        } else if (strcmp(name, "data_1") == 0) {
            double d1[24];
            CHECK(h[0] == 0 && h[1] == 12 && h[2] == 2, "data_1 12 x 2: %d x %d", h[1], h[2]);
            if (h[1] == 12 && h[2] == 2 && fread(d1, 8, 24, fp) == 24) {
                CHECK(d1[0] == 0.0 && d1[12] == 86400.0, "data_1 time range %g..%g", d1[0], d1[12]);
                CHECK(d1[6] == 2500.0 && d1[18] == 2500.0, "Q_h override in data_1: %g", d1[6]);
                skip = 0;
            }
        } else if (strcmp(name, "data_2") == 0) {
            int nr = pyctrl_sim_result_rows(r), nc = pyctrl_sim_result_cols(r);
            double *d2 = malloc(n * sizeof(double));
            CHECK(h[0] == 0 && h[1] == nc && h[2] == nr, "data_2 %d x %d, expected %d x %d", h[1], h[2], nc, nr);
            if (d2 != NULL && h[1] == nc && h[2] == nr && fread(d2, 8, n, fp) == n) {
                rows_ok = memcmp(d2, pyctrl_sim_result_data(r), n * sizeof(double)) == 0;
                skip = 0;
            }
            free(d2);
        }
        if (skip > 0) {
            fseek(fp, skip, SEEK_CUR);
        }
        seen++;
    }
    fclose(fp);
    CHECK(seen == 6, "6 matrices (Aclass, name, description, dataInfo, data_1, data_2), got %d", seen);
    CHECK(rows_ok, "data_2 equals the result rows");
    pyctrl_sim_result_free(r);
}

/* The Python Hysteresis through libpyctrl must reproduce the native run:
 * same switching instants and temperatures within 1e-6 K. */
static void test_python_matches_native(void)
{
    pyctrl_sim_result *a = NULL, *b = NULL;
    const char *settings = "{\"low\": 20.0, \"high\": 21.0, \"initial\": false}";
    int rca = pyctrl_sim_run("room", "native:hysteresis", settings, 0.0, WEEK, 900.0, 1e-6, NULL, NULL, &a);
    int rcb = pyctrl_sim_run("room", "pyctrl.controllers:Hysteresis", settings, 0.0, WEEK, 900.0, 1e-6, NULL,
                             NULL, &b);
    CHECK(rca == 0, "native rc %d", rca);
    CHECK(rcb == 0, "python rc %d", rcb);
    if (rca == 0 && rcb == 0) {
        const double *da = pyctrl_sim_result_data(a), *db = pyctrl_sim_result_data(b);
        int n = pyctrl_sim_result_rows(a), nc = pyctrl_sim_result_cols(a), i, c;
        CHECK(n == pyctrl_sim_result_rows(b) && nc == pyctrl_sim_result_cols(b), "same shape");
        for (i = 0; i < n && n == pyctrl_sim_result_rows(b); i++) {
            CHECK(da[i * nc + nc - 1] == db[i * nc + nc - 1], "y differs at t=%g", da[i * nc]);
            for (c = 0; c < nc; c++) {
                CHECK(fabs(da[i * nc + c] - db[i * nc + c]) <= 1e-6, "row %d col %d: %.17g vs %.17g", i, c,
                      da[i * nc + c], db[i * nc + c]);
            }
            if (failures > 20) {
                break;
            }
        }
    }
    pyctrl_sim_result_free(a);
    pyctrl_sim_result_free(b);

    /* A failing Python target: the error text of libpyctrl comes through. */
    b = (pyctrl_sim_result *)&b;
    rcb = pyctrl_sim_run("room", "pyctrl_no_such_module_xyz:C", NULL, 0.0, 10.0, 1.0, 1e-6, NULL, NULL, &b);
    CHECK(rcb == PYCTRL_SIM_EFAIL && b == NULL, "rc %d", rcb);
    CHECK(HAS("pyctrl_no_such_module_xyz"), "names the target");
}

int main(int argc, char **argv)
{
    if (argc == 4 && strcmp(argv[1], "--check-csv") == 0) {
        table t;
        if (table_from_csv(&t, argv[2]) != 0) {
            fprintf(stderr, "test_sim_run: cannot read %s\n", argv[2]);
            return 1;
        }
        check_room_week(&t, atoi(argv[3]), 900.0);
        free(t.data);
    } else {
        test_room_native_week();
        test_room_tolerance();
        test_sampling_edges();
        test_params_and_settings();
        test_errors();
        test_describe();
        test_csv_file();
        test_mat_file();
        test_python_matches_native();
    }
    printf("%d checks, %d failures\n", checks, failures);
    return failures == 0 ? 0 : 1;
}
