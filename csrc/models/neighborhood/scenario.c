/*
 * scenario.c - reads the neighbourhood scenario directory written by
 * `pyctrl neighborhood scenario` (contract: scenario.json + profiles.csv,
 * see python/pyctrl/neighborhood): the period from scenario.json and every
 * profile row, checked against the contract (column names and order, one
 * row per 60 s step from start to stop, finite numbers).
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "nbh.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define HOW_TO_MAKE "make one with `pyctrl neighborhood scenario --period winter --seed 1 --output DIR`"

static char *read_text(const char *path, char *err, int err_cap)
{
    FILE *f = fopen(path, "rb");
    char *text = NULL;
    long size;
    if (f == NULL) {
        snprintf(err, (size_t)err_cap, "cannot open %s: %s (%s)", path, strerror(errno), HOW_TO_MAKE);
        return NULL;
    }
    if (fseek(f, 0, SEEK_END) != 0 || (size = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0) {
        snprintf(err, (size_t)err_cap, "cannot read %s: %s", path, strerror(errno));
        goto cleanup;
    }
    text = malloc((size_t)size + 1);
    if (text == NULL) {
        snprintf(err, (size_t)err_cap, "out of memory reading %s (%ld bytes)", path, size);
        goto cleanup;
    }
    if (fread(text, 1, (size_t)size, f) != (size_t)size) {
        snprintf(err, (size_t)err_cap, "cannot read %s: short read", path);
        free(text);
        text = NULL;
        goto cleanup;
    }
    text[size] = '\0';
cleanup:
    fclose(f);
    return text;
}

/* ---- scenario.json: only the top-level numbers are needed ---- */

static const char *skip_ws(const char *s)
{
    while (*s == ' ' || *s == '\t' || *s == '\n' || *s == '\r') {
        s++;
    }
    return s;
}

/* Past a JSON string starting at s (on the quote); NULL if unterminated. */
static const char *skip_string(const char *s)
{
    for (s++; *s != '\0'; s++) {
        if (*s == '\\' && s[1] != '\0') {
            s++;
        } else if (*s == '"') {
            return s + 1;
        }
    }
    return NULL;
}

/* To the ',' or '}' that ends the value at s (nested containers and
 * strings skipped whole); NULL if the text ends first. */
static const char *skip_value(const char *s)
{
    int depth = 0;
    for (;;) {
        if (*s == '\0') {
            return NULL;
        }
        if (*s == '"') {
            s = skip_string(s);
            if (s == NULL) {
                return NULL;
            }
            continue;
        }
        if (depth == 0 && (*s == ',' || *s == '}')) {
            return s;
        }
        if (*s == '[' || *s == '{') {
            depth++;
        } else if (*s == ']' || *s == '}') {
            depth--;
        }
        s++;
    }
}

/* The number under top-level key in the object text; 0, or -1 with err. */
static int json_number(const char *path, const char *text, const char *key, double *value, char *err, int err_cap)
{
    const char *s = skip_ws(text);
    size_t klen = strlen(key);
    if (*s != '{') {
        snprintf(err, (size_t)err_cap, "%s: not a JSON object", path);
        return -1;
    }
    s = skip_ws(s + 1);
    while (*s == '"') {
        const char *key_start = s + 1;
        const char *key_end = skip_string(s);
        int match;
        if (key_end == NULL) {
            break;
        }
        match = (size_t)(key_end - 1 - key_start) == klen && strncmp(key_start, key, klen) == 0;
        s = skip_ws(key_end);
        if (*s != ':') {
            break;
        }
        s = skip_ws(s + 1);
        if (match) {
            char *end;
            errno = 0;
            *value = strtod(s, &end);
            if (end == s || errno == ERANGE || !isfinite(*value)) {
                snprintf(err, (size_t)err_cap, "%s: \"%s\" is not a finite number", path, key);
                return -1;
            }
            return 0;
        }
        s = skip_value(s);
        if (s == NULL) {
            break;
        }
        s = skip_ws(s);
        if (*s == ',') {
            s = skip_ws(s + 1);
        }
    }
    snprintf(err, (size_t)err_cap, "%s: no number \"%s\" at the top level (a scenario.json of format 1 has it)",
             path, key);
    return -1;
}

/* ---- profiles.csv ---- */

void nbh_column_name(int c, char *buf, int cap)
{
    static const char *const groups[] = {"P_pv_avail", "P_load", "dhw", "T_set", "Q_int"};
    if (c == C_TIME) {
        snprintf(buf, (size_t)cap, "time");
    } else if (c == C_T_OUT) {
        snprintf(buf, (size_t)cap, "T_out");
    } else if (c == C_I_SOL) {
        snprintf(buf, (size_t)cap, "I_sol_s");
    } else {
        snprintf(buf, (size_t)cap, "%s[%d]", groups[(c - C_PV) / NBH_N], (c - C_PV) % NBH_N + 1);
    }
}

static int check_header(const char *path, const char **cursor, char *err, int err_cap)
{
    const char *s = *cursor;
    char want[32];
    int c;
    for (c = 0; c < NBH_NCOLS; c++) {
        size_t n;
        const char *end = s;
        while (*end != ',' && *end != '\n' && *end != '\r' && *end != '\0') {
            end++;
        }
        nbh_column_name(c, want, (int)sizeof want);
        n = strlen(want);
        if ((size_t)(end - s) != n || strncmp(s, want, n) != 0) {
            snprintf(err, (size_t)err_cap, "%s: header column %d is \"%.*s\", the contract says \"%s\"", path, c + 1,
                     (int)(end - s > 40 ? 40 : end - s), s, want);
            return -1;
        }
        s = end;
        if (c + 1 < NBH_NCOLS) {
            if (*s != ',') {
                snprintf(err, (size_t)err_cap, "%s: the header has %d columns, the contract %d", path, c + 1,
                         NBH_NCOLS);
                return -1;
            }
            s++;
        }
    }
    if (*s == '\r') {
        s++;
    }
    if (*s != '\n') {
        snprintf(err, (size_t)err_cap, "%s: the header has more than the contract's %d columns", path, NBH_NCOLS);
        return -1;
    }
    *cursor = s + 1;
    return 0;
}

static int read_rows(const char *path, const char *s, nbh_scenario *sc, char *err, int err_cap)
{
    long r;
    for (r = 0; r < sc->n_rows; r++) {
        double *row = sc->rows + (size_t)r * NBH_NCOLS;
        double t_expected = sc->start + (double)r * sc->step;
        int c;
        if (*s == '\0') {
            snprintf(err, (size_t)err_cap, "%s: %ld data rows, expected %ld (from start %.17g to stop %.17g in %g s steps)",
                     path, r, sc->n_rows, sc->start, sc->stop, sc->step);
            return -1;
        }
        for (c = 0; c < NBH_NCOLS; c++) {
            char *end;
            errno = 0;
            row[c] = strtod(s, &end);
            if (end == s || errno == ERANGE || !isfinite(row[c])) {
                char name[32];
                nbh_column_name(c, name, (int)sizeof name);
                snprintf(err, (size_t)err_cap, "%s: line %ld, column %s: \"%.20s\" is not a finite number", path,
                         r + 2, name, s);
                return -1;
            }
            s = end;
            if (c + 1 < NBH_NCOLS && *s++ != ',') {
                snprintf(err, (size_t)err_cap, "%s: line %ld has %d values, the header %d", path, r + 2, c + 1,
                         NBH_NCOLS);
                return -1;
            }
        }
        if (*s == '\r') {
            s++;
        }
        if (*s != '\n' && *s != '\0') {
            snprintf(err, (size_t)err_cap, "%s: line %ld has more than %d values", path, r + 2, NBH_NCOLS);
            return -1;
        }
        if (*s == '\n') {
            s++;
        }
        if (fabs(row[C_TIME] - t_expected) > 1e-6 * (1.0 + fabs(t_expected))) {
            snprintf(err, (size_t)err_cap, "%s: line %ld has time %.17g, expected %.17g (start + %ld * %g s)", path,
                     r + 2, row[C_TIME], t_expected, r, sc->step);
            return -1;
        }
        for (c = C_PV; c < NBH_NCOLS; c++) {
            /* powers, flows and gains are magnitudes; a negative one is a
             * generator bug that would otherwise run silently */
            if (c < C_T_SET || c >= C_Q_INT) {
                if (row[c] < 0.0) {
                    char name[32];
                    nbh_column_name(c, name, (int)sizeof name);
                    snprintf(err, (size_t)err_cap, "%s: line %ld, column %s is negative (%g)", path, r + 2, name,
                             row[c]);
                    return -1;
                }
            }
        }
    }
    while (*s == '\n' || *s == '\r' || *s == ' ') {
        s++;
    }
    if (*s != '\0') {
        snprintf(err, (size_t)err_cap, "%s: more than the %ld data rows from start %.17g to stop %.17g", path,
                 sc->n_rows, sc->start, sc->stop);
        return -1;
    }
    return 0;
}

int nbh_scenario_read(const char *dir, nbh_scenario *sc, char *err, int err_cap)
{
    char path[4096];
    char *json = NULL, *csv = NULL;
    double format = 0.0, n_dw = 0.0, steps;
    const char *cursor;
    int rc = -1;

    memset(sc, 0, sizeof *sc);
    if (dir == NULL || dir[0] == '\0') {
        snprintf(err, (size_t)err_cap,
                 "the string parameter scenario is not set: it names a scenario directory (%s, then pass "
                 "--param scenario=DIR)",
                 HOW_TO_MAKE);
        return -1;
    }
    if (snprintf(path, sizeof path, "%s/profiles.csv", dir) >= (int)sizeof path) {
        snprintf(err, (size_t)err_cap, "scenario directory path is too long (%d characters at most)",
                 (int)sizeof path - 16);
        goto cleanup;
    }
    snprintf(path, sizeof path, "%s/scenario.json", dir);
    json = read_text(path, err, err_cap);
    if (json == NULL) {
        goto cleanup;
    }
    if (json_number(path, json, "format", &format, err, err_cap) != 0 ||
        json_number(path, json, "start", &sc->start, err, err_cap) != 0 ||
        json_number(path, json, "stop", &sc->stop, err, err_cap) != 0 ||
        json_number(path, json, "step", &sc->step, err, err_cap) != 0 ||
        json_number(path, json, "n_dwellings", &n_dw, err, err_cap) != 0) {
        goto cleanup;
    }
    if (format != 1.0) {
        snprintf(err, (size_t)err_cap, "%s: format %g, this plant reads format 1", path, format);
        goto cleanup;
    }
    if (n_dw != NBH_N) {
        snprintf(err, (size_t)err_cap, "%s: n_dwellings is %g, the plant has %d dwellings", path, n_dw, NBH_N);
        goto cleanup;
    }
    if (sc->step != NBH_STEP) {
        snprintf(err, (size_t)err_cap, "%s: step is %g s, the plant's profiles hold over %g s steps", path, sc->step,
                 NBH_STEP);
        goto cleanup;
    }
    steps = (sc->stop - sc->start) / sc->step;
    if (!(steps >= 1.0) || steps != floor(steps) || steps > 1e7) {
        snprintf(err, (size_t)err_cap, "%s: start %.17g and stop %.17g are not a whole number (>= 1) of %g s steps",
                 path, sc->start, sc->stop, sc->step);
        goto cleanup;
    }
    sc->n_rows = (long)steps;

    snprintf(path, sizeof path, "%s/profiles.csv", dir);
    csv = read_text(path, err, err_cap);
    if (csv == NULL) {
        goto cleanup;
    }
    sc->rows = malloc((size_t)sc->n_rows * NBH_NCOLS * sizeof(double));
    if (sc->rows == NULL) {
        snprintf(err, (size_t)err_cap, "out of memory for %ld profile rows of %s", sc->n_rows, path);
        goto cleanup;
    }
    cursor = csv;
    if (check_header(path, &cursor, err, err_cap) != 0 || read_rows(path, cursor, sc, err, err_cap) != 0) {
        goto cleanup;
    }
    rc = 0;

cleanup:
    free(json);
    free(csv);
    if (rc != 0) {
        nbh_scenario_free(sc);
    }
    return rc;
}

void nbh_scenario_free(nbh_scenario *sc)
{
    if (sc == NULL) {
        return;
    }
    free(sc->rows);
    sc->rows = NULL;
    sc->n_rows = 0;
}
