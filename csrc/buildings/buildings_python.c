/*
 * buildings_python.c - a drop-in for the Modelica Buildings library's
 * libModelicaBuildingsPython_3_12 (and the obsolete _3_8), on libpyctrl.
 *
 * Buildings' Modelica functions (Buildings.Utilities.IO.Python_3_12.
 * Functions.BaseClasses) call three C symbols: initPythonMemory() builds the
 * external object, pythonExchangeValuesNoModelica() is called by the
 * pythonWrapper.c that Buildings compiles into the model, and
 * freePythonMemory() frees the object.  This file gives the same symbols
 * and signatures, so a model built against it runs unchanged.
 *
 * The work is done through pyctrl.h alone: each object holds one pyctrl
 * controller, the adapter pyctrl.buildings._adapter:Exchange, which imports
 * the user's module once per object, builds the argument list Buildings
 * builds and checks what the function returns by Buildings' rules.  Doubles
 * and integers travel in pyctrl's input vector, the results (integers as
 * doubles, exact for every C int) in its output vector.  Strings, and the
 * names and sizes of the call, go in the controller's target name: when they
 * change, which Buildings allows but models rarely do, a new controller is
 * made that carries on with the same Python state (the adapter keys it by
 * this object's id), and the old one is freed.
 *
 * What changes from Buildings' own library, on purpose: one interpreter
 * shared with every other libpyctrl user in the process (PyCtrl blocks);
 * Python errors reach ModelicaFormatError with their traceback; no
 * reference is leaked or released twice; sys.path does not grow per call.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#define _POSIX_C_SOURCE 200809L /* strdup */

#include "pyctrl.h"

#include <dlfcn.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* Buildings' functions are C symbols of the default visibility; the project
 * builds everything else hidden. */
#define BUILDINGS_API __attribute__((visibility("default")))

/* Set by CMake: the Python libpyctrl embeds, and the libpython soname that
 * the Buildings package this library stands in for links. */
#ifndef PYCTRL_PYTHON_MAJOR
#define PYCTRL_PYTHON_MAJOR 3
#endif
#ifndef PYCTRL_PYTHON_MINOR
#define PYCTRL_PYTHON_MINOR 0
#endif
#ifndef BUILDINGS_LIBPYTHON
#define BUILDINGS_LIBPYTHON "libpython3.12.so.1.0"
#endif

#define ADAPTER_TARGET "pyctrl.buildings._adapter:Exchange"
#define MESSAGE_CAP 16384

typedef void (*format_error_fn)(const char *string, ...);

/* The object behind Buildings' PythonObject.  Buildings' own struct is
 * private to its library: the model only passes the pointer around. */
typedef struct buildings_object {
    unsigned long id;          /* the adapter's key for this object's Python state */
    pyctrl_controller *ctl;    /* NULL until the first exchange */
    char *target;              /* the target ctl was made with */
    size_t nDblWri, nIntWri, nDblRea, nIntRea;
    double *u, *y;             /* nDblWri + nIntWri inputs, nDblRea + nIntRea outputs */
    /* The call ctl was made for, copied: comparing it costs a few strcmp a
     * call, where writing the target anew would cost a malloc and its hex. */
    char *module, *function, *path;
    char **strings;
    size_t nStr;
    int pass;
} buildings_object;

/* Modelica tools construct external objects from one thread. */
static unsigned long next_id = 0;

static void forget_call(buildings_object *o)
{
    size_t i;
    free(o->module);
    free(o->function);
    free(o->path);
    for (i = 0; i < o->nStr; i++)
        free(o->strings[i]);
    free(o->strings);
    o->module = o->function = o->path = NULL;
    o->strings = NULL;
    o->nStr = 0;
}

static int same_text(const char *a, const char *b) { return strcmp(a ? a : "", b ? b : "") == 0; }

/* Whether this call is the one ctl was made for (names, path, sizes, strings). */
static int same_call(const buildings_object *o, const char *moduleName, const char *functionName,
                     const char *pythonPath, size_t nDblWri, size_t nDblRea, size_t nIntWri, size_t nIntRea,
                     const char **strValWri, size_t nStrWri, int passPythonObject)
{
    size_t i;
    if (!o->ctl || !o->module || o->nDblWri != nDblWri || o->nDblRea != nDblRea || o->nIntWri != nIntWri ||
        o->nIntRea != nIntRea || o->nStr != nStrWri || o->pass != (passPythonObject > 0))
        return 0;
    if (!same_text(o->module, moduleName) || !same_text(o->function, functionName) ||
        !same_text(o->path, pythonPath))
        return 0;
    for (i = 0; i < nStrWri; i++)
        if (!same_text(o->strings[i], strValWri ? strValWri[i] : ""))
            return 0;
    return 1;
}

static char *copy_text(const char *s) { return strdup(s ? s : ""); }

/* 0, or -1 out of memory (the object then compares unequal to every call). */
static int remember_call(buildings_object *o, const char *moduleName, const char *functionName,
                         const char *pythonPath, const char **strValWri, size_t nStrWri, int passPythonObject)
{
    size_t i;
    forget_call(o);
    o->module = copy_text(moduleName);
    o->function = copy_text(functionName);
    o->path = copy_text(pythonPath);
    o->strings = calloc(nStrWri ? nStrWri : 1, sizeof *o->strings);
    if (!o->module || !o->function || !o->path || !o->strings) {
        forget_call(o);
        return -1;
    }
    for (i = 0; i < nStrWri; i++) {
        o->strings[i] = copy_text(strValWri ? strValWri[i] : "");
        if (!o->strings[i]) {
            o->nStr = i;
            forget_call(o);
            return -1;
        }
    }
    o->nStr = nStrWri;
    o->pass = passPythonObject > 0;
    return 0;
}

BUILDINGS_API void *initPythonMemory(void)
{
    buildings_object *o = calloc(1, sizeof *o);
    /* Buildings does not check malloc either; the first exchange reports NULL. */
    if (o)
        o->id = ++next_id;
    return o;
}

BUILDINGS_API void freePythonMemory(void *object)
{
    buildings_object *o = object;
    if (!o)
        return;
    /* Freeing the last controller of this id drops its Python state too. */
    pyctrl_free(o->ctl);
    free(o->target);
    free(o->u);
    free(o->y);
    forget_call(o);
    free(o);
}

/* ---- the controller's target ------------------------------------------------ */

/* Everything that fixes a controller goes into its target name,
 * "pyctrl.buildings._adapter:Exchange_<hex>", the hex being the fields
 * below separated by NUL bytes (which no C string holds).  Not JSON
 * settings: parsing JSON imports the json and re modules, a third of the
 * first call's cost.  A different text here means a new controller. */
typedef struct text {
    char *s;
    size_t len, cap;
    int failed;
} text;

static void put_hex(text *t, const char *s, size_t n)
{
    static const char digits[] = "0123456789abcdef";
    size_t i;
    if (t->failed)
        return;
    if (t->len + 2 * n + 1 > t->cap) {
        size_t cap = t->cap ? t->cap : 256;
        char *grown;
        while (t->len + 2 * n + 1 > cap)
            cap *= 2;
        grown = realloc(t->s, cap);
        if (!grown) {
            t->failed = 1;
            return;
        }
        t->s = grown;
        t->cap = cap;
    }
    for (i = 0; i < n; i++) {
        unsigned char c = (unsigned char)s[i];
        t->s[t->len++] = digits[c >> 4];
        t->s[t->len++] = digits[c & 15];
    }
    t->s[t->len] = '\0';
}

/* One field, and the NUL that ends it. */
static void put_field(text *t, const char *s)
{
    s = s ? s : "";
    put_hex(t, s, strlen(s) + 1);
}

static void put_number(text *t, size_t n)
{
    char num[32];
    snprintf(num, sizeof num, "%lu", (unsigned long)n);
    put_field(t, num);
}

static char *target_text(const buildings_object *o, const char *moduleName, const char *functionName,
                         const char *pythonPath, size_t nDblWri, size_t nDblRea, size_t nIntWri,
                         size_t nIntRea, const char **strValWri, size_t nStrWri, int passPythonObject)
{
    static const char prefix[] = ADAPTER_TARGET "_";
    text t = {NULL, 0, 0, 0};
    size_t i;
    t.s = malloc(sizeof prefix);
    if (!t.s)
        return NULL;
    memcpy(t.s, prefix, sizeof prefix);
    t.len = sizeof prefix - 1;
    t.cap = sizeof prefix;
    put_number(&t, o->id);
    put_field(&t, moduleName);
    put_field(&t, functionName);
    put_field(&t, pythonPath);
    put_number(&t, nDblWri);
    put_number(&t, nDblRea);
    put_number(&t, nIntWri);
    put_number(&t, nIntRea);
    put_number(&t, passPythonObject > 0);
    for (i = 0; i < nStrWri; i++)
        put_field(&t, strValWri ? strValWri[i] : "");
    if (t.failed) {
        free(t.s);
        return NULL;
    }
    return t.s;
}

/* ---- the call ------------------------------------------------------------- */

/* libpyctrl's message starts with "pyctrl: controller '<target>' at t=0 s: "
 * and a time Buildings has no notion of; the rest is the adapter's text or
 * "exchange raised <the Python error with its traceback>". */
static const char *python_part(const char *msg)
{
    const char *raised = strstr(msg, ": exchange raised ");
    const char *cut;
    if (raised)
        return raised + strlen(": exchange raised ");
    cut = strstr(msg, "' (nu=");
    if (cut && (cut = strstr(cut, "): ")) != NULL)
        return cut + 3;
    return msg;
}

/* Both libpython3.12 (linked into the executable before the drop-in was
 * installed) and libpyctrl's Python in one process corrupt each other. */
static int foreign_python_loaded(void)
{
    void *h;
    char mine[64];
    snprintf(mine, sizeof mine, "libpython%d.%d.so.1.0", PYCTRL_PYTHON_MAJOR, PYCTRL_PYTHON_MINOR);
    if (strcmp(mine, BUILDINGS_LIBPYTHON) == 0)
        return 0;
    h = dlopen(BUILDINGS_LIBPYTHON, RTLD_LAZY | RTLD_NOLOAD);
    if (!h)
        return 0;
    dlclose(h);
    return 1;
}

static int grow(double **p, size_t n)
{
    double *q = realloc(*p, sizeof(double) * (n ? n : 1));
    if (!q)
        return -1;
    *p = q;
    return 0;
}

/* (Re)make the controller when the call's target differs from its own. */
static int bind(buildings_object *o, char *target, size_t nDblWri, size_t nIntWri, size_t nDblRea,
                size_t nIntRea, char *msg, size_t cap)
{
    pyctrl_controller *made;
    size_t nu = nDblWri + nIntWri, ny = nDblRea + nIntRea;
    if (o->ctl && strcmp(o->target, target) == 0) {
        free(target);
        return 0;
    }
    if (nu > 1000000 || ny > 1000000) {
        snprintf(msg, cap, "%lu values to write and %lu to read is more than libpyctrl takes",
                 (unsigned long)nu, (unsigned long)ny);
        free(target);
        return -1;
    }
    if (grow(&o->u, nu) || grow(&o->y, ny)) {
        snprintf(msg, cap, "out of memory");
        free(target);
        return -1;
    }
    /* Made before the old one is freed, so that the Python state of this id
     * is never without an owner. */
    made = pyctrl_new(target, NULL, (int)nu, (int)ny);
    if (!made) {
        snprintf(msg, cap, "%s", python_part(pyctrl_last_error()));
        free(target);
        return -1;
    }
    pyctrl_free(o->ctl);
    free(o->target);
    o->ctl = made;
    o->target = target;
    o->nDblWri = nDblWri;
    o->nIntWri = nIntWri;
    o->nDblRea = nDblRea;
    o->nIntRea = nIntRea;
    return 0;
}

static void fail(format_error_fn error, const char *moduleName, const char *functionName, const char *what)
{
    /* ModelicaFormatError does not return in a Modelica tool; a test host's
     * may, so every caller returns right after. */
    error("Python function \"%s\" of module \"%s\" (Buildings drop-in on pyctrl): %s",
          functionName ? functionName : "(null)", moduleName ? moduleName : "(null)", what);
}

BUILDINGS_API void pythonExchangeValuesNoModelica(const char *moduleName, const char *functionName,
                                                  const char *pythonPath, const double *dblValWri,
                                                  size_t nDblWri, double *dblValRea, size_t nDblRea,
                                                  const int *intValWri, size_t nIntWri, int *intValRea,
                                                  size_t nIntRea, const char **strValWri, size_t nStrWri,
                                                  void (*ModelicaFormatError)(const char *string, ...),
                                                  void *memory, int passPythonObject)
{
    buildings_object *o = memory;
    char msg[MESSAGE_CAP];
    char *target;
    size_t i, nRet;

    if (!o) {
        fail(ModelicaFormatError, moduleName, functionName, "the Python object is NULL (out of memory?)");
        return;
    }
    if (!pythonPath) {
        /* Buildings' own rule: its Modelica function always passes one. */
        fail(ModelicaFormatError, moduleName, functionName, "PYTHONPATH is not set and is needed");
        return;
    }
    if (!o->ctl && foreign_python_loaded()) {
        snprintf(msg, sizeof msg,
                 "this executable also loaded %s, which it was linked against before the pyctrl drop-in was "
                 "installed; two Pythons cannot share a process. Rebuild the model (its executable) so that "
                 "it links the drop-in",
                 BUILDINGS_LIBPYTHON);
        fail(ModelicaFormatError, moduleName, functionName, msg);
        return;
    }
    if (!same_call(o, moduleName, functionName, pythonPath, nDblWri, nDblRea, nIntWri, nIntRea, strValWri,
                   nStrWri, passPythonObject)) {
        target = target_text(o, moduleName, functionName, pythonPath, nDblWri, nDblRea, nIntWri, nIntRea,
                             strValWri, nStrWri, passPythonObject);
        if (!target) {
            fail(ModelicaFormatError, moduleName, functionName, "out of memory");
            return;
        }
        if (bind(o, target, nDblWri, nIntWri, nDblRea, nIntRea, msg, sizeof msg) != 0) {
            fail(ModelicaFormatError, moduleName, functionName, msg);
            return;
        }
        if (remember_call(o, moduleName, functionName, pythonPath, strValWri, nStrWri, passPythonObject) != 0)
            forget_call(o); /* out of memory: the next call builds the target again and compares that */
    }
    for (i = 0; i < nDblWri; i++)
        o->u[i] = dblValWri[i];
    for (i = 0; i < nIntWri; i++)
        o->u[nDblWri + i] = (double)intValWri[i];
    if (pyctrl_exchange(o->ctl, 0.0, o->u, (int)(nDblWri + nIntWri), o->y, (int)(nDblRea + nIntRea)) != 0) {
        snprintf(msg, sizeof msg, "%s", python_part(pyctrl_last_error()));
        fail(ModelicaFormatError, moduleName, functionName, msg);
        return;
    }
    for (i = 0; i < nDblRea; i++)
        dblValRea[i] = o->y[i];
    /* The adapter checked that each is an integer within C int range. */
    for (i = 0; i < nIntRea; i++)
        intValRea[i] = (int)o->y[nDblRea + i];
    /* Modelica has no empty arrays: the Modelica function declares one
     * element where Buildings reads none, and Buildings zeroes it whenever
     * the function returns anything. */
    nRet = (nDblRea > 0) + (nIntRea > 0) + (passPythonObject > 0);
    if (nRet > 0 && nDblRea == 0 && dblValRea)
        dblValRea[0] = 0;
    if (nRet > 0 && nIntRea == 0 && intValRea)
        intValRea[0] = 0;
}
