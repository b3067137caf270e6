/*
 * state_file.c - reads and writes the pyctrl-sim state file (format in
 * state_file.h), so that a chain of one-step pyctrl-sim processes continues
 * one trajectory (the paper's dymosim coupling, benchmark method 5).
 *
 * Models with discrete state (update() != NULL) are refused.  The hook
 * proposed for them, to be added at the end of pyctrl_model when the first
 * such model needs a restart (the neighbourhood's inverter timers):
 *
 *     int n_discrete;                                  names of the values
 *     const char *const *discrete_names;
 *     int (*save_discrete)(const void *data, double *values);
 *     int (*restore_discrete)(void *data, const double *values);
 *
 * written here as "discrete.<name> = value" lines and restored after
 * setup(); run.c would then skip the update() it makes at the start time,
 * since the process that wrote the file already made it there.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "state_file.h"

#include "sim_internal.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define LINE_CAP 4096

int sim_state_file_supported(const pyctrl_model *m, const char *option)
{
    if (m->update != NULL) {
        sim_set_error("pyctrl-sim: %s: model %s has a discrete part whose state lives in its data block and "
                      "is not saved in state files yet, so it cannot be restarted from a file",
                      option, m->name);
        return -1;
    }
    return 0;
}

static int parse_number(const char *text, double *value)
{
    char *end;
    errno = 0;
    *value = strtod(text, &end);
    if (end == text || *end != '\0' || errno == ERANGE || !isfinite(*value)) {
        return -1;
    }
    return 0;
}

/* The variable of causality c whose name is key after prefix, or NULL. */
static const pyctrl_model_var *prefixed(const pyctrl_model *m, const char *key, const char *prefix,
                                        pyctrl_causality c)
{
    size_t n = strlen(prefix);
    if (strncmp(key, prefix, n) != 0) {
        return NULL;
    }
    return pyctrl_model_var_find(m, c, key + n);
}

int sim_state_file_read(const char *path, const pyctrl_model *m, double *time, double *x, double *u, double *p,
                        const char **strings, char **store)
{
    FILE *f = NULL;
    char line[LINE_CAP];
    unsigned char *seen = NULL; /* one flag per table row, to refuse duplicates and find missing states */
    size_t store_used = 0, store_cap;
    long size;
    int lineno = 0, have_time = 0, have_model = 0;
    int rc = -1, i;

    *store = NULL;
    f = fopen(path, "r");
    if (f == NULL) {
        sim_set_error("pyctrl-sim: --initial-state %s: cannot open: %s", path, strerror(errno));
        goto cleanup;
    }
    /* String values are copied into one block no larger than the file. */
    if (fseek(f, 0, SEEK_END) != 0 || (size = ftell(f)) < 0 || fseek(f, 0, SEEK_SET) != 0) {
        sim_set_error("pyctrl-sim: --initial-state %s: cannot determine its size", path);
        goto cleanup;
    }
    store_cap = (size_t)size + 1;
    *store = malloc(store_cap);
    seen = calloc((size_t)m->n_vars + (size_t)m->n_string_params + 1, 1);
    if (*store == NULL || seen == NULL) {
        sim_set_error("pyctrl-sim: --initial-state %s: out of memory", path);
        goto cleanup;
    }

    while (fgets(line, sizeof line, f) != NULL) {
        char *key, *value, *eq, *end;
        size_t len = strlen(line);
        const pyctrl_model_var *v;
        double number;
        lineno++;
        if (len == sizeof line - 1 && line[len - 1] != '\n' && !feof(f)) {
            sim_set_error("pyctrl-sim: --initial-state %s:%d: line longer than %d characters", path, lineno,
                          LINE_CAP - 2);
            goto cleanup;
        }
        while (len > 0 && (line[len - 1] == '\n' || line[len - 1] == '\r' || line[len - 1] == ' ' ||
                           line[len - 1] == '\t')) {
            line[--len] = '\0';
        }
        key = line;
        while (*key == ' ' || *key == '\t') {
            key++;
        }
        if (*key == '\0' || *key == '#') {
            continue;
        }
        eq = strchr(key, '=');
        if (eq == NULL) {
            sim_set_error("pyctrl-sim: --initial-state %s:%d: expected \"name = value\", got \"%.80s\"", path,
                          lineno, key);
            goto cleanup;
        }
        *eq = '\0';
        for (end = eq; end > key && (end[-1] == ' ' || end[-1] == '\t'); end--) {
            end[-1] = '\0';
        }
        value = eq + 1;
        while (*value == ' ' || *value == '\t') {
            value++;
        }

        if (strcmp(key, "model") == 0) {
            if (strcmp(value, m->name) != 0) {
                sim_set_error("pyctrl-sim: --initial-state %s:%d: the file is for model \"%s\", not \"%s\"", path,
                              lineno, value, m->name);
                goto cleanup;
            }
            have_model = 1;
            continue;
        }
        if (strncmp(key, "string.", 7) == 0) {
            int k = pyctrl_model_string_param_index(m, key + 7);
            size_t n = strlen(value) + 1;
            if (k < 0) {
                sim_set_error("pyctrl-sim: --initial-state %s:%d: model %s has no string parameter \"%s\"", path,
                              lineno, m->name, key + 7);
                goto cleanup;
            }
            if (seen[m->n_vars + k]++) {
                sim_set_error("pyctrl-sim: --initial-state %s:%d: %s is given twice", path, lineno, key);
                goto cleanup;
            }
            memcpy(*store + store_used, value, n);
            strings[k] = *store + store_used;
            store_used += n;
            continue;
        }
        if (strncmp(key, "output.", 7) == 0) {
            continue; /* derived values, written for readers only */
        }
        if (parse_number(value, &number) != 0) {
            sim_set_error("pyctrl-sim: --initial-state %s:%d: value of %s, \"%s\", is not a finite number", path,
                          lineno, key, value);
            goto cleanup;
        }
        if (strcmp(key, "time") == 0) {
            *time = number;
            have_time = 1;
            continue;
        }
        if ((v = prefixed(m, key, "state.", PYCTRL_STATE)) != NULL) {
            x[v->index] = number;
        } else if ((v = prefixed(m, key, "input.", PYCTRL_INPUT)) != NULL) {
            u[v->index] = number;
        } else if ((v = prefixed(m, key, "parameter.", PYCTRL_PARAMETER)) != NULL) {
            p[v->index] = number;
        } else {
            sim_set_error("pyctrl-sim: --initial-state %s:%d: model %s has no variable \"%s\" (names are "
                          "state.<name>, input.<name>, parameter.<name>, string.<name>; see pyctrl-sim %s --describe)",
                          path, lineno, m->name, key, m->name);
            goto cleanup;
        }
        if (seen[v - m->vars]++) {
            sim_set_error("pyctrl-sim: --initial-state %s:%d: %s is given twice", path, lineno, key);
            goto cleanup;
        }
    }
    if (ferror(f)) {
        sim_set_error("pyctrl-sim: --initial-state %s: read error", path);
        goto cleanup;
    }
    if (!have_model || !have_time) {
        sim_set_error("pyctrl-sim: --initial-state %s: missing the \"%s = ...\" line", path,
                      have_model ? "time" : "model");
        goto cleanup;
    }
    for (i = 0; i < m->n_vars; i++) {
        if (m->vars[i].causality == PYCTRL_STATE && !seen[i]) {
            sim_set_error("pyctrl-sim: --initial-state %s: missing state.%s (every state must be given)", path,
                          m->vars[i].name);
            goto cleanup;
        }
    }
    rc = 0;

cleanup:
    if (f != NULL) {
        fclose(f);
    }
    free(seen);
    if (rc != 0) {
        free(*store);
        *store = NULL;
    }
    return rc;
}

static void write_group(FILE *f, const pyctrl_model *m, pyctrl_causality c, const char *prefix,
                        const double *values)
{
    int i;
    for (i = 0; i < m->n_vars; i++) {
        const pyctrl_model_var *v = &m->vars[i];
        if (v->causality == c) {
            fprintf(f, "%s%s = %.17g\n", prefix, v->name, values[v->index]);
        }
    }
}

int sim_state_file_write(const char *path, const pyctrl_model *m, double time, const double *x, const double *u,
                         const double *p, const char *const *strings, const double *out)
{
    FILE *f = NULL;
    char *tmp = NULL;
    int rc = -1, i;

    for (i = 0; i < m->n_string_params; i++) {
        if (strings[i] != NULL && strpbrk(strings[i], "\r\n") != NULL) {
            sim_set_error("pyctrl-sim: --final-state %s: string parameter %s holds a line break, which the "
                          "state file cannot hold", path, m->string_params[i]);
            goto cleanup;
        }
    }
    tmp = malloc(strlen(path) + 5);
    if (tmp == NULL) {
        sim_set_error("pyctrl-sim: --final-state %s: out of memory", path);
        goto cleanup;
    }
    strcpy(tmp, path);
    strcat(tmp, ".tmp");
    f = fopen(tmp, "w");
    if (f == NULL) {
        sim_set_error("pyctrl-sim: --final-state %s: cannot create %s: %s", path, tmp, strerror(errno));
        goto cleanup;
    }
    fprintf(f, "# pyctrl-sim state of model %s: read it back with --initial-state\n", m->name);
    fprintf(f, "model = %s\n", m->name);
    fprintf(f, "time = %.17g\n", time);
    write_group(f, m, PYCTRL_STATE, "state.", x);
    write_group(f, m, PYCTRL_INPUT, "input.", u);
    write_group(f, m, PYCTRL_PARAMETER, "parameter.", p);
    for (i = 0; i < m->n_string_params; i++) {
        fprintf(f, "string.%s = %s\n", m->string_params[i], strings[i] != NULL ? strings[i] : "");
    }
    if (out != NULL) {
        write_group(f, m, PYCTRL_OUTPUT, "output.", out);
    }
    if (ferror(f)) {
        sim_set_error("pyctrl-sim: --final-state %s: write error on %s", path, tmp);
        goto cleanup;
    }
    if (fclose(f) != 0) {
        f = NULL;
        sim_set_error("pyctrl-sim: --final-state %s: write error closing %s: %s", path, tmp, strerror(errno));
        goto cleanup;
    }
    f = NULL;
    if (rename(tmp, path) != 0) {
        sim_set_error("pyctrl-sim: --final-state %s: cannot rename %s to it: %s", path, tmp, strerror(errno));
        goto cleanup;
    }
    rc = 0;

cleanup:
    if (f != NULL) {
        fclose(f);
    }
    if (rc != 0 && tmp != NULL) {
        remove(tmp);
    }
    free(tmp);
    return rc;
}
