/*
 * interrupt.c - stopping Python code that a host's signal handler cannot
 * reach otherwise: pyctrl_interrupt() and its set-up.
 *
 * libpyctrl starts the interpreter without Python's own signal handlers
 * (the host owns SIGINT, see pyctrl.c), so a controller that sleeps or
 * loops in exchange() never sees the host's Ctrl-C.  CPython can be told
 * that a signal arrived with PyErr_SetInterruptEx() (PyErr_SetInterrupt()
 * before 3.10, the same for SIGINT), which is async-signal-safe; the main thread then runs the Python-level handler
 * of that signal at its next bytecode, and time.sleep() in the main
 * thread, woken by the same signal with EINTR, does so before sleeping
 * on.  That Python-level handler must be one that raises: with the host's
 * C handler in place Python records "not ours" instead, so
 * pyctrl_interrupt_prepare() sets it to signal.default_int_handler and
 * then puts the host's C handler back.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h> /* first: it sets the feature macros */

#include "pyctrl.h"

#include <pthread.h>
#include <signal.h>

static volatile sig_atomic_t prepared;

PYCTRL_API int pyctrl_interrupt_prepare(void)
{
    struct sigaction host;
    sigset_t block, old;
    PyGILState_STATE gil;
    PyObject *module = NULL, *handler = NULL, *res = NULL;
    int rc = -1;

    if (!Py_IsInitialized()) {
        return -1;
    }
    /* A SIGINT between signal.signal() and putting the host's handler
     * back would reach Python's handler only: hold it until then. */
    sigemptyset(&block);
    sigaddset(&block, SIGINT);
    pthread_sigmask(SIG_BLOCK, &block, &old);
    sigaction(SIGINT, NULL, &host);
    gil = PyGILState_Ensure();
    module = PyImport_ImportModule("signal");                        /* new */
    if (module != NULL) {
        handler = PyObject_GetAttrString(module, "default_int_handler"); /* new */
    }
    if (handler != NULL) {
        /* Raises ValueError outside the main thread: then -1. */
        res = PyObject_CallMethod(module, "signal", "iO", SIGINT, handler); /* new */
    }
    if (res != NULL) {
        rc = 0;
    } else {
        PyErr_Clear();
    }
    Py_XDECREF(res);
    Py_XDECREF(handler);
    Py_XDECREF(module);
    PyGILState_Release(gil);
    sigaction(SIGINT, &host, NULL);
    pthread_sigmask(SIG_SETMASK, &old, NULL);
    if (rc == 0) {
        prepared = 1;
    }
    return rc;
}

PYCTRL_API void pyctrl_interrupt(void)
{
    if (prepared) {
#if PY_VERSION_HEX >= 0x030A0000
        PyErr_SetInterruptEx(SIGINT);
#else
        PyErr_SetInterrupt(); /* SIGINT; the handler in force is default_int_handler, so it is not ignored */
#endif
    }
}

PYCTRL_API void pyctrl_interrupt_discard(void)
{
    PyGILState_STATE gil;
    if (!prepared || !Py_IsInitialized()) {
        return;
    }
    gil = PyGILState_Ensure();
    /* Runs the pending handler now (in the main thread), and drops the
     * KeyboardInterrupt it raises. */
    if (PyErr_CheckSignals() != 0) {
        PyErr_Clear();
    }
    PyGILState_Release(gil);
}
