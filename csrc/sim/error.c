/*
 * error.c - the per-thread last-error message of libpyctrl_sim.
 *
 * A pthread key rather than a fixed __thread buffer: messages carry whole
 * Python tracebacks (unbounded length) and the buffer is freed when the
 * thread exits.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "sim_internal.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct error_slot {
    char *text;
    size_t cap;
} error_slot;

static pthread_key_t error_key;
static pthread_once_t error_once = PTHREAD_ONCE_INIT;
static int error_key_ok;

/* Used when even the slot cannot be allocated: a static message is still
 * better than a NULL that callers are promised never to get. */
static const char out_of_memory[] = "pyctrl-sim: out of memory while recording an error";

static void error_slot_free(void *p)
{
    error_slot *s = p;
    if (s != NULL) {
        free(s->text);
        free(s);
    }
}

static void error_key_create(void)
{
    error_key_ok = pthread_key_create(&error_key, error_slot_free) == 0;
}

static error_slot *error_slot_get(int create)
{
    error_slot *s;
    pthread_once(&error_once, error_key_create);
    if (!error_key_ok) {
        return NULL;
    }
    s = pthread_getspecific(error_key);
    if (s == NULL && create) {
        s = calloc(1, sizeof *s);
        if (s != NULL && pthread_setspecific(error_key, s) != 0) {
            free(s);
            s = NULL;
        }
    }
    return s;
}

void sim_set_error(const char *fmt, ...)
{
    va_list ap;
    int n;
    error_slot *s = error_slot_get(1);
    if (s == NULL) {
        return;
    }
    va_start(ap, fmt);
    n = vsnprintf(s->text, s->cap, fmt, ap);
    va_end(ap);
    if (n < 0) {
        return;
    }
    if ((size_t)n >= s->cap) {
        char *bigger = realloc(s->text, (size_t)n + 1);
        if (bigger == NULL) {
            return;
        }
        s->text = bigger;
        s->cap = (size_t)n + 1;
        va_start(ap, fmt);
        vsnprintf(s->text, s->cap, fmt, ap);
        va_end(ap);
    }
}

void sim_clear_error(void)
{
    error_slot *s = error_slot_get(0);
    if (s != NULL && s->text != NULL) {
        s->text[0] = '\0';
    }
}

const char *sim_get_error(void)
{
    error_slot *s = error_slot_get(1);
    if (s == NULL) {
        return out_of_memory;
    }
    return s->text != NULL ? s->text : "";
}
