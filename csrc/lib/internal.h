/*
 * internal.h - what the parts of libpyctrl share and nobody else sees.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#ifndef PYCTRL_INTERNAL_H
#define PYCTRL_INTERNAL_H

#include <stdarg.h>

/* error.c: the per-thread message behind pyctrl_last_error(). */
#if defined(__GNUC__)
__attribute__((format(printf, 1, 2)))
#endif
void pyctrl_error_set(const char *fmt, ...);
void pyctrl_error_clear(void);

/* handles.c: the set of live handles, so that a freed or foreign pointer is
 * refused with a message instead of being dereferenced. */
int pyctrl_handles_add(const void *h);     /* 0 on success, -1 out of memory */
int pyctrl_handles_contains(const void *h);
int pyctrl_handles_remove(const void *h);  /* 1 if it was live */
int pyctrl_handles_count(void);

/* pyctrl.c, for state.c: the handle's mutex (pthread_mutex_t *), the
 * callable exchange is (PyObject *, borrowed) and the target text. */
struct pyctrl_controller;
void *pyctrl_handle_lock(struct pyctrl_controller *c);
void *pyctrl_handle_exchange(struct pyctrl_controller *c);
const char *pyctrl_handle_target(const struct pyctrl_controller *c);

#endif
