/*
 * writers.c - result files of pyctrl-sim.
 *
 *  .csv  header "time,<name>,..." then one row per sample, flushed row by
 *        row so that an interrupted or failed run keeps every complete row.
 *  .mat  the MATLAB v4 "Atrajectory 1.1 binTrans" layout that Dymola and
 *        OpenModelica write and DyMat/buildingspy/OMEdit read: Aclass,
 *        name, description, dataInfo, data_1 (time range + parameters) and
 *        data_2 (time series, one column of the stored matrix per time).
 *        Written to FILE.tmp at the end, then renamed, so that FILE is
 *        never a half-written matrix.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "sim_internal.h"

#include <errno.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef enum { FMT_CSV, FMT_MAT } writer_format;

struct sim_writer {
    writer_format format;
    FILE *fp;
    int ncols;
    char *path;      /* final name */
    char *tmp_path;  /* .mat: where it is written first */
    /* .mat only: borrowed, must outlive the writer */
    const char *const *names;
    const char *const *descriptions;
    int nparams;
    const char *const *param_names;
    const char *const *param_descriptions;
    const double *param_values;
};

static int has_suffix(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcmp(s + n - m, suffix) == 0;
}

static char *dup_string(const char *s, const char *extra)
{
    size_t n = strlen(s), m = extra != NULL ? strlen(extra) : 0;
    char *d = malloc(n + m + 1);
    if (d != NULL) {
        memcpy(d, s, n);
        if (m > 0) {
            memcpy(d + n, extra, m);
        }
        d[n + m] = '\0';
    }
    return d;
}

sim_writer *sim_writer_open(const char *path, int ncols, const char *const *names,
                            const char *const *descriptions, int nparams,
                            const char *const *param_names, const char *const *param_descriptions,
                            const double *param_values)
{
    sim_writer *w = calloc(1, sizeof *w);
    int i;

    if (w == NULL) {
        sim_set_error("pyctrl-sim: out of memory opening output %s", path);
        return NULL;
    }
    w->ncols = ncols;
    w->names = names;
    w->descriptions = descriptions;
    w->nparams = nparams;
    w->param_names = param_names;
    w->param_descriptions = param_descriptions;
    w->param_values = param_values;
    if (has_suffix(path, ".mat")) {
        w->format = FMT_MAT;
    } else if (has_suffix(path, ".csv")) {
        w->format = FMT_CSV;
    } else {
        sim_set_error("pyctrl-sim: --output %s: unknown format, use a .csv or .mat file name", path);
        goto fail;
    }
    w->path = dup_string(path, NULL);
    w->tmp_path = dup_string(path, w->format == FMT_MAT ? ".tmp" : NULL);
    if (w->path == NULL || w->tmp_path == NULL) {
        sim_set_error("pyctrl-sim: out of memory opening output %s", path);
        goto fail;
    }
    w->fp = fopen(w->tmp_path, "wb");
    if (w->fp == NULL) {
        sim_set_error("pyctrl-sim: --output %s: cannot create %s: %s", path, w->tmp_path, strerror(errno));
        goto fail;
    }
    if (w->format == FMT_CSV) {
        fputs("time", w->fp);
        for (i = 1; i < ncols; i++) {
            fputc(',', w->fp);
            fputs(names[i], w->fp);
        }
        fputc('\n', w->fp);
        if (fflush(w->fp) != 0) {
            sim_set_error("pyctrl-sim: --output %s: write failed: %s", path, strerror(errno));
            goto fail;
        }
    }
    return w;

fail:
    if (w->fp != NULL) {
        fclose(w->fp);
        remove(w->tmp_path);
    }
    free(w->path);
    free(w->tmp_path);
    free(w);
    return NULL;
}

int sim_writer_row(sim_writer *w, const double *row)
{
    int i;
    if (w == NULL || w->format != FMT_CSV) {
        return 0;
    }
    /* %.17g round-trips every double exactly: the CSV is a faithful copy. */
    for (i = 0; i < w->ncols; i++) {
        fprintf(w->fp, i == 0 ? "%.17g" : ",%.17g", row[i]);
    }
    fputc('\n', w->fp);
    if (fflush(w->fp) != 0 || ferror(w->fp)) {
        sim_set_error("pyctrl-sim: writing %s failed: %s", w->path, strerror(errno));
        return -1;
    }
    return 0;
}

/* ---- MATLAB v4 ---- */

/* Header of one v4 matrix: type = M*1000 + O*100 + P*10 + T with M = 0
 * (little-endian IEEE), P = 0 double / 2 int32 / 5 uint8, T = 1 for text. */
static void mat_header(FILE *fp, int32_t type, int32_t mrows, int32_t ncols, const char *name)
{
    int32_t h[5];
    h[0] = type;
    h[1] = mrows;
    h[2] = ncols;
    h[3] = 0;
    h[4] = (int32_t)strlen(name) + 1;
    fwrite(h, sizeof h[0], 5, fp);
    fwrite(name, 1, strlen(name) + 1, fp);
}

#define MAT_DOUBLE 0
#define MAT_INT32 20
#define MAT_TEXT 51

/* A text matrix of n strings in the binTrans layout: mrows = longest
 * string, ncols = n, so each string is one stored column (contiguous). */
static void mat_strings(FILE *fp, const char *name, int n, const char *const *first, int nfirst,
                        const char *const *second)
{
    int i;
    size_t len, maxlen = 1;
    for (i = 0; i < n; i++) {
        const char *s = i < nfirst ? first[i] : second[i - nfirst];
        len = strlen(s != NULL ? s : "");
        if (len > maxlen) {
            maxlen = len;
        }
    }
    mat_header(fp, MAT_TEXT, (int32_t)maxlen, n, name);
    for (i = 0; i < n; i++) {
        const char *s = i < nfirst ? first[i] : second[i - nfirst];
        size_t k;
        if (s == NULL) {
            s = "";
        }
        len = strlen(s);
        fwrite(s, 1, len, fp);
        for (k = len; k < maxlen; k++) {
            fputc(' ', fp);
        }
    }
}

static int mat_write(sim_writer *w, const double *rows, int nrows)
{
    FILE *fp = w->fp;
    /* Aclass is stored column-major (not binTrans): 4 rows of 11 chars. */
    static const char aclass[4][12] = {"Atrajectory", "1.1        ", "           ", "binTrans   "};
    const int nvars = w->ncols + w->nparams; /* time, series..., parameters... */
    const double t0 = nrows > 0 ? rows[0] : 0.0;
    const double t1 = nrows > 0 ? rows[(size_t)(nrows - 1) * (size_t)w->ncols] : 0.0;
    int i, j;

    mat_header(fp, MAT_TEXT, 4, 11, "Aclass");
    for (j = 0; j < 11; j++) {
        for (i = 0; i < 4; i++) {
            fputc(aclass[i][j], fp);
        }
    }

    mat_strings(fp, "name", nvars, w->names, w->ncols, w->param_names);
    mat_strings(fp, "description", nvars, w->descriptions, w->ncols, w->param_descriptions);

    /* dataInfo column per variable: {block, row in block (1-based),
     * interpolation 0 = linear, extrapolation -1 = undefined outside}.
     * Block 0 marks the abscissa (time, row 1 of both data blocks). */
    mat_header(fp, MAT_INT32, 4, nvars, "dataInfo");
    for (i = 0; i < nvars; i++) {
        int32_t info[4];
        if (i == 0) {
            info[0] = 0;
            info[1] = 1;
        } else if (i < w->ncols) {
            info[0] = 2;
            info[1] = i + 1;
        } else {
            info[0] = 1;
            info[1] = i - w->ncols + 2;
        }
        info[2] = 0;
        info[3] = i < w->ncols ? -1 : 0;
        fwrite(info, sizeof info[0], 4, fp);
    }

    /* data_1: rows = time + parameters, columns = {start, stop}. */
    mat_header(fp, MAT_DOUBLE, 1 + w->nparams, 2, "data_1");
    for (j = 0; j < 2; j++) {
        fwrite(j == 0 ? &t0 : &t1, sizeof(double), 1, fp);
        if (w->nparams > 0) {
            fwrite(w->param_values, sizeof(double), (size_t)w->nparams, fp);
        }
    }

    /* data_2: rows = time + series, one stored column per time point,
     * which is exactly our row-major result buffer. */
    mat_header(fp, MAT_DOUBLE, w->ncols, nrows, "data_2");
    if (nrows > 0) {
        fwrite(rows, sizeof(double) * (size_t)w->ncols, (size_t)nrows, fp);
    }
    if (fflush(fp) != 0 || ferror(fp)) {
        sim_set_error("pyctrl-sim: writing %s failed: %s", w->tmp_path, strerror(errno));
        return -1;
    }
    return 0;
}

static void writer_free(sim_writer *w)
{
    free(w->path);
    free(w->tmp_path);
    free(w);
}

int sim_writer_close(sim_writer *w, const double *rows, int nrows)
{
    int rc = 0;
    if (w == NULL) {
        return 0;
    }
    if (w->format == FMT_MAT) {
        rc = mat_write(w, rows, nrows);
    }
    if (fclose(w->fp) != 0 && rc == 0) {
        sim_set_error("pyctrl-sim: closing %s failed: %s", w->tmp_path, strerror(errno));
        rc = -1;
    }
    if (w->format == FMT_MAT) {
        if (rc == 0 && rename(w->tmp_path, w->path) != 0) {
            sim_set_error("pyctrl-sim: renaming %s to %s failed: %s", w->tmp_path, w->path, strerror(errno));
            rc = -1;
        }
        if (rc != 0) {
            remove(w->tmp_path);
        }
    }
    writer_free(w);
    return rc;
}

void sim_writer_abort(sim_writer *w)
{
    if (w == NULL) {
        return;
    }
    fclose(w->fp);
    if (w->format == FMT_MAT) {
        remove(w->tmp_path);
    }
    writer_free(w);
}
