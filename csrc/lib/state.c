/*
 * state.c - checkpoint and rollback of a controller: pyctrl_get_state,
 * pyctrl_set_state, pyctrl_state_free.
 *
 * The protocol (what is saved, how it is put back) is Python's and lives in
 * pyctrl.fmu._state, imported on first use: only hosts that roll back (an
 * FMI master) pay for it.  Both calls take the handle's mutex before the
 * GIL, as pyctrl_exchange does, so a state is never taken in the middle of
 * an exchange running in another thread.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h> /* first: it sets the feature macros */

#include "pyctrl.h"
#include "internal.h"

#include <pthread.h>
#include <stdlib.h>
#include <string.h>

/* Strong references to pyctrl.fmu._state.get_state/set_state, made once
 * under the GIL (the GIL serialises the first use). */
static PyObject *state_get = NULL;
static PyObject *state_set = NULL;

/* The current exception as one text (type: message), cleared.  The
 * protocol's own errors are one line; a user's __setstate__ that raises
 * gets its traceback (pyctrl.fmu._state.format_exception). */
static void exception_text(char *out, size_t cap)
{
    PyObject *value, *fmt = NULL, *text = NULL;
    const char *utf8 = NULL;
#if PY_VERSION_HEX >= 0x030C0000
    value = PyErr_GetRaisedException(); /* new; PyErr_Fetch is deprecated there */
#else
    PyObject *type, *tb;
    PyErr_Fetch(&type, &value, &tb); /* all new */
    PyErr_NormalizeException(&type, &value, &tb);
    if (value && tb)
        PyException_SetTraceback(value, tb);
    Py_XDECREF(type);
    Py_XDECREF(tb);
#endif
    if (value) {
        PyObject *embed = PyImport_ImportModule("pyctrl.fmu._state"); /* new */
        if (embed) {
            fmt = PyObject_GetAttrString(embed, "format_exception"); /* new */
            Py_DECREF(embed);
        }
        if (fmt)
            text = PyObject_CallOneArg(fmt, value); /* new */
        if (!text) {
            PyErr_Clear();
            text = PyObject_Str(value); /* new */
        }
        if (text)
            utf8 = PyUnicode_AsUTF8(text);
        if (!utf8)
            PyErr_Clear();
    }
    snprintf(out, cap, "%s", utf8 ? utf8 : (value ? Py_TYPE(value)->tp_name : "unknown error"));
    Py_XDECREF(text);
    Py_XDECREF(fmt);
    Py_XDECREF(value);
}

/* Needs the GIL; 0 on success. */
static int load_protocol(char *err, size_t cap)
{
    PyObject *module;
    if (state_get)
        return 0;
    module = PyImport_ImportModule("pyctrl.fmu._state"); /* new */
    if (!module) {
        char text[4096];
        exception_text(text, sizeof text);
        snprintf(err, cap, "cannot import pyctrl.fmu._state: %s", text);
        return -1;
    }
    state_get = PyObject_GetAttrString(module, "get_state");
    state_set = PyObject_GetAttrString(module, "set_state");
    Py_DECREF(module);
    if (!state_get || !state_set) {
        PyErr_Clear();
        Py_CLEAR(state_get);
        Py_CLEAR(state_set);
        snprintf(err, cap, "pyctrl.fmu._state lacks get_state/set_state: a mismatched pyctrl installation");
        return -1;
    }
    return 0;
}

PYCTRL_API int pyctrl_get_state(pyctrl_controller *c, void **state, size_t *size)
{
    PyGILState_STATE gil;
    PyObject *res = NULL;
    char err[12288];
    int rc = -1;

    if (state)
        *state = NULL;
    if (size)
        *size = 0;
    if (!pyctrl_handles_contains(c)) {
        pyctrl_error_set("pyctrl: pyctrl_get_state: handle %p is not a live controller (NULL, already freed, "
                         "or not from pyctrl_new)",
                         (void *)c);
        return -1;
    }
    if (!state || !size) {
        pyctrl_error_set("pyctrl: pyctrl_get_state on controller '%s': %s is NULL", pyctrl_handle_target(c),
                         !state ? "state" : "size");
        return -1;
    }
    err[0] = '\0';
    pthread_mutex_lock((pthread_mutex_t *)pyctrl_handle_lock(c));
    gil = PyGILState_Ensure();
    if (load_protocol(err, sizeof err) == 0) {
        res = PyObject_CallOneArg(state_get, (PyObject *)pyctrl_handle_exchange(c)); /* new */
        if (!res) {
            exception_text(err, sizeof err);
        } else if (!PyBytes_Check(res)) {
            snprintf(err, sizeof err, "pyctrl.fmu._state.get_state returned a %s, not bytes", Py_TYPE(res)->tp_name);
        } else {
            size_t n = (size_t)PyBytes_GET_SIZE(res);
            void *copy = malloc(n > 0 ? n : 1);
            if (!copy) {
                snprintf(err, sizeof err, "out of memory for a state of %zu bytes", n);
            } else {
                memcpy(copy, PyBytes_AS_STRING(res), n);
                *state = copy;
                *size = n;
                rc = 0;
            }
        }
    }
    Py_XDECREF(res);
    PyGILState_Release(gil);
    pthread_mutex_unlock((pthread_mutex_t *)pyctrl_handle_lock(c));
    if (rc != 0)
        pyctrl_error_set("pyctrl: controller '%s': cannot save its state: %s", pyctrl_handle_target(c), err);
    return rc;
}

PYCTRL_API int pyctrl_set_state(pyctrl_controller *c, const void *state, size_t size)
{
    PyGILState_STATE gil;
    PyObject *data = NULL, *res = NULL;
    char err[12288];
    int rc = -1;

    if (!pyctrl_handles_contains(c)) {
        pyctrl_error_set("pyctrl: pyctrl_set_state: handle %p is not a live controller (NULL, already freed, "
                         "or not from pyctrl_new)",
                         (void *)c);
        return -1;
    }
    if (!state || size > (size_t)PY_SSIZE_T_MAX) {
        pyctrl_error_set("pyctrl: pyctrl_set_state on controller '%s': %s", pyctrl_handle_target(c),
                         !state ? "state is NULL" : "size is out of range");
        return -1;
    }
    err[0] = '\0';
    pthread_mutex_lock((pthread_mutex_t *)pyctrl_handle_lock(c));
    gil = PyGILState_Ensure();
    if (load_protocol(err, sizeof err) == 0) {
        data = PyBytes_FromStringAndSize((const char *)state, (Py_ssize_t)size); /* new */
        if (data)
            res = PyObject_CallFunctionObjArgs(state_set, (PyObject *)pyctrl_handle_exchange(c), data, NULL);
        if (!res)
            exception_text(err, sizeof err);
        else
            rc = 0;
    }
    Py_XDECREF(res);
    Py_XDECREF(data);
    PyGILState_Release(gil);
    pthread_mutex_unlock((pthread_mutex_t *)pyctrl_handle_lock(c));
    if (rc != 0)
        pyctrl_error_set("pyctrl: controller '%s': cannot restore its state: %s", pyctrl_handle_target(c), err);
    return rc;
}

PYCTRL_API void pyctrl_state_free(void *state) { free(state); }
