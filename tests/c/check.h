/*
 * check.h - the CHECK and HAS macros the C tests share.
 *
 * Define CHECK_LAST_ERROR() as the error text to show with a failed check
 * (pyctrl_last_error() or pyctrl_sim_last_error()) before including this.
 * Each test ends with printf("%d checks, %d failed\n", checks, failures).
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#ifndef PYCTRL_TEST_CHECK_H
#define PYCTRL_TEST_CHECK_H

#include <stdio.h>
#include <string.h>

#ifndef CHECK_LAST_ERROR
#error "define CHECK_LAST_ERROR() before including check.h"
#endif

static int failures = 0;
static int checks = 0;

#define CHECK(cond, ...)                                                                                     \
    do {                                                                                                     \
        checks++;                                                                                            \
        if (!(cond)) {                                                                                       \
            failures++;                                                                                      \
            fprintf(stderr, "%s:%d: CHECK(%s) failed: ", __FILE__, __LINE__, #cond);                        \
            fprintf(stderr, __VA_ARGS__);                                                                    \
            fprintf(stderr, "\n  last error: %.2000s\n", CHECK_LAST_ERROR());                                \
        }                                                                                                    \
    } while (0)

/* Whether the last error message contains text. */
#define HAS(text) (strstr(CHECK_LAST_ERROR(), (text)) != NULL)

#endif
