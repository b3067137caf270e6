/*
 * error.c - pyctrl_last_error(): one message per thread.
 *
 * Per thread because several simulation threads may drive handles at once
 * (an FMI master with parallel instances); a global message would let one
 * thread's failure overwrite another's before it is read.  pthread keys
 * rather than C11 _Thread_local keep the library C99.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#include "pyctrl.h"
#include "internal.h"

#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Long enough for a Python traceback of a few dozen frames. */
#define PYCTRL_ERROR_CAP 16384

static pthread_key_t error_key;
static pthread_once_t error_once = PTHREAD_ONCE_INIT;
static int error_key_ok = 0;

/* Last resort when a thread's buffer cannot be allocated. */
static const char error_oom[] = "pyctrl: out of memory while recording an error";

static void make_key(void)
{
    error_key_ok = pthread_key_create(&error_key, free) == 0;
}

static char *thread_buffer(int create)
{
    char *buf;
    pthread_once(&error_once, make_key);
    if (!error_key_ok)
        return NULL;
    buf = pthread_getspecific(error_key);
    if (!buf && create) {
        buf = calloc(1, PYCTRL_ERROR_CAP);
        if (buf && pthread_setspecific(error_key, buf) != 0) {
            free(buf);
            buf = NULL;
        }
    }
    return buf;
}

void pyctrl_error_set(const char *fmt, ...)
{
    va_list ap;
    char *buf = thread_buffer(1);
    if (!buf)
        return;
    va_start(ap, fmt);
    vsnprintf(buf, PYCTRL_ERROR_CAP, fmt, ap);
    va_end(ap);
}

void pyctrl_error_clear(void)
{
    char *buf = thread_buffer(0);
    if (buf)
        buf[0] = '\0';
}

PYCTRL_API const char *pyctrl_last_error(void)
{
    char *buf = thread_buffer(1);
    return buf ? buf : error_oom;
}
