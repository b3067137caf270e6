/*
 * scenario.c - reads the neighbourhood scenario directory written by
 * `pyctrl neighborhood scenario` (contract: scenario.json + profiles.bin or
 * profiles.csv, see python/pyctrl/neighborhood/scenario.py): the period
 * from scenario.json and every profile row, checked against the contract
 * (column names and order, one row per 60 s step from start to stop,
 * finite numbers, no negative power, flow or gain).
 *
 * profiles.bin is read first when it exists: the magic "PCPROF01", the
 * offset of the data (uint64, little-endian), the CSV's header line, then
 * the rows as little-endian doubles, row-major.  The whole file is checked
 * once, block by block, when the scenario is opened, and afterwards only
 * the block of NBH_BLOCK_ROWS rows around the current one is in memory, so
 * a year costs what a day costs (the CSV of a year is 1 GB of text and
 * 0.7 GB of doubles).  profiles.csv (the Modelica tables' input) is read
 * whole, as before.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "nbh.h"

#include <errno.h>
#include <stdint.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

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

/* The checks every row passes, whichever file it came from: row r (from
 * 0), shown to the user as "<where> <shown>" (the CSV's line, the binary
 * file's row). */
static int check_row(const char *path, const char *where, long shown, long r, const double *row,
                     const nbh_scenario *sc, char *err, int err_cap)
{
    const double t_expected = sc->start + (double)r * sc->step;
    int c;
    for (c = 0; c < NBH_NCOLS; c++) {
        /* powers, flows and gains are magnitudes; a negative one is a
         * generator bug that would otherwise run silently */
        const int negative = c >= C_PV && (c < C_T_SET || c >= C_Q_INT) && row[c] < 0.0;
        char name[32];
        if (isfinite(row[c]) && !negative) {
            continue; /* every row of a year passes here: the name only for a message */
        }
        nbh_column_name(c, name, (int)sizeof name);
        if (!isfinite(row[c])) {
            snprintf(err, (size_t)err_cap, "%s: %s %ld, column %s is not a finite number (%g)", path, where,
                     shown, name, row[c]);
        } else {
            snprintf(err, (size_t)err_cap, "%s: %s %ld, column %s is negative (%g)", path, where, shown, name,
                     row[c]);
        }
        return -1;
    }
    if (fabs(row[C_TIME] - t_expected) > 1e-6 * (1.0 + fabs(t_expected))) {
        snprintf(err, (size_t)err_cap, "%s: %s %ld has time %.17g, expected %.17g (start + %ld * %g s)", path,
                 where, shown, row[C_TIME], t_expected, r, sc->step);
        return -1;
    }
    return 0;
}

static int read_rows(const char *path, const char *s, nbh_scenario *sc, char *err, int err_cap)
{
    long r;
    for (r = 0; r < sc->n_rows; r++) {
        double *row = sc->rows + (size_t)r * NBH_NCOLS;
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
        if (check_row(path, "line", r + 2, r, row, sc, err, err_cap) != 0) {
            return -1;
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

/* ---- profiles.bin ---- */

#define BIN_MAGIC "PCPROF01"
#define BIN_PREFIX 16 /* the magic and the data offset */

static uint64_t le64(const unsigned char *b)
{
    uint64_t v = 0;
    int i;
    for (i = 7; i >= 0; i--) {
        v = (v << 8) | b[i];
    }
    return v;
}

/* The doubles of the file are little-endian; on a big-endian host swap them. */
static void from_le(double *v, size_t n)
{
    const unsigned int one = 1;
    size_t i;
    if (*(const unsigned char *)&one == 1) {
        return;
    }
    for (i = 0; i < n; i++) {
        unsigned char *b = (unsigned char *)&v[i], t;
        int j;
        for (j = 0; j < 4; j++) {
            t = b[j];
            b[j] = b[7 - j];
            b[7 - j] = t;
        }
    }
}

/* Rows [first, first + count) of the open binary file into sc->rows. */
static int bin_read_block(nbh_scenario *sc, long first, long count, char *err, int err_cap)
{
    const size_t n = (size_t)count * NBH_NCOLS;
    if (fseek(sc->bin, (long)(sc->data_offset + (uint64_t)first * NBH_NCOLS * sizeof(double)), SEEK_SET) != 0 ||
        fread(sc->rows, sizeof(double), n, sc->bin) != n) {
        snprintf(err, (size_t)err_cap, "%s: cannot read rows %ld..%ld: %s", sc->path, first + 1, first + count,
                 ferror(sc->bin) ? strerror(errno) : "the file is shorter than its header says");
        return -1;
    }
    from_le(sc->rows, n);
    sc->first = first;
    sc->count = count;
    return 0;
}

static int bin_open(const char *path, nbh_scenario *sc, char *err, int err_cap)
{
    unsigned char prefix[BIN_PREFIX];
    char *header = NULL;
    const char *cursor;
    long size, r;
    uint64_t offset;
    int rc = -1;

    snprintf(sc->path, sizeof sc->path, "%s", path);
    sc->bin = fopen(path, "rb");
    if (sc->bin == NULL) {
        snprintf(err, (size_t)err_cap, "cannot open %s: %s (%s)", path, strerror(errno), HOW_TO_MAKE);
        return -1;
    }
    if (fseek(sc->bin, 0, SEEK_END) != 0 || (size = ftell(sc->bin)) < 0 || fseek(sc->bin, 0, SEEK_SET) != 0) {
        snprintf(err, (size_t)err_cap, "cannot read %s: %s", path, strerror(errno));
        goto cleanup;
    }
    if (fread(prefix, 1, BIN_PREFIX, sc->bin) != BIN_PREFIX || memcmp(prefix, BIN_MAGIC, 8) != 0) {
        snprintf(err, (size_t)err_cap, "%s: not a profiles file (it does not start with %s)", path, BIN_MAGIC);
        goto cleanup;
    }
    offset = le64(prefix + 8);
    if (offset <= BIN_PREFIX || offset > (uint64_t)size || offset % sizeof(double) != 0 || offset > (1u << 20)) {
        snprintf(err, (size_t)err_cap, "%s: its data offset %llu is not valid for a file of %ld bytes", path,
                 (unsigned long long)offset, size);
        goto cleanup;
    }
    header = malloc((size_t)(offset - BIN_PREFIX) + 1);
    if (header == NULL || fread(header, 1, (size_t)(offset - BIN_PREFIX), sc->bin) != (size_t)(offset - BIN_PREFIX)) {
        snprintf(err, (size_t)err_cap, "%s: cannot read its header", path);
        goto cleanup;
    }
    header[offset - BIN_PREFIX] = '\0';
    cursor = header;
    if (check_header(path, &cursor, err, err_cap) != 0) {
        goto cleanup;
    }
    if ((uint64_t)size - offset != (uint64_t)sc->n_rows * NBH_NCOLS * sizeof(double)) {
        snprintf(err, (size_t)err_cap,
                 "%s: %llu bytes of rows, expected %ld rows of %d doubles (from start %.17g to stop %.17g in %g s "
                 "steps)",
                 path, (unsigned long long)((uint64_t)size - offset), sc->n_rows, NBH_NCOLS, sc->start, sc->stop,
                 sc->step);
        goto cleanup;
    }
    sc->data_offset = offset;
    sc->cap = sc->n_rows < NBH_BLOCK_ROWS ? sc->n_rows : NBH_BLOCK_ROWS;
    sc->rows = malloc((size_t)sc->cap * NBH_NCOLS * sizeof(double));
    if (sc->rows == NULL) {
        snprintf(err, (size_t)err_cap, "out of memory for %ld profile rows of %s", sc->cap, path);
        goto cleanup;
    }
    /* Every row is checked now, so that a bad row fails the run before it
     * starts rather than months into it. */
    for (r = 0; r < sc->n_rows; r += sc->cap) {
        long n = sc->n_rows - r < sc->cap ? sc->n_rows - r : sc->cap, i;
        if (bin_read_block(sc, r, n, err, err_cap) != 0) {
            goto cleanup;
        }
        for (i = 0; i < n; i++) {
            if (check_row(path, "row", r + i + 1, r + i, sc->rows + (size_t)i * NBH_NCOLS, sc, err, err_cap) != 0) {
                goto cleanup;
            }
        }
    }
    rc = bin_read_block(sc, 0, sc->cap, err, err_cap);

cleanup:
    free(header);
    return rc;
}

const double *nbh_scenario_row(nbh_scenario *sc, long j, char *err, int err_cap)
{
    if (j < 0 || j >= sc->n_rows) {
        snprintf(err, (size_t)err_cap, "profile row %ld is outside the scenario's %ld rows", j + 1, sc->n_rows);
        return NULL;
    }
    if (j < sc->first || j >= sc->first + sc->count) {
        /* Runs move forward: the block starts at the row asked for. */
        long first = j, count = sc->n_rows - j < sc->cap ? sc->n_rows - j : sc->cap;
        if (sc->bin == NULL || bin_read_block(sc, first, count, err, err_cap) != 0) {
            return NULL;
        }
    }
    return sc->rows + (size_t)(j - sc->first) * NBH_NCOLS;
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

    snprintf(path, sizeof path, "%s/profiles.bin", dir);
    if (access(path, F_OK) == 0) {
        rc = bin_open(path, sc, err, err_cap);
        goto cleanup;
    }
    snprintf(path, sizeof path, "%s/profiles.csv", dir);
    snprintf(sc->path, sizeof sc->path, "%s", path);
    csv = read_text(path, err, err_cap);
    if (csv == NULL) {
        goto cleanup;
    }
    sc->rows = malloc((size_t)sc->n_rows * NBH_NCOLS * sizeof(double));
    if (sc->rows == NULL) {
        snprintf(err, (size_t)err_cap, "out of memory for %ld profile rows of %s", sc->n_rows, path);
        goto cleanup;
    }
    sc->first = 0;
    sc->count = sc->cap = sc->n_rows;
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
    if (sc->bin != NULL) {
        fclose(sc->bin);
        sc->bin = NULL;
    }
    free(sc->rows);
    sc->rows = NULL;
    sc->n_rows = sc->first = sc->count = sc->cap = 0;
}
