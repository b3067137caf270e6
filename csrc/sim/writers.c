/*
 * writers.c - result files of pyctrl-sim.
 *
 *  .csv  header "time,<name>,..." then one row per sample.
 *  .mat  the MATLAB v4 "Atrajectory 1.1 binTrans" layout that Dymola and
 *        OpenModelica write and DyMat/buildingspy/OMEdit read: Aclass,
 *        name, description, dataInfo, data_1 (time range + parameters) and
 *        data_2 (time series, one column of the stored matrix per time).
 *
 * Both are written to FILE.<pid>.tmp in the same folder, one write(2) per
 * row, so that the kernel holds every finished row even if the process
 * dies the next instant.  Closing finalises the temporary file (the .mat
 * header gets its column count and stop time, a partial last row is cut),
 * fsyncs it and renames it over FILE: FILE is always either the previous
 * result or a complete one of this run, never a half-written file, and a
 * run that fails to start leaves it alone.
 *
 * sim_output_recover() does the same finalisation on a temporary file
 * that a dead process left behind, from the file alone (it walks the v4
 * headers), with async-signal-safe calls only: pyctrl-sim's supervisor
 * calls it after a crash, and the second-signal handler on the way out.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
/* pread/pwrite/fsync/ftruncate are POSIX, not C99. */
#define _POSIX_C_SOURCE 200809L

#include "pyctrl_sim.h"

#include "sim_internal.h"

#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <signal.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

typedef enum { FMT_CSV, FMT_MAT } writer_format;

struct sim_writer {
    writer_format format;
    int fd;
    int ncols;
    char *path;      /* final name */
    char *tmp_path;  /* where it is written until close */
    char *line;      /* CSV: one formatted row */
    size_t line_cap;
    pid_t owner;     /* the run's process: a controller's fork child leaves the file alone */
};

/* The temporary file of the run in progress, for the second-signal
 * handler: fixed buffers, because a handler must not follow pointers
 * that the main thread may be freeing. */
static char active_tmp[PATH_MAX + 32];
static char active_final[PATH_MAX];
static volatile sig_atomic_t active;
static pid_t active_owner;

static int has_suffix(const char *s, const char *suffix)
{
    size_t n = strlen(s), m = strlen(suffix);
    return n >= m && strcmp(s + n - m, suffix) == 0;
}

int sim_output_tmp_path(const char *path, long pid, char *out, size_t cap)
{
    int n = snprintf(out, cap, "%s.%ld.tmp", path, pid);
    return n > 0 && (size_t)n < cap ? 0 : -1;
}

/* write(2) all of buf, through EINTR and short writes. */
static int write_all(int fd, const void *buf, size_t n)
{
    const char *p = buf;
    while (n > 0) {
        ssize_t k = write(fd, p, n);
        if (k < 0) {
            if (errno == EINTR) {
                continue;
            }
            return -1;
        }
        p += k;
        n -= (size_t)k;
    }
    return 0;
}

static int pread_all(int fd, void *buf, size_t n, off_t at)
{
    char *p = buf;
    while (n > 0) {
        ssize_t k = pread(fd, p, n, at);
        if (k < 0 && errno == EINTR) {
            continue;
        }
        if (k <= 0) {
            return -1;
        }
        p += k;
        n -= (size_t)k;
        at += k;
    }
    return 0;
}

static int pwrite_all(int fd, const void *buf, size_t n, off_t at)
{
    const char *p = buf;
    while (n > 0) {
        ssize_t k = pwrite(fd, p, n, at);
        if (k < 0 && errno == EINTR) {
            continue;
        }
        if (k <= 0) {
            return -1;
        }
        p += k;
        n -= (size_t)k;
        at += k;
    }
    return 0;
}

/* ---- MATLAB v4 header ---- */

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

/* Everything up to data_2's values, with data_2 holding 0 columns and
 * data_1's stop time = t0 until the file is finalised. */
static int mat_write_header(FILE *fp, int ncols, const char *const *names, const char *const *descriptions,
                            int nparams, const char *const *param_names, const char *const *param_descriptions,
                            const double *param_values, double t0)
{
    /* Aclass is stored column-major (not binTrans): 4 rows of 11 chars. */
    static const char aclass[4][12] = {"Atrajectory", "1.1        ", "           ", "binTrans   "};
    const int nvars = ncols + nparams; /* time, series..., parameters... */
    int i, j;

    mat_header(fp, MAT_TEXT, 4, 11, "Aclass");
    for (j = 0; j < 11; j++) {
        for (i = 0; i < 4; i++) {
            fputc(aclass[i][j], fp);
        }
    }
    mat_strings(fp, "name", nvars, names, ncols, param_names);
    mat_strings(fp, "description", nvars, descriptions, ncols, param_descriptions);

    /* dataInfo column per variable: {block, row in block (1-based),
     * interpolation 0 = linear, extrapolation -1 = undefined outside}.
     * Block 0 marks the abscissa (time, row 1 of both data blocks). */
    mat_header(fp, MAT_INT32, 4, nvars, "dataInfo");
    for (i = 0; i < nvars; i++) {
        int32_t info[4];
        if (i == 0) {
            info[0] = 0;
            info[1] = 1;
        } else if (i < ncols) {
            info[0] = 2;
            info[1] = i + 1;
        } else {
            info[0] = 1;
            info[1] = i - ncols + 2;
        }
        info[2] = 0;
        info[3] = i < ncols ? -1 : 0;
        fwrite(info, sizeof info[0], 4, fp);
    }

    /* data_1: rows = time + parameters, columns = {start, stop}. */
    mat_header(fp, MAT_DOUBLE, 1 + nparams, 2, "data_1");
    for (j = 0; j < 2; j++) {
        fwrite(&t0, sizeof(double), 1, fp);
        if (nparams > 0) {
            fwrite(param_values, sizeof(double), (size_t)nparams, fp);
        }
    }
    /* data_2: rows = time + series, one stored column per time point,
     * which is exactly a row-major result row: rows are appended as they
     * come and the column count is set when the file is finalised. */
    mat_header(fp, MAT_DOUBLE, ncols, 0, "data_2");
    return fflush(fp) != 0 || ferror(fp) ? -1 : 0;
}

/* Finalise a .mat temporary file: walk the six matrices, cut a partial
 * last time column, set data_2's column count and data_1's stop time.
 * Returns the number of rows, or -1. */
static long mat_finalise(int fd, off_t size, double *t_last)
{
    off_t at = 0, data1_values = -1, data1_rows = 0;
    int32_t h[5];
    int k;
    for (k = 0; k < 6; k++) {
        off_t header_at = at, elem;
        if (pread_all(fd, h, sizeof h, at) != 0 || h[1] < 0 || h[2] < 0 || h[4] <= 0 || h[4] > 64) {
            return -1;
        }
        at += (off_t)sizeof h + h[4];
        elem = h[0] == MAT_DOUBLE ? 8 : h[0] == MAT_INT32 ? 4 : 1;
        if (k == 4) {
            data1_values = at;
            data1_rows = h[1];
        }
        if (k == 5) {
            /* data_2: h[1] rows of doubles per time point. */
            off_t column = (off_t)h[1] * 8;
            long n;
            double t0, t1;
            if (h[1] <= 0 || data1_values < 0) {
                return -1;
            }
            n = (long)((size - at) / column);
            if (n > INT32_MAX) {
                return -1;
            }
            if (ftruncate(fd, at + (off_t)n * column) != 0) {
                return -1;
            }
            h[2] = (int32_t)n;
            if (pwrite_all(fd, h, sizeof h, header_at) != 0) {
                return -1;
            }
            /* data_1 = {t0, params..., t1, params...}: t1 = the last time,
             * or t0 when there is none. */
            if (pread_all(fd, &t0, sizeof t0, data1_values) != 0) {
                return -1;
            }
            t1 = t0;
            if (n > 0 && pread_all(fd, &t1, sizeof t1, at + (off_t)(n - 1) * column) != 0) {
                return -1;
            }
            if (pwrite_all(fd, &t1, sizeof t1, data1_values + data1_rows * (off_t)sizeof(double)) != 0) {
                return -1;
            }
            if (t_last != NULL) {
                *t_last = t1;
            }
            return n;
        }
        at += (off_t)h[1] * h[2] * elem;
        if (at > size) {
            return -1;
        }
    }
    return -1;
}

/* Finalise a CSV temporary file: cut a partial last line.  Returns the
 * number of data rows (lines after the header), or -1. */
static long csv_finalise(int fd, off_t size, double *t_last)
{
    char buf[4096];
    off_t end = size, at, last_nl = -1, prev_nl = -1;
    long lines = 0;
    /* The last newline, then the count of all of them. */
    for (at = size; at > 0 && last_nl < 0;) {
        size_t n = at >= (off_t)sizeof buf ? sizeof buf : (size_t)at;
        size_t i;
        at -= (off_t)n;
        if (pread_all(fd, buf, n, at) != 0) {
            return -1;
        }
        for (i = n; i > 0; i--) {
            if (buf[i - 1] == '\n') {
                last_nl = at + (off_t)i - 1;
                break;
            }
        }
    }
    if (last_nl < 0) {
        return -1; /* not even the header line */
    }
    end = last_nl + 1;
    if (end < size && ftruncate(fd, end) != 0) {
        return -1;
    }
    for (at = 0; at < end;) {
        size_t n = end - at >= (off_t)sizeof buf ? sizeof buf : (size_t)(end - at);
        size_t i;
        if (pread_all(fd, buf, n, at) != 0) {
            return -1;
        }
        for (i = 0; i < n; i++) {
            if (buf[i] == '\n') {
                if (at + (off_t)i < last_nl) {
                    prev_nl = at + (off_t)i;
                }
                lines++;
            }
        }
        at += (off_t)n;
    }
    if (t_last != NULL && lines > 1 && prev_nl >= 0) {
        /* The first field of the last line (not async-signal-safe:
         * only the supervisor asks for it). */
        size_t n = (size_t)(last_nl - prev_nl - 1);
        char field[64];
        if (n >= sizeof field) {
            n = sizeof field - 1;
        }
        if (pread_all(fd, field, n, prev_nl + 1) == 0) {
            field[n] = '\0';
            *t_last = strtod(field, NULL);
        }
    }
    return lines - 1;
}

long sim_output_recover(const char *tmp_path, const char *path, double *t_last)
{
    struct stat st;
    long rows;
    int fd = open(tmp_path, O_RDWR | O_CLOEXEC);
    if (fd < 0) {
        return -1;
    }
    if (fstat(fd, &st) != 0) {
        close(fd);
        return -1;
    }
    rows = has_suffix(path, ".mat") ? mat_finalise(fd, st.st_size, t_last) : csv_finalise(fd, st.st_size, t_last);
    if (rows < 0 || fsync(fd) != 0) {
        close(fd);
        return -1;
    }
    if (close(fd) != 0 || rename(tmp_path, path) != 0) {
        return -1;
    }
    return rows;
}

long pyctrl_sim_recover_output(const char *output, long pid, double *t_last)
{
    char tmp[PATH_MAX + 32];
    if (output == NULL || sim_output_tmp_path(output, pid, tmp, sizeof tmp) != 0) {
        return -1;
    }
    return sim_output_recover(tmp, output, t_last);
}

long sim_writer_emergency_close(void)
{
    long rows;
    if (!active || getpid() != active_owner) {
        return -1;
    }
    active = 0;
    rows = sim_output_recover(active_tmp, active_final, NULL);
    return rows;
}

const char *sim_writer_active_path(void)
{
    return active && getpid() == active_owner ? active_final : NULL;
}

/* The file is the parent's: a fork child must neither finish nor remove it. */
void sim_writer_after_fork(void)
{
    active = 0;
}

/* ---- the writer ---- */

static char *dup_string(const char *s)
{
    size_t n = strlen(s);
    char *d = malloc(n + 1);
    if (d != NULL) {
        memcpy(d, s, n + 1);
    }
    return d;
}

static void writer_free(sim_writer *w)
{
    free(w->path);
    free(w->tmp_path);
    free(w->line);
    free(w);
}

sim_writer *sim_writer_open(const char *path, int ncols, const char *const *names,
                            const char *const *descriptions, int nparams,
                            const char *const *param_names, const char *const *param_descriptions,
                            const double *param_values, double t0)
{
    sim_writer *w = calloc(1, sizeof *w);
    char tmp[PATH_MAX + 32], absolute[PATH_MAX];
    FILE *fp = NULL;
    int i;

    if (w == NULL) {
        sim_set_error("pyctrl-sim: out of memory opening output %s", path);
        return NULL;
    }
    w->fd = -1;
    w->ncols = ncols;
    w->owner = getpid();
    sim_fork_guard_arm();
    if (has_suffix(path, ".mat")) {
        w->format = FMT_MAT;
    } else if (has_suffix(path, ".csv")) {
        w->format = FMT_CSV;
    } else {
        sim_set_error("pyctrl-sim: --output %s: unknown format, use a .csv or .mat file name", path);
        goto fail;
    }
    /* Renamed at the end, when a controller may have changed directory (paths.c). */
    if (sim_absolute_path(path, absolute, sizeof absolute) != 0) {
        sim_set_error("pyctrl-sim: --output %s: %s", path,
                      errno == ENAMETOOLONG ? "the path is too long" : strerror(errno));
        goto fail;
    }
    if (strlen(absolute) >= sizeof active_final ||
        sim_output_tmp_path(absolute, (long)getpid(), tmp, sizeof tmp) != 0) {
        sim_set_error("pyctrl-sim: --output %s: the path is too long", path);
        goto fail;
    }
    w->path = dup_string(absolute);
    w->tmp_path = dup_string(tmp);
    /* %.17g of a double is at most 24 characters, plus the comma. */
    w->line_cap = (size_t)ncols * 26 + 2;
    w->line = malloc(w->line_cap);
    if (w->path == NULL || w->tmp_path == NULL || w->line == NULL) {
        sim_set_error("pyctrl-sim: out of memory opening output %s", path);
        goto fail;
    }
    w->fd = open(w->tmp_path, O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0666);
    if (w->fd < 0) {
        /* Named as given: the absolute name only says where the process started. */
        sim_set_error("pyctrl-sim: --output %s: cannot create %s.%ld.tmp: %s", path, path, (long)w->owner,
                      strerror(errno));
        goto fail;
    }
    /* The header through stdio on a duplicate, so that fclose leaves
     * w->fd open for the rows. */
    {
        int dup_fd = dup(w->fd);
        fp = dup_fd >= 0 ? fdopen(dup_fd, "wb") : NULL;
        if (fp == NULL) {
            if (dup_fd >= 0) {
                close(dup_fd);
            }
            sim_set_error("pyctrl-sim: --output %s: cannot write %s: %s", path, w->tmp_path, strerror(errno));
            goto fail;
        }
    }
    if (w->format == FMT_CSV) {
        fputs("time", fp);
        for (i = 1; i < ncols; i++) {
            fputc(',', fp);
            fputs(names[i], fp);
        }
        fputc('\n', fp);
    } else {
        mat_write_header(fp, ncols, names, descriptions, nparams, param_names, param_descriptions, param_values, t0);
    }
    if (fflush(fp) != 0 || ferror(fp)) {
        sim_set_error("pyctrl-sim: --output %s: write failed: %s", path, strerror(errno));
        fclose(fp);
        goto fail;
    }
    fclose(fp);
    memcpy(active_tmp, w->tmp_path, strlen(w->tmp_path) + 1);
    memcpy(active_final, w->path, strlen(w->path) + 1);
    active_owner = w->owner;
    active = 1;
    return w;

fail:
    if (w->fd >= 0) {
        close(w->fd);
        unlink(w->tmp_path);
    }
    writer_free(w);
    return NULL;
}

int sim_writer_row(sim_writer *w, const double *row)
{
    int i;
    size_t used = 0;
    if (w == NULL) {
        return 0;
    }
    if (w->format == FMT_MAT) {
        if (write_all(w->fd, row, sizeof(double) * (size_t)w->ncols) != 0) {
            sim_set_error("pyctrl-sim: writing %s failed: %s", w->tmp_path, strerror(errno));
            return -1;
        }
        return 0;
    }
    /* %.17g round-trips every double exactly: the CSV is a faithful copy. */
    for (i = 0; i < w->ncols; i++) {
        int n = snprintf(w->line + used, w->line_cap - used, i == 0 ? "%.17g" : ",%.17g", row[i]);
        if (n < 0 || (size_t)n >= w->line_cap - used) {
            sim_set_error("pyctrl-sim: formatting a row of %s failed", w->path);
            return -1;
        }
        used += (size_t)n;
    }
    w->line[used++] = '\n';
    if (write_all(w->fd, w->line, used) != 0) {
        sim_set_error("pyctrl-sim: writing %s failed: %s", w->tmp_path, strerror(errno));
        return -1;
    }
    return 0;
}

int sim_writer_close(sim_writer *w)
{
    int rc = 0;
    if (w == NULL) {
        return 0;
    }
    if (getpid() != w->owner) {
        writer_free(w);
        return 0;
    }
    /* From here the handler must not touch the file: it is ours again. */
    active = 0;
    if (close(w->fd) != 0) {
        sim_set_error("pyctrl-sim: closing %s failed: %s", w->tmp_path, strerror(errno));
        rc = -1;
    }
    if (rc == 0 && sim_output_recover(w->tmp_path, w->path, NULL) < 0) {
        sim_set_error("pyctrl-sim: finishing %s (renaming %s) failed: %s", w->path, w->tmp_path, strerror(errno));
        rc = -1;
    }
    if (rc != 0) {
        unlink(w->tmp_path);
    }
    writer_free(w);
    return rc;
}

void sim_writer_abort(sim_writer *w)
{
    if (w == NULL) {
        return;
    }
    if (getpid() != w->owner) {
        writer_free(w);
        return;
    }
    active = 0;
    close(w->fd);
    unlink(w->tmp_path);
    writer_free(w);
}
