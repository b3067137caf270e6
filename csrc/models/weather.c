/*
 * weather.c - readers for EPW and TMY3 .mos weather files, the analytic
 * default weather, interpolation in time, solar position and irradiance on
 * tilted surfaces (see weather.h for the time conventions).
 *
 * SPDX-License-Identifier: BSD-3-Clause
 *
 * File formats (facts from their specifications):
 *  - EPW (EnergyPlus Auxiliary Programs, "Weather Converter"): 8 header
 *    lines, the first "LOCATION,city,state,country,source,WMO,latitude,
 *    longitude,time zone,elevation"; then one comma-separated row per hour:
 *    year, month, day, hour (1-24, the hour ending then), minute, flags,
 *    dry bulb (field 7, degC), ..., global horizontal (14), direct normal
 *    (15), diffuse horizontal (16) radiation in Wh/m2 over the hour.
 *    9999 (radiation) and 99.9 (temperature) mean "missing".
 *  - TMY3 .mos (Modelica Buildings / IDEAS, a Modelica table file):
 *    "#1", "double tab1(rows,cols)", comment lines starting with '#' (the
 *    "#LOCATION,..." line copies the EPW one), then rows of numbers: column
 *    1 time in s, 2 dry bulb, 9 global, 10 direct normal, 11 diffuse
 *    horizontal radiation.
 *
 * Solar position: declination and equation of time by Spencer's Fourier
 * series (J.W. Spencer 1971, as given in Duffie & Beckman), hour angle from
 * local standard time, longitude and time zone.  Accurate to a few tenths
 * of a degree, ample for building loads.
 */
#include "weather.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define PI 3.14159265358979323846
#define DEG (PI / 180.0)
#define SECONDS_PER_DAY 86400.0
#define SECONDS_PER_YEAR (365.0 * SECONDS_PER_DAY)
#define SOLAR_CONSTANT 1367.0 /* W/m2 */

/* Fields per EPW data row in the specification; more are tolerated. */
#define EPW_MIN_FIELDS 16
#define EPW_HEADER_LINES 8

static void say(char *err, int cap, const char *fmt, ...)
{
    va_list ap;
    if (err == NULL || cap <= 0) {
        return;
    }
    va_start(ap, fmt);
    vsnprintf(err, (size_t)cap, fmt, ap);
    va_end(ap);
}

/* The whole file as a NUL-terminated string; NULL with a message if not readable. */
static char *slurp(const char *path, char *err, int cap)
{
    FILE *f = fopen(path, "rb");
    char *buf = NULL;
    long size;
    if (f == NULL) {
        say(err, cap, "weather file %s: cannot open: %s", path, strerror(errno));
        return NULL;
    }
    if (fseek(f, 0, SEEK_END) != 0 || (size = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0) {
        say(err, cap, "weather file %s: cannot determine its size", path);
        goto cleanup;
    }
    buf = malloc((size_t)size + 1);
    if (buf == NULL) {
        say(err, cap, "weather file %s: out of memory for %ld bytes", path, size);
        goto cleanup;
    }
    if (fread(buf, 1, (size_t)size, f) != (size_t)size) {
        say(err, cap, "weather file %s: read error", path);
        free(buf);
        buf = NULL;
        goto cleanup;
    }
    buf[size] = '\0';
cleanup:
    fclose(f);
    return buf;
}

/* Cut the next line out of *cursor (in place); NULL at the end. */
static char *next_line(char **cursor)
{
    char *start = *cursor, *end;
    if (start == NULL || *start == '\0') {
        return NULL;
    }
    end = strchr(start, '\n');
    if (end != NULL) {
        *end = '\0';
        *cursor = end + 1;
        if (end > start && end[-1] == '\r') {
            end[-1] = '\0';
        }
    } else {
        *cursor = start + strlen(start);
    }
    return start;
}

/* Split line at sep (in place) into at most max fields; returns the count. */
static int split(char *line, char sep, char **fields, int max)
{
    int n = 0;
    char *p = line;
    while (n < max) {
        char *q = strchr(p, sep);
        fields[n++] = p;
        if (q == NULL) {
            break;
        }
        *q = '\0';
        p = q + 1;
    }
    return n;
}

/* A whole field as a number (surrounding blanks allowed). */
static int parse_number(const char *text, double *value)
{
    char *end;
    errno = 0;
    *value = strtod(text, &end);
    if (end == text || errno != 0 || !isfinite(*value)) {
        return -1;
    }
    while (isspace((unsigned char)*end)) {
        end++;
    }
    return *end == '\0' ? 0 : -1;
}

static int alloc_table(pyctrl_weather *w, int n, const char *path, char *err, int cap)
{
    double *block = malloc(4 * (size_t)n * sizeof *block);
    if (block == NULL) {
        say(err, cap, "weather file %s: out of memory for %d rows", path, n);
        return -1;
    }
    w->n = n;
    w->T_dry = block;
    w->ghi = block + n;
    w->dni = block + 2 * (size_t)n;
    w->dhi = block + 3 * (size_t)n;
    return 0;
}

/* "LOCATION,city,state,country,source,WMO,lat,lon,tz,elev" (EPW, and after '#' in .mos). */
static int parse_location(char *line, pyctrl_weather *w, const char *path, int line_no, char *err, int cap)
{
    static const char *const names[] = {"latitude", "longitude", "time zone"};
    char *fields[12];
    double v[3];
    int n = split(line, ',', fields, 12), i;
    if (n < 9) {
        say(err, cap, "weather file %s line %d: LOCATION has %d fields, expected at least 9", path, line_no, n);
        return -1;
    }
    for (i = 0; i < 3; i++) {
        if (parse_number(fields[6 + i], &v[i]) != 0) {
            say(err, cap, "weather file %s line %d: LOCATION field %d (%s) is not a number: \"%s\"", path, line_no,
                7 + i, names[i], fields[6 + i]);
            return -1;
        }
    }
    if (fabs(v[0]) > 90.0 || fabs(v[1]) > 180.0 || fabs(v[2]) > 14.0) {
        say(err, cap, "weather file %s line %d: LOCATION latitude %g, longitude %g or time zone %g out of range",
            path, line_no, v[0], v[1], v[2]);
        return -1;
    }
    w->latitude = v[0];
    w->longitude = v[1];
    w->time_zone = v[2];
    return 0;
}

/* Day of year (1..365) of a month and day in a year without February 29. */
static int day_of_year(int month, int day)
{
    static const int before[12] = {0, 31, 59, 90, 120, 151, 181, 212, 243, 273, 304, 334};
    return before[month - 1] + day;
}

/* EPW's missing-value markers, all nines (99.9 temperatures, 9999
 * radiation, ...): named as such, since a user reading "outside the range"
 * would look for a typo rather than a gap.  pyctrl/weather.py keeps the same
 * list and messages. */
static int is_marker(double v)
{
    static const double markers[] = {99.9, 999.0, 999.9, 9999.0, 99999.0, 999999.0, 9999999.0, 99999999.0,
                                     999999999.0};
    size_t i;
    for (i = 0; i < sizeof markers / sizeof markers[0]; i++) {
        if (fabs(v - markers[i]) <= 1e-9 * markers[i]) {
            return 1;
        }
    }
    return 0;
}

static const char *not_finite_name(double v)
{
    return isnan(v) ? "NaN" : (v > 0 ? "infinity" : "-infinity");
}

/* Check a value against its physical range; message names the field. */
static int check_range(double v, double lo, double hi, const char *what, const char *path, int line_no, int field,
                       char *err, int cap)
{
    if (v >= lo && v <= hi) {
        return 0;
    }
    if (!isfinite(v)) {
        say(err, cap, "weather file %s line %d, field %d (%s): %s is not a value", path, line_no, field, what,
            not_finite_name(v));
    } else if (is_marker(v)) {
        say(err, cap,
            "weather file %s line %d: field %d (%s) = %g is a missing-value marker, not data (valid range [%g, %g]); "
            "fill the gap or use a complete file",
            path, line_no, field, what, v, lo, hi);
    } else {
        say(err, cap, "weather file %s line %d: field %d (%s) = %g is outside [%g, %g]", path, line_no, field, what,
            v, lo, hi);
    }
    return -1;
}

/* Rows must be evenly spaced: t_k = t_0 + k*dt within 1 % of dt (.mos
 * times are often printed with 6 significant digits). */
static int check_spacing(const double *t, int n, const int *line_of, const char *path, double *dt, char *err,
                         int cap)
{
    int k;
    if (n < 2) {
        say(err, cap, "weather file %s: %d data rows, need at least 2", path, n);
        return -1;
    }
    *dt = (t[n - 1] - t[0]) / (double)(n - 1);
    if (!(*dt > 0.0)) {
        say(err, cap, "weather file %s: times do not increase (first %g s, last %g s)", path, t[0], t[n - 1]);
        return -1;
    }
    for (k = 0; k < n; k++) {
        if (fabs(t[k] - (t[0] + (double)k * *dt)) > 0.01 * *dt) {
            say(err, cap, "weather file %s line %d: time %.10g s breaks the regular step of %g s (expected %.10g s)",
                path, line_of[k], t[k], *dt, t[0] + (double)k * *dt);
            return -1;
        }
    }
    /* Snap to whole seconds when the spacing is one: hourly data printed
     * as 3.15252E7 must give exactly 3600. */
    if (fabs(*dt - floor(*dt + 0.5)) < 1e-3) {
        *dt = floor(*dt + 0.5);
    }
    return 0;
}

/* A one-row dry-bulb spike (see PYCTRL_WEATHER_SPIKE_K in weather.h): rows
 * 1..n-2 against both neighbours, the first and last only as neighbours. */
static int check_spikes(const double *T, int n, const int *line_of, int field, const char *path, char *err, int cap)
{
    int k;
    for (k = 1; k + 1 < n; k++) {
        const double before = T[k] - T[k - 1], after = T[k] - T[k + 1];
        const int up = before > PYCTRL_WEATHER_SPIKE_K && after > PYCTRL_WEATHER_SPIKE_K;
        if (up || (before < -PYCTRL_WEATHER_SPIKE_K && after < -PYCTRL_WEATHER_SPIKE_K)) {
            const char *way = up ? "above" : "below";
            /* Same words and number formats as pyctrl/weather.py's _check_spikes. */
            say(err, cap,
                "weather file %s line %d: field %d (dry bulb temperature) = %g degC is a one-hour spike, %.1f K %s "
                "the row before (%g degC, line %d) and %.1f K %s the row after (%g degC, line %d); no station "
                "records more than %g K out and back between neighbouring hours: fix the row",
                path, line_of[k], field, T[k], fabs(before), way, T[k - 1], line_of[k - 1], fabs(after), way,
                T[k + 1], line_of[k + 1], PYCTRL_WEATHER_SPIKE_K);
            return -1;
        }
    }
    return 0;
}

/* An hourly mean irradiance at or above PYCTRL_WEATHER_IRRADIANCE_LIMIT. */
static int check_irradiance(const double *v, int n, const int *line_of, int field, const char *what,
                            const char *path, char *err, int cap)
{
    int k;
    for (k = 0; k < n; k++) {
        if (v[k] >= PYCTRL_WEATHER_IRRADIANCE_LIMIT) {
            say(err, cap,
                "weather file %s line %d: field %d (%s) = %g W/m2 is not below %.0f W/m2, the irradiance above the "
                "atmosphere at perihelion (solar constant %g W/m2 / 0.983^2), which no hourly mean at the ground "
                "reaches",
                path, line_of[k], field, what, v[k], PYCTRL_WEATHER_IRRADIANCE_LIMIT, PYCTRL_WEATHER_SOLAR_CONSTANT);
            return -1;
        }
    }
    return 0;
}

/* The checks the per-value range checks cannot make, in pyctrl/weather.py's
 * order (spikes, GHI, DNI) so both readers name the same first fault; after
 * check_spacing, on the table as read.  fields: the 1-based field or column
 * of dry bulb, GHI and DNI. */
static int check_plausible(const double *t, const pyctrl_weather *w, int n, const int *line_of, const int fields[3],
                           const char *path, char *err, int cap)
{
    /* The step as Python computes it (not check_spacing's snapped one), so
     * a table just under an hour is judged alike; n >= 2 here. */
    const double step = (t[n - 1] - t[0]) / (double)(n - 1);
    if (check_spikes(w->T_dry, n, line_of, fields[0], path, err, cap) != 0) {
        return -1;
    }
    if (step < 3600.0 - 1e-6) {
        return 0;
    }
    if (check_irradiance(w->ghi, n, line_of, fields[1], "global horizontal radiation", path, err, cap) != 0 ||
        check_irradiance(w->dni, n, line_of, fields[2], "direct normal radiation", path, err, cap) != 0) {
        return -1;
    }
    return 0;
}

static int read_epw(char *text, const char *path, pyctrl_weather *w, char *err, int cap)
{
    char *cursor = text, *line, *fields[64];
    double *times = NULL;
    int *line_of = NULL;
    int line_no = 0, n_rows = 0, capacity = 0, rc = -1, have_location = 0;

    /* Count data lines first so the table is allocated once. */
    {
        const char *c;
        int lines = 0;
        for (c = text; *c; c++) {
            lines += *c == '\n';
        }
        capacity = lines + 1;
    }
    if (alloc_table(w, capacity, path, err, cap) != 0) {
        return -1;
    }
    times = malloc((size_t)capacity * sizeof *times);
    line_of = malloc((size_t)capacity * sizeof *line_of);
    if (times == NULL || line_of == NULL) {
        say(err, cap, "weather file %s: out of memory", path);
        goto cleanup;
    }
    while ((line = next_line(&cursor)) != NULL) {
        int nf, month, day, hour, minute;
        double v[5], T, ghi, dni, dhi;
        line_no++;
        if (line_no <= EPW_HEADER_LINES) {
            if (line_no == 1) {
                if (strncmp(line, "LOCATION,", 9) != 0) {
                    say(err, cap, "weather file %s line 1: an EPW file starts with LOCATION, got \"%.40s\"", path,
                        line);
                    goto cleanup;
                }
                if (parse_location(line, w, path, line_no, err, cap) != 0) {
                    goto cleanup;
                }
                have_location = 1;
            }
            continue;
        }
        if (line[0] == '\0') {
            continue;
        }
        nf = split(line, ',', fields, 64);
        if (nf < EPW_MIN_FIELDS) {
            say(err, cap, "weather file %s line %d: %d fields, an EPW data row has at least %d", path, line_no, nf,
                EPW_MIN_FIELDS);
            goto cleanup;
        }
        {
            static const int idx[5] = {1, 2, 3, 4, 0};
            static const char *const what[5] = {"month", "day", "hour", "minute", "year"};
            int i;
            for (i = 0; i < 5; i++) {
                if (parse_number(fields[idx[i]], &v[i]) != 0) {
                    say(err, cap, "weather file %s line %d: field %d (%s) is not a number: \"%s\"", path, line_no,
                        idx[i] + 1, what[i], fields[idx[i]]);
                    goto cleanup;
                }
            }
        }
        month = (int)v[0];
        day = (int)v[1];
        hour = (int)v[2];
        minute = (int)v[3];
        if (month < 1 || month > 12 || day < 1 || day > 31 || hour < 1 || hour > 24 || minute < 0 || minute > 60) {
            say(err, cap, "weather file %s line %d: date %d/%d hour %d minute %d is not valid", path, line_no, month,
                day, hour, minute);
            goto cleanup;
        }
        if (month == 2 && day == 29) {
            say(err, cap,
                "weather file %s line %d: February 29 found; a typical year has 365 days (drop the leap day)",
                path, line_no);
            goto cleanup;
        }
        {
            static const int idx[4] = {6, 13, 14, 15};
            static const char *const what[4] = {"dry bulb temperature", "global horizontal radiation",
                                                 "direct normal radiation", "diffuse horizontal radiation"};
            double *dst[4];
            int i;
            dst[0] = &T;
            dst[1] = &ghi;
            dst[2] = &dni;
            dst[3] = &dhi;
            for (i = 0; i < 4; i++) {
                if (parse_number(fields[idx[i]], dst[i]) != 0) {
                    /* parse_number refuses NaN and infinity too: say which it was. */
                    double raw = strtod(fields[idx[i]], NULL);
                    if (!isfinite(raw)) {
                        say(err, cap, "weather file %s line %d, field %d (%s): %s is not a value", path, line_no,
                            idx[i] + 1, what[i], not_finite_name(raw));
                    } else {
                        say(err, cap, "weather file %s line %d: field %d (%s) is not a number: \"%.20s\"", path,
                            line_no, idx[i] + 1, what[i], fields[idx[i]]);
                    }
                    goto cleanup;
                }
            }
        }
        if (check_range(T, -70.0, 70.0, "dry bulb temperature", path, line_no, 7, err, cap) != 0 ||
            check_range(ghi, 0.0, 1500.0, "global horizontal radiation", path, line_no, 14, err, cap) != 0 ||
            check_range(dni, 0.0, 1500.0, "direct normal radiation", path, line_no, 15, err, cap) != 0 ||
            check_range(dhi, 0.0, 1000.0, "diffuse horizontal radiation", path, line_no, 16, err, cap) != 0) {
            goto cleanup;
        }
        /* Minute 0 or 60 is "the hour ending at `hour`"; 1..59 is sub-hourly. */
        times[n_rows] = (day_of_year(month, day) - 1) * SECONDS_PER_DAY + (hour - 1) * 3600.0 +
                        ((minute == 0 || minute == 60) ? 3600.0 : minute * 60.0);
        line_of[n_rows] = line_no;
        w->T_dry[n_rows] = T;
        /* Wh/m2 over an hour is the mean W/m2 of that hour. */
        w->ghi[n_rows] = ghi;
        w->dni[n_rows] = dni;
        w->dhi[n_rows] = dhi;
        n_rows++;
    }
    if (!have_location) {
        say(err, cap, "weather file %s: no LOCATION line", path);
        goto cleanup;
    }
    if (check_spacing(times, n_rows, line_of, path, &w->dt, err, cap) != 0) {
        goto cleanup;
    }
    {
        static const int columns[3] = {7, 14, 15};
        if (check_plausible(times, w, n_rows, line_of, columns, path, err, cap) != 0) {
            goto cleanup;
        }
    }
    /* Sub-hourly radiation is still a total per interval: the values are
     * means in W/m2 only for hourly rows, so refuse other steps. */
    if (w->dt != 3600.0) {
        say(err, cap, "weather file %s: EPW rows %g s apart; only hourly EPW files are supported", path, w->dt);
        goto cleanup;
    }
    w->n = n_rows;
    w->t0 = times[0];
    rc = 0;
cleanup:
    free(times);
    free(line_of);
    if (rc != 0) {
        pyctrl_weather_clear(w);
    }
    return rc;
}

static int read_mos(char *text, const char *path, pyctrl_weather *w, char *err, int cap)
{
    /* 1-based columns of the TMY3 table (Buildings' ReaderTMY3). */
    static const int col[5] = {1, 2, 9, 10, 11};
    static const char *const what[5] = {"time", "dry bulb temperature", "global horizontal radiation",
                                        "direct normal radiation", "diffuse horizontal radiation"};
    char *cursor = text, *line;
    double *times = NULL;
    int *line_of = NULL;
    int line_no = 0, rows = -1, cols = -1, n_rows = 0, rc = -1, have_location = 0;

    while ((line = next_line(&cursor)) != NULL) {
        char *p = line, *end;
        double v[32];
        int nv = 0, i;
        line_no++;
        while (isspace((unsigned char)*p)) {
            p++;
        }
        if (*p == '\0') {
            continue;
        }
        if (*p == '#') {
            if (strncmp(p, "#LOCATION,", 10) == 0) {
                if (parse_location(p + 1, w, path, line_no, err, cap) != 0) {
                    goto cleanup;
                }
                have_location = 1;
            }
            continue;
        }
        if (rows < 0) {
            /* The table declaration, e.g. "double tab1(8760,30)". */
            char *paren = strchr(p, '(');
            if (strncmp(p, "double", 6) != 0 || paren == NULL || sscanf(paren, "(%d,%d)", &rows, &cols) != 2 ||
                rows < 2 || cols < 11) {
                say(err, cap,
                    "weather file %s line %d: expected a table declaration like \"double tab1(8760,30)\" with at "
                    "least 11 columns, got \"%.40s\"",
                    path, line_no, p);
                goto cleanup;
            }
            if (alloc_table(w, rows, path, err, cap) != 0) {
                goto cleanup;
            }
            times = malloc((size_t)rows * sizeof *times);
            line_of = malloc((size_t)rows * sizeof *line_of);
            if (times == NULL || line_of == NULL) {
                say(err, cap, "weather file %s: out of memory", path);
                goto cleanup;
            }
            continue;
        }
        if (n_rows >= rows) {
            say(err, cap, "weather file %s line %d: more data rows than the %d declared", path, line_no, rows);
            goto cleanup;
        }
        /* Numbers separated by blanks, tabs or commas. */
        while (*p != '\0' && nv < 32) {
            while (isspace((unsigned char)*p) || *p == ',') {
                p++;
            }
            if (*p == '\0') {
                break;
            }
            errno = 0;
            v[nv] = strtod(p, &end);
            if (end != p && !isfinite(v[nv])) {
                /* strtod reads "nan" and "inf": in a table they are not data, in any column. */
                say(err, cap, "weather file %s line %d, field %d: %s is not a value", path, line_no, nv + 1,
                    not_finite_name(v[nv]));
                goto cleanup;
            }
            if (end == p || errno != 0) {
                say(err, cap, "weather file %s line %d: field %d is not a number: \"%.20s\"", path, line_no, nv + 1,
                    p);
                goto cleanup;
            }
            nv++;
            p = end;
        }
        if (nv < 11) {
            say(err, cap, "weather file %s line %d: %d fields, a TMY3 row needs at least 11 (declared %d)", path,
                line_no, nv, cols);
            goto cleanup;
        }
        for (i = 1; i < 5; i++) {
            const double lo = i == 1 ? -70.0 : 0.0, hi = i == 1 ? 70.0 : 1500.0;
            if (check_range(v[col[i] - 1], lo, hi, what[i], path, line_no, col[i], err, cap) != 0) {
                goto cleanup;
            }
        }
        times[n_rows] = v[0];
        line_of[n_rows] = line_no;
        w->T_dry[n_rows] = v[1];
        w->ghi[n_rows] = v[8];
        w->dni[n_rows] = v[9];
        w->dhi[n_rows] = v[10];
        n_rows++;
    }
    if (rows < 0) {
        say(err, cap, "weather file %s: no table declaration (\"double tab1(rows,cols)\")", path);
        goto cleanup;
    }
    if (n_rows != rows) {
        say(err, cap, "weather file %s: %d data rows, the declaration says %d", path, n_rows, rows);
        goto cleanup;
    }
    if (!have_location) {
        say(err, cap, "weather file %s: no \"#LOCATION,...\" header line (latitude, longitude, time zone)", path);
        goto cleanup;
    }
    if (check_spacing(times, n_rows, line_of, path, &w->dt, err, cap) != 0) {
        goto cleanup;
    }
    {
        const int columns[3] = {col[1], col[2], col[3]};
        if (check_plausible(times, w, n_rows, line_of, columns, path, err, cap) != 0) {
            goto cleanup;
        }
    }
    w->t0 = times[0];
    rc = 0;
cleanup:
    free(times);
    free(line_of);
    if (rc != 0) {
        pyctrl_weather_clear(w);
    }
    return rc;
}

int pyctrl_weather_read(const char *path, pyctrl_weather *w, char *err, int err_cap)
{
    char *text;
    size_t len;
    int rc;
    memset(w, 0, sizeof *w);
    if (path == NULL || path[0] == '\0') {
        say(err, err_cap, "weather file: no path given");
        return -1;
    }
    text = slurp(path, err, err_cap);
    if (text == NULL) {
        return -1;
    }
    len = strlen(path);
    if ((len >= 4 && strcmp(path + len - 4, ".epw") == 0) || strncmp(text, "LOCATION,", 9) == 0) {
        rc = read_epw(text, path, w, err, err_cap);
    } else if ((len >= 4 && strcmp(path + len - 4, ".mos") == 0) || strncmp(text, "#1", 2) == 0) {
        rc = read_mos(text, path, w, err, err_cap);
    } else {
        say(err, err_cap, "weather file %s: neither EPW (.epw, starts with LOCATION) nor TMY3 .mos (starts with #1)",
            path);
        rc = -1;
    }
    free(text);
    return rc;
}

void pyctrl_weather_set_analytic(pyctrl_weather *w, double latitude, double longitude, double time_zone,
                                 const pyctrl_weather_analytic *a)
{
    memset(w, 0, sizeof *w);
    w->latitude = latitude;
    w->longitude = longitude;
    w->time_zone = time_zone;
    w->analytic = *a;
}

void pyctrl_weather_clear(pyctrl_weather *w)
{
    if (w == NULL) {
        return;
    }
    free(w->T_dry); /* the one block holding all four columns */
    memset(w, 0, sizeof *w);
}

/* Linear interpolation in a periodic table at time t. */
static double table_at(const pyctrl_weather *w, const double *col, double t)
{
    const double period = (double)w->n * w->dt;
    double s = fmod(t - w->t0, period), pos, frac;
    int k, k1;
    if (s < 0.0) {
        s += period;
    }
    pos = s / w->dt;
    k = (int)floor(pos);
    if (k >= w->n) { /* s == period after rounding */
        k = w->n - 1;
    }
    frac = pos - (double)k;
    k1 = k + 1 < w->n ? k + 1 : 0;
    return col[k] + frac * (col[k1] - col[k]);
}

/* The analytic default: a seasonal and daily sine for temperature, and a
 * clear-sky beam (Meinel: I0 * 0.7^(AM^0.678), air mass by Kasten and
 * Young) of which a fraction `clearness` gets through; clear-sky diffuse
 * is a tenth of the beam, and half of the beam the clouds remove arrives
 * as extra diffuse.  Deliberately simple: runs without any file. */
static void analytic_at(const pyctrl_weather *w, double t, pyctrl_weather_point *out)
{
    const pyctrl_weather_analytic *a = &w->analytic;
    const double jan15 = 14.5 * SECONDS_PER_DAY, three_pm = 15.0 * 3600.0;
    pyctrl_sun sun;
    out->T_dry = a->T_mean - a->T_year_amp * cos(2.0 * PI * (t - jan15) / SECONDS_PER_YEAR) +
                 a->T_day_amp * cos(2.0 * PI * (t - three_pm) / SECONDS_PER_DAY);
    pyctrl_sun_position(w->latitude, w->longitude, w->time_zone, t, &sun);
    if (sun.up <= 0.0) {
        out->ghi = out->dni = out->dhi = 0.0;
        return;
    }
    {
        const double zenith_deg = acos(sun.up) / DEG;
        const double air_mass = 1.0 / (sun.up + 0.50572 * pow(96.07995 - zenith_deg, -1.6364));
        const double doy = fmod(t / SECONDS_PER_DAY, 365.0);
        const double i0 = SOLAR_CONSTANT * (1.0 + 0.033 * cos(2.0 * PI * doy / 365.0));
        const double beam_clear = i0 * pow(0.7, pow(air_mass, 0.678));
        const double k = a->clearness < 0.0 ? 0.0 : (a->clearness > 1.0 ? 1.0 : a->clearness);
        out->dni = k * beam_clear;
        out->dhi = 0.1 * beam_clear + 0.5 * (1.0 - k) * beam_clear * sun.up;
        out->ghi = out->dni * sun.up + out->dhi;
    }
}

void pyctrl_weather_at(const pyctrl_weather *w, double t, pyctrl_weather_point *out)
{
    double t_rad;
    if (w->n == 0) {
        analytic_at(w, t, out);
        return;
    }
    t_rad = t + 0.5 * w->dt; /* radiation rows sit at the middle of their step */
    out->T_dry = table_at(w, w->T_dry, t);
    out->ghi = table_at(w, w->ghi, t_rad);
    out->dni = table_at(w, w->dni, t_rad);
    out->dhi = table_at(w, w->dhi, t_rad);
}

void pyctrl_sun_position(double latitude, double longitude, double time_zone, double t, pyctrl_sun *sun)
{
    const double b = 2.0 * PI * fmod(t / SECONDS_PER_DAY, 365.0) / 365.0;
    const double decl = 0.006918 - 0.399912 * cos(b) + 0.070257 * sin(b) - 0.006758 * cos(2.0 * b) +
                        0.000907 * sin(2.0 * b) - 0.002697 * cos(3.0 * b) + 0.00148 * sin(3.0 * b);
    const double eot_min = 229.18 * (0.000075 + 0.001868 * cos(b) - 0.032077 * sin(b) - 0.014615 * cos(2.0 * b) -
                                     0.040849 * sin(2.0 * b));
    /* Solar time: 4 minutes per degree east of the zone's meridian. */
    const double solar = t + 240.0 * (longitude - 15.0 * time_zone) + 60.0 * eot_min;
    const double hour_angle = 2.0 * PI * (fmod(solar, SECONDS_PER_DAY) / SECONDS_PER_DAY - 0.5);
    const double phi = latitude * DEG;
    sun->up = sin(phi) * sin(decl) + cos(phi) * cos(decl) * cos(hour_angle);
    sun->east = -cos(decl) * sin(hour_angle);
    sun->north = cos(phi) * sin(decl) - sin(phi) * cos(decl) * cos(hour_angle);
}

double pyctrl_surface_irradiance(const pyctrl_sun *sun, const pyctrl_weather_point *wp, double tilt_deg,
                                 double azimuth_deg, double albedo)
{
    const double tilt = tilt_deg * DEG, az = azimuth_deg * DEG;
    /* Outward normal: azimuth from south towards west. */
    const double n_east = -sin(tilt) * sin(az), n_north = -sin(tilt) * cos(az), n_up = cos(tilt);
    const double cos_inc = sun->east * n_east + sun->north * n_north + sun->up * n_up;
    const double beam = (sun->up > 0.0 && cos_inc > 0.0) ? wp->dni * cos_inc : 0.0;
    return beam + wp->dhi * 0.5 * (1.0 + cos(tilt)) + albedo * wp->ghi * 0.5 * (1.0 - cos(tilt));
}
