/*
 * describe.c - pyctrl_sim_describe(): a model's variable table as JSON,
 * for the CLI (--describe) and the Python binding.  Built once per model
 * and kept for the life of the process, so callers never free it.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "pyctrl_sim.h"

#include "pyctrl_model.h"
#include "ranges.h"
#include "sim_internal.h"

#include <math.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct sbuf {
    char *text;
    size_t len;
    size_t cap;
    int failed;
} sbuf;

static void sb_put(sbuf *b, const char *s, size_t n)
{
    if (b->failed) {
        return;
    }
    if (b->len + n + 1 > b->cap) {
        size_t cap = b->cap > 0 ? b->cap : 1024;
        char *bigger;
        while (cap < b->len + n + 1) {
            cap *= 2;
        }
        bigger = realloc(b->text, cap);
        if (bigger == NULL) {
            b->failed = 1;
            return;
        }
        b->text = bigger;
        b->cap = cap;
    }
    memcpy(b->text + b->len, s, n);
    b->len += n;
    b->text[b->len] = '\0';
}

static void sb_str(sbuf *b, const char *s)
{
    sb_put(b, s, strlen(s));
}

/* A JSON string literal; the table's strings are ASCII, but escape
 * anyway so that a future description cannot break the document. */
static void sb_json_string(sbuf *b, const char *s)
{
    sb_put(b, "\"", 1);
    for (; s != NULL && *s != '\0'; s++) {
        unsigned char c = (unsigned char)*s;
        if (c == '"' || c == '\\') {
            char esc[2] = {'\\', (char)c};
            sb_put(b, esc, 2);
        } else if (c < 0x20) {
            char esc[8];
            snprintf(esc, sizeof esc, "\\u%04x", c);
            sb_str(b, esc);
        } else {
            sb_put(b, (const char *)&c, 1);
        }
    }
    sb_put(b, "\"", 1);
}

static void sb_number(sbuf *b, double v)
{
    char num[32];
    if (!isfinite(v)) {
        sb_str(b, "null");
        return;
    }
    snprintf(num, sizeof num, "%.17g", v);
    sb_str(b, num);
}

static const char *causality_name(pyctrl_causality c)
{
    switch (c) {
    case PYCTRL_PARAMETER: return "parameter";
    case PYCTRL_STATE: return "state";
    case PYCTRL_INPUT: return "input";
    case PYCTRL_OUTPUT: return "output";
    }
    return "unknown";
}

static char *build(const pyctrl_model *m)
{
    sbuf b = {NULL, 0, 0, 0};
    int i;

    sb_str(&b, "{\"name\": ");
    sb_json_string(&b, m->name);
    sb_str(&b, ", \"description\": ");
    sb_json_string(&b, m->description);
    sb_str(&b, ", \"variables\": [");
    for (i = 0; i < m->n_vars; i++) {
        const pyctrl_model_var *v = &m->vars[i];
        sb_str(&b, i > 0 ? ", {\"name\": " : "{\"name\": ");
        sb_json_string(&b, v->name);
        sb_str(&b, ", \"causality\": ");
        sb_json_string(&b, causality_name(v->causality));
        sb_str(&b, ", \"unit\": ");
        sb_json_string(&b, v->unit);
        sb_str(&b, ", \"start\": ");
        if (v->causality == PYCTRL_OUTPUT) {
            sb_str(&b, "null"); /* outputs are computed, they have no start */
        } else {
            sb_number(&b, v->start);
        }
        sb_str(&b, ", \"description\": ");
        sb_json_string(&b, v->description);
        /* Parameters and commands: the values the harness accepts
         * (ranges.c); max null = unbounded. */
        if (v->causality == PYCTRL_PARAMETER || v->causality == PYCTRL_INPUT) {
            pyctrl_model_range r;
            if (sim_range_of(m, v, &r)) {
                sb_str(&b, ", \"range\": {\"min\": ");
                sb_number(&b, r.min);
                sb_str(&b, ", \"max\": ");
                sb_number(&b, r.max);
                sb_str(&b, r.min_open ? ", \"min_open\": true}" : ", \"min_open\": false}");
            }
        }
        sb_str(&b, "}");
    }
    sb_str(&b, "], \"measurements\": [");
    for (i = 0; i < m->n_measurements; i++) {
        if (i > 0) {
            sb_str(&b, ", ");
        }
        sb_json_string(&b, pyctrl_model_var_at(m, PYCTRL_OUTPUT, m->measurements[i])->name);
    }
    sb_str(&b, "], \"commands\": [");
    for (i = 0; i < m->n_commands; i++) {
        if (i > 0) {
            sb_str(&b, ", ");
        }
        sb_json_string(&b, pyctrl_model_var_at(m, PYCTRL_INPUT, m->commands[i])->name);
    }
    sb_str(&b, "], \"string_parameters\": [");
    for (i = 0; i < m->n_string_params; i++) {
        if (i > 0) {
            sb_str(&b, ", ");
        }
        sb_str(&b, "{\"name\": ");
        sb_json_string(&b, m->string_params[i]);
        sb_str(&b, ", \"description\": ");
        sb_json_string(&b, m->string_param_descriptions ? m->string_param_descriptions[i] : "");
        sb_str(&b, "}");
    }
    sb_str(&b, "]}");
    if (b.failed) {
        free(b.text);
        return NULL;
    }
    return b.text;
}

/* One cached document per registered model; the registry is small and
 * fixed at compile time. */
#define MAX_MODELS 64
static char *cache[MAX_MODELS];
static pthread_mutex_t cache_lock = PTHREAD_MUTEX_INITIALIZER;

const char *pyctrl_sim_describe(const char *model)
{
    const pyctrl_model *m = pyctrl_model_find(model);
    const char *text = NULL;
    int i;

    if (m == NULL) {
        sim_set_error("pyctrl-sim: unknown model \"%s\" (see --list-models)", model != NULL ? model : "(null)");
        return NULL;
    }
    for (i = 0; i < pyctrl_model_count() && i < MAX_MODELS; i++) {
        if (pyctrl_model_at(i) == m) {
            break;
        }
    }
    if (i >= MAX_MODELS) {
        sim_set_error("pyctrl-sim: describe: model %s is beyond the %d-model cache", m->name, MAX_MODELS);
        return NULL;
    }
    pthread_mutex_lock(&cache_lock);
    if (cache[i] == NULL) {
        cache[i] = build(m);
    }
    text = cache[i];
    pthread_mutex_unlock(&cache_lock);
    if (text == NULL) {
        sim_set_error("pyctrl-sim: describe: out of memory for model %s", m->name);
    }
    return text;
}
