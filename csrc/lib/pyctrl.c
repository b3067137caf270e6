/*
 * pyctrl.c - libpyctrl: a Python controller behind a C handle.
 *
 * The interpreter starts once per process, on the first pyctrl_new(), and is
 * never finalized: numpy cannot be imported again after Py_Finalize(), and
 * OpenModelica may construct and destruct external objects several times in
 * one run.  If the host already runs Python (libpyctrl loaded through cffi
 * or ctypes) its interpreter is used.
 *
 * Every entry point takes the GIL with PyGILState_Ensure() and releases it
 * before returning, so the host may call from any thread.  Calls on one
 * handle are serialised by the handle's mutex, always taken before the GIL
 * (one lock order, no deadlock).
 *
 * Construction and error formatting are delegated to pyctrl._embed (Python);
 * the per-exchange path is here and builds one Python object per call (the
 * time as a float): u is copied into a preallocated float64 array that the
 * controller sees through a read-only view.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#define PY_SSIZE_T_CLEAN
#include <Python.h> /* first: it sets the feature macros (_GNU_SOURCE) */

#include "pyctrl.h"
#include "internal.h"

#include <dlfcn.h>
#include <errno.h>
#include <math.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

/* Larger sizes are certainly a bug in the caller (an uninitialised int). */
#define PYCTRL_MAX_SIZE 1000000

#ifndef PYCTRL_DEFAULT_PYTHON
#define PYCTRL_DEFAULT_PYTHON ""
#endif

struct pyctrl_controller {
    pthread_mutex_t lock;
    char *target;
    int nu, ny;
    int allow_nonfinite;
    PyObject *exchange; /* strong: the bound method or function */
    PyObject *close;    /* strong or NULL */
    PyObject *u_array;  /* strong: writable float64[nu] */
    PyObject *u_view;   /* strong: read-only view of u_array, passed to exchange */
    Py_buffer u_buf;    /* held on u_array for the handle's life */
    double *y_tmp;      /* ny doubles: outputs land here before checks pass */
};

/* ---- the interpreter ---------------------------------------------------- */

static pthread_once_t python_once = PTHREAD_ONCE_INIT;
static int python_ok = 0;
static char python_error[2048];
static int python_starts = 0; /* how often this library started an interpreter: 0 or 1 */

/* Functions of pyctrl._embed; strong references, created once under the GIL. */
static PyObject *embed_new = NULL;
static PyObject *embed_coerce = NULL;
static PyObject *embed_nonfinite = NULL;
static PyObject *embed_format = NULL;

/*
 * The Python executable whose environment the embedded interpreter uses.
 * Order: $PYCTRL_PYTHON; the environment this library is installed in (its
 * path contains .../lib/pythonX.Y/site-packages/...); the interpreter the
 * library was built with.  Setting the executable is what makes Python find
 * a virtual environment's pyvenv.cfg and so its site-packages.
 */
static const char library_anchor = 0; /* an address inside this library, for dladdr */

/* NULL if path is an executable file, else why not (for the message). */
static const char *not_a_program(const char *path)
{
    struct stat st;
    if (stat(path, &st) != 0)
        return errno == ENOENT ? "does not exist" : strerror(errno);
    if (!S_ISREG(st.st_mode))
        return "is not a file";
    if (access(path, X_OK) != 0)
        return "is not executable";
    return NULL;
}

/* A PYCTRL_PYTHON that names nothing must fail here, naming it: Python
 * would start anyway, without that environment, and only fail later with
 * a misleading "No module named 'pyctrl'".  A bare name is looked up on
 * PATH, as Python itself does with its program name. */
static int check_pyctrl_python(const char *value, char *err, size_t cap)
{
    const char *why;
    if (strchr(value, '/') == NULL) {
        const char *path = getenv("PATH");
        char candidate[4096];
        while (path && *path) {
            size_t len = strcspn(path, ":");
            if (len == 0) /* an empty PATH entry is the current directory */
                snprintf(candidate, sizeof candidate, "./%s", value);
            else
                snprintf(candidate, sizeof candidate, "%.*s/%s", (int)len, path, value);
            if (not_a_program(candidate) == NULL)
                return 0;
            path += len + (path[len] == ':');
        }
        why = "is not found on PATH";
    } else if ((why = not_a_program(value)) == NULL) {
        return 0;
    }
    snprintf(err, cap,
             "pyctrl: the environment variable PYCTRL_PYTHON is '%.1024s', which %s; set it to the python "
             "executable of the environment pyctrl is installed in, or unset it",
             value, why);
    return -1;
}

/* 0 with the executable in out ("" for the default), or -1 with a message in err. */
static int choose_python(char *out, size_t cap, char *err, size_t errcap)
{
    const char *env = getenv("PYCTRL_PYTHON");
    Dl_info info;
    out[0] = '\0';
    if (env && *env) {
        if (check_pyctrl_python(env, err, errcap) != 0)
            return -1;
        snprintf(out, cap, "%s", env);
        return 0;
    }
    if (dladdr((const void *)&library_anchor, &info) && info.dli_fname) {
        const char *cut = strstr(info.dli_fname, "/lib/python");
        if (cut && strstr(cut, "-packages/")) {
            char candidate[4096];
            int len = (int)(cut - info.dli_fname);
            snprintf(candidate, sizeof candidate, "%.*s/bin/python%d.%d", len, info.dli_fname,
                     PY_MAJOR_VERSION, PY_MINOR_VERSION);
            if (access(candidate, X_OK) == 0) {
                snprintf(out, cap, "%s", candidate);
                return 0;
            }
            snprintf(candidate, sizeof candidate, "%.*s/bin/python3", len, info.dli_fname);
            if (access(candidate, X_OK) == 0) {
                snprintf(out, cap, "%s", candidate);
                return 0;
            }
        }
    }
    snprintf(out, cap, "%s", PYCTRL_DEFAULT_PYTHON);
    return 0;
}

/* Start the interpreter unless the host runs one; leave the GIL released. */
static void start_python(void)
{
    char expected[16];
    if (Py_IsInitialized()) {
        /* The host is Python.  If it is another version than the headers we
         * were compiled against, every object layout differs: refuse. */
        const char *running = Py_GetVersion();
        snprintf(expected, sizeof expected, "%d.%d.", PY_MAJOR_VERSION, PY_MINOR_VERSION);
        if (strncmp(running, expected, strlen(expected)) != 0) {
            /* Only the version number: the rest of Py_GetVersion() is build details. */
            snprintf(python_error, sizeof python_error,
                     "pyctrl: libpyctrl was built for Python %d.%d but is loaded into Python %.*s; "
                     "rebuild pyctrl with that Python (pip install pyctrl in its environment)",
                     PY_MAJOR_VERSION, PY_MINOR_VERSION, (int)strcspn(running, " "), running);
            return;
        }
        python_ok = 1;
        return;
    }

    {
        PyConfig config;
        PyStatus status;
        char exe[4096];
        if (choose_python(exe, sizeof exe, python_error, sizeof python_error) != 0)
            return;
        PyConfig_InitPythonConfig(&config);
        /* The host (pyctrl-sim, a Modelica executable) owns SIGINT: it stops
         * the run cleanly and keeps the results. */
        config.install_signal_handlers = 0;
        config.parse_argv = 0;
        if (exe[0]) {
            status = PyConfig_SetBytesString(&config, &config.program_name, exe);
            if (PyStatus_Exception(status))
                goto failed;
        }
        status = Py_InitializeFromConfig(&config);
        if (PyStatus_Exception(status))
            goto failed;
        PyConfig_Clear(&config);
        python_starts++;
        /* A user's controller module is found in the simulation's working
         * directory; appended so that installed packages win. */
        if (PyRun_SimpleString("import sys, os\n"
                               "if os.getcwd() not in sys.path: sys.path.append(os.getcwd())\n") != 0) {
            snprintf(python_error, sizeof python_error, "pyctrl: cannot set up sys.path in the embedded interpreter");
            PyEval_SaveThread();
            return;
        }
        python_ok = 1;
        /* Release the GIL this thread got from initialisation; every entry
         * point takes it again with PyGILState_Ensure(). */
        PyEval_SaveThread();
        return;
    failed:
        snprintf(python_error, sizeof python_error,
                 "pyctrl: cannot start the embedded Python (executable '%.1024s'): %.100s%s%.512s. "
                 "Set PYCTRL_PYTHON to the python of the environment pyctrl is installed in.",
                 exe, status.func ? status.func : "", status.func ? ": " : "",
                 status.err_msg ? status.err_msg : "unknown error");
        PyConfig_Clear(&config);
    }
}

/* The text of the current Python exception, cleared.  Needs the GIL. */
static void exception_text(char *out, size_t cap)
{
    PyObject *exc, *text = NULL;
    const char *utf8 = NULL;
#if PY_VERSION_HEX >= 0x030C0000
    exc = PyErr_GetRaisedException(); /* new */
#else
    PyObject *type, *tb;
    PyErr_Fetch(&type, &exc, &tb); /* all new */
    PyErr_NormalizeException(&type, &exc, &tb);
    if (exc && tb)
        PyException_SetTraceback(exc, tb);
    Py_XDECREF(type);
    Py_XDECREF(tb);
#endif
    if (!exc) {
        snprintf(out, cap, "unknown error (no Python exception set)");
        return;
    }
    if (embed_format)
        text = PyObject_CallOneArg(embed_format, exc); /* new */
    if (!text) {
        PyErr_Clear();
        text = PyObject_Str(exc); /* new */
    }
    if (text)
        utf8 = PyUnicode_AsUTF8(text); /* borrowed from text */
    if (!utf8) {
        PyErr_Clear();
        utf8 = Py_TYPE(exc)->tp_name;
    }
    snprintf(out, cap, "%s", utf8);
    Py_XDECREF(text);
    Py_DECREF(exc);
}

/* Import pyctrl._embed once.  Needs the GIL; 0 on success. */
static int load_embed(char *err, size_t cap)
{
    PyObject *module;
    if (embed_new)
        return 0;
    module = PyImport_ImportModule("pyctrl._embed"); /* new */
    if (!module) {
        char text[8192];
        exception_text(text, sizeof text);
        snprintf(err, cap,
                 "cannot import pyctrl._embed in the embedded Python: %s\n"
                 "Is pyctrl installed in the environment of that Python (sys.executable)? "
                 "PYCTRL_PYTHON selects another one.",
                 text);
        return -1;
    }
    embed_new = PyObject_GetAttrString(module, "new");
    embed_coerce = PyObject_GetAttrString(module, "coerce");
    embed_nonfinite = PyObject_GetAttrString(module, "nonfinite_message");
    embed_format = PyObject_GetAttrString(module, "format_exception");
    Py_DECREF(module);
    if (!embed_new || !embed_coerce || !embed_nonfinite || !embed_format) {
        PyErr_Clear();
        Py_CLEAR(embed_new);
        Py_CLEAR(embed_coerce);
        Py_CLEAR(embed_nonfinite);
        Py_CLEAR(embed_format);
        snprintf(err, cap, "pyctrl._embed lacks new/coerce/nonfinite_message/format_exception: "
                           "a mismatched pyctrl installation");
        return -1;
    }
    return 0;
}

/* ---- handles ------------------------------------------------------------- */

/* Drop the Python side of a handle.  Needs the GIL. */
/* A new reference to o: Py_NewRef, which CPython has only from 3.10 on. */
static PyObject *own_ref(PyObject *o)
{
    Py_INCREF(o);
    return o;
}

static void release_python(pyctrl_controller *c)
{
    if (c->u_buf.obj)
        PyBuffer_Release(&c->u_buf);
    Py_CLEAR(c->exchange);
    Py_CLEAR(c->close);
    Py_CLEAR(c->u_view);
    Py_CLEAR(c->u_array);
}

static void destroy(pyctrl_controller *c)
{
    pthread_mutex_destroy(&c->lock);
    free(c->y_tmp);
    free(c->target);
    free(c);
}

static int check_size(const char *fn, const char *name, int n)
{
    if (n < 0 || n > PYCTRL_MAX_SIZE) {
        pyctrl_error_set("pyctrl: %s: %s=%d is out of range; it must be between 0 and %d", fn, name, n,
                         PYCTRL_MAX_SIZE);
        return -1;
    }
    return 0;
}

PYCTRL_API pyctrl_controller *pyctrl_new(const char *target, const char *settings, int nu, int ny)
{
    pyctrl_controller *c = NULL;
    PyObject *args = NULL, *built = NULL;
    PyGILState_STATE gil;
    char err[12288];
    int ok = 0;

    pyctrl_error_clear();
    if (!target || !*target) {
        pyctrl_error_set("pyctrl: pyctrl_new: target is %s; expected 'package.module:Name' or a registered "
                         "controller name such as 'hysteresis'",
                         target ? "empty" : "NULL");
        return NULL;
    }
    if (check_size("pyctrl_new", "nu", nu) || check_size("pyctrl_new", "ny", ny))
        return NULL;

    pthread_once(&python_once, start_python);
    if (!python_ok) {
        pyctrl_error_set("%s", python_error);
        return NULL;
    }

    c = calloc(1, sizeof *c);
    if (!c || !(c->target = malloc(strlen(target) + 1)) ||
        !(c->y_tmp = malloc(sizeof(double) * (size_t)(ny > 0 ? ny : 1)))) {
        pyctrl_error_set("pyctrl: out of memory creating controller '%s'", target);
        if (c) {
            free(c->target);
            free(c);
        }
        return NULL;
    }
    strcpy(c->target, target); /* the caller's strings need not outlive the call */
    c->nu = nu;
    c->ny = ny;
    pthread_mutex_init(&c->lock, NULL);

    gil = PyGILState_Ensure();
    err[0] = '\0';
    if (load_embed(err, sizeof err) != 0)
        goto cleanup;
    args = Py_BuildValue("(ssii)", target, settings ? settings : "", nu, ny); /* new */
    if (args)
        built = PyObject_Call(embed_new, args, NULL); /* new */
    if (!built) {
        exception_text(err, sizeof err);
        goto cleanup;
    }
    /* built = (exchange, close, u_array, u_view, allow_nonfinite) */
    if (!PyTuple_Check(built) || PyTuple_GET_SIZE(built) != 5) {
        snprintf(err, sizeof err, "pyctrl._embed.new returned a malformed value");
        goto cleanup;
    }
    c->exchange = own_ref(PyTuple_GET_ITEM(built, 0)); /* GET_ITEM borrows: take our own */
    c->close = PyTuple_GET_ITEM(built, 1) == Py_None ? NULL : own_ref(PyTuple_GET_ITEM(built, 1));
    c->u_array = own_ref(PyTuple_GET_ITEM(built, 2));
    c->u_view = own_ref(PyTuple_GET_ITEM(built, 3));
    c->allow_nonfinite = PyObject_IsTrue(PyTuple_GET_ITEM(built, 4)) == 1;
    if (PyObject_GetBuffer(c->u_array, &c->u_buf, PyBUF_WRITABLE | PyBUF_C_CONTIGUOUS) != 0) {
        exception_text(err, sizeof err);
        goto cleanup;
    }
    if (pyctrl_handles_add(c) != 0) {
        snprintf(err, sizeof err, "out of memory registering the handle");
        goto cleanup;
    }
    ok = 1;

cleanup:
    Py_XDECREF(args);
    Py_XDECREF(built);
    if (!ok) {
        if (PyErr_Occurred())
            PyErr_Clear();
        release_python(c);
    }
    PyGILState_Release(gil);
    if (!ok) {
        pyctrl_error_set("pyctrl: cannot create controller '%s' (nu=%d, ny=%d): %s", target, nu, ny, err);
        destroy(c);
        return NULL;
    }
    return c;
}

/* Read exchange's result into c->y_tmp.  Needs the GIL.  0 on success; on
 * failure err holds the reason. */
static int read_outputs(pyctrl_controller *c, PyObject *res, char *err, size_t cap)
{
    const int ny = c->ny;
    PyObject *coerced = NULL;
    Py_buffer view;
    int i;

    /* Fast paths: a list or tuple of floats, a flat float64 array. */
    if (PyList_CheckExact(res) || PyTuple_CheckExact(res)) {
        PyObject **items = PySequence_Fast_ITEMS(res); /* borrowed */
        if (PySequence_Fast_GET_SIZE(res) == ny) {
            for (i = 0; i < ny; i++) {
                if (!PyFloat_Check(items[i]))
                    break;
                c->y_tmp[i] = PyFloat_AS_DOUBLE(items[i]);
            }
            if (i == ny)
                return 0;
        }
    } else if (ny == 1 && PyFloat_Check(res)) {
        c->y_tmp[0] = PyFloat_AS_DOUBLE(res);
        return 0;
    } else if (PyObject_CheckBuffer(res) && !PyBytes_Check(res) && !PyByteArray_Check(res)) {
        if (PyObject_GetBuffer(res, &view, PyBUF_C_CONTIGUOUS | PyBUF_FORMAT) == 0) {
            int fast = view.ndim == 1 && view.shape && view.shape[0] == ny && view.itemsize == sizeof(double) &&
                       view.format && (strcmp(view.format, "d") == 0 || strcmp(view.format, "<d") == 0 ||
                                       strcmp(view.format, "=d") == 0);
            if (fast && ny > 0)
                memcpy(c->y_tmp, view.buf, sizeof(double) * (size_t)ny);
            PyBuffer_Release(&view);
            if (fast)
                return 0;
        } else {
            PyErr_Clear();
        }
    }

    /* Everything else goes through Python, which also words the errors. */
    coerced = PyObject_CallFunction(embed_coerce, "Oi", res, ny); /* new */
    if (!coerced) {
        exception_text(err, cap);
        return -1;
    }
    if (PyObject_GetBuffer(coerced, &view, PyBUF_C_CONTIGUOUS) != 0) {
        exception_text(err, cap);
        Py_DECREF(coerced);
        return -1;
    }
    if (ny > 0)
        memcpy(c->y_tmp, view.buf, sizeof(double) * (size_t)ny);
    PyBuffer_Release(&view);
    Py_DECREF(coerced);
    return 0;
}

/* Needs the GIL.  Non-zero with err set if an output is NaN or Inf. */
static int check_finite(pyctrl_controller *c, char *err, size_t cap)
{
    int i;
    PyObject *list, *msg;
    for (i = 0; i < c->ny; i++)
        if (!isfinite(c->y_tmp[i]))
            break;
    if (i == c->ny || c->allow_nonfinite)
        return 0;
    snprintf(err, cap, "returned a non-finite output y[%d]=%g", i, c->y_tmp[i]);
    list = PyList_New(c->ny); /* new */
    if (!list) {
        PyErr_Clear();
        return -1;
    }
    for (i = 0; i < c->ny; i++)
        PyList_SET_ITEM(list, i, PyFloat_FromDouble(c->y_tmp[i])); /* steals */
    msg = PyObject_CallOneArg(embed_nonfinite, list); /* new */
    if (msg && PyUnicode_Check(msg)) {
        const char *text = PyUnicode_AsUTF8(msg);
        if (text)
            snprintf(err, cap, "%s", text);
    }
    PyErr_Clear();
    Py_XDECREF(msg);
    Py_DECREF(list);
    return -1;
}

PYCTRL_API int pyctrl_exchange(pyctrl_controller *c, double time, const double *u, int nu, double *y, int ny)
{
    PyGILState_STATE gil;
    PyObject *t, *res;
    PyObject *args[2];
    char err[12288];
    int rc = 0;

    if (!pyctrl_handles_contains(c)) {
        pyctrl_error_set("pyctrl: pyctrl_exchange at t=%.10g s: handle %p is not a live controller "
                         "(NULL, already freed, or not from pyctrl_new)",
                         time, (void *)c);
        return -1;
    }
    if (nu != c->nu || ny != c->ny) {
        pyctrl_error_set("pyctrl: controller '%s' at t=%.10g s: called with nu=%d, ny=%d but created with "
                         "nu=%d, ny=%d",
                         c->target, time, nu, ny, c->nu, c->ny);
        return -1;
    }
    if ((nu > 0 && !u) || (ny > 0 && !y)) {
        pyctrl_error_set("pyctrl: controller '%s' at t=%.10g s: %s is NULL with %s=%d", c->target, time,
                         (nu > 0 && !u) ? "u" : "y", (nu > 0 && !u) ? "nu" : "ny", (nu > 0 && !u) ? nu : ny);
        return -1;
    }

    pthread_mutex_lock(&c->lock);
    gil = PyGILState_Ensure();
    if (nu > 0)
        memcpy(c->u_buf.buf, u, sizeof(double) * (size_t)nu);
    t = PyFloat_FromDouble(time); /* new */
    if (!t) {
        exception_text(err, sizeof err);
        rc = -1;
        goto cleanup;
    }
    args[0] = t;
    args[1] = c->u_view;
    res = PyObject_Vectorcall(c->exchange, args, 2, NULL); /* new */
    Py_DECREF(t);
    if (!res) {
        char text[12000];
        exception_text(text, sizeof text);
        snprintf(err, sizeof err, "exchange raised %s", text);
        rc = -1;
        goto cleanup;
    }
    rc = read_outputs(c, res, err, sizeof err);
    Py_DECREF(res);
    if (rc == 0)
        rc = check_finite(c, err, sizeof err);
    if (rc == 0 && ny > 0)
        memcpy(y, c->y_tmp, sizeof(double) * (size_t)ny);

cleanup:
    PyGILState_Release(gil);
    pthread_mutex_unlock(&c->lock);
    if (rc != 0)
        pyctrl_error_set("pyctrl: controller '%s' at t=%.10g s: %s", c->target, time, err);
    return rc;
}

PYCTRL_API void pyctrl_free(pyctrl_controller *c)
{
    PyGILState_STATE gil;
    char err[12288];
    int close_failed = 0;

    if (!c)
        return;
    if (!pyctrl_handles_remove(c)) {
        pyctrl_error_set("pyctrl: pyctrl_free: handle %p is not a live controller (already freed?); ignored",
                         (void *)c);
        return;
    }
    pthread_mutex_lock(&c->lock); /* wait for an exchange in flight in another thread */
    gil = PyGILState_Ensure();
    if (c->close) {
        PyObject *res = PyObject_CallNoArgs(c->close); /* new */
        if (!res) {
            exception_text(err, sizeof err);
            close_failed = 1;
        }
        Py_XDECREF(res);
    }
    release_python(c);
    PyGILState_Release(gil);
    pthread_mutex_unlock(&c->lock);
    if (close_failed) {
        /* The destructor cannot fail in Modelica; say it where it is seen. */
        pyctrl_error_set("pyctrl: controller '%s': close() raised %s", c->target, err);
        fprintf(stderr, "%s\n", pyctrl_last_error());
    }
    destroy(c);
}

/* For state.c (internal.h): the handle's lock and the callable exchange
 * is, so that saving and restoring a controller's state is serialised
 * with its exchanges. */
void *pyctrl_handle_lock(pyctrl_controller *c) { return &c->lock; }
void *pyctrl_handle_exchange(pyctrl_controller *c) { return c->exchange; }
const char *pyctrl_handle_target(const pyctrl_controller *c) { return c->target; }

/* Not in the public header: for tests and `pyctrl info`. */
PYCTRL_API int pyctrl_debug_interpreter_starts(void) { return python_starts; }
PYCTRL_API int pyctrl_debug_live_handles(void) { return pyctrl_handles_count(); }
