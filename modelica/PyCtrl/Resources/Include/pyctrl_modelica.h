/*
 * pyctrl_modelica.h - the C functions that PyCtrl's Modelica external
 * declarations call (PyCtrl.Controller, PyCtrl.exchange).
 *
 * The code a Modelica tool generates includes this header (Include
 * annotation) and links libpyctrl (Library="pyctrl").  These wrappers turn a
 * failure of the pyctrl_* ABI into ModelicaFormatError, so the tool stops the
 * simulation with the Python error text.  They live here, compiled into the
 * generated code, and not in libpyctrl, so that libpyctrl never depends on a
 * tool's ModelicaUtilities implementation and stays usable from plain C
 * hosts (pyctrl-sim, FMUs).
 *
 * Types follow the Modelica external "C" mapping: Integer -> int,
 * Real -> double, input Real[:] -> const double *, output Real[:] -> double *,
 * String -> const char *, ExternalObject -> void *.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#ifndef PYCTRL_MODELICA_H
#define PYCTRL_MODELICA_H

#include "ModelicaUtilities.h"
#include "pyctrl.h"

/*
 * static: the header may be included by several translation units of one
 * generated model; inline: a unit that uses only some of them does not warn
 * about the others.
 *
 * On failure the wrappers pass pyctrl_last_error() straight to
 * ModelicaFormatError.  That text stays valid until the next pyctrl call in
 * this thread, and ModelicaFormatError formats it into the tool's own buffer
 * before it unwinds (OpenModelica longjmps, others throw), so no copy is
 * needed.  Nothing may be released after the call: it does not return.  The
 * pyctrl_* calls have already released the GIL and everything they held, so
 * unwinding from here leaks nothing.
 */

/* Constructor of PyCtrl.Controller: start (or reuse) the interpreter and
 * build the controller.  Never returns NULL. */
static inline void *PyCtrl_new(const char *target, const char *settings, int nu, int ny)
{
    pyctrl_controller *c = pyctrl_new(target, settings, nu, ny);
    if (c == NULL) {
        ModelicaFormatError("PyCtrl.Controller: %s", pyctrl_last_error());
    }
    return c;
}

/* PyCtrl.exchange: one call of the controller; y gets ny outputs. */
static inline void PyCtrl_exchange(void *ctrl, double time, const double *u, int nu, double *y, int ny)
{
    if (pyctrl_exchange((pyctrl_controller *)ctrl, time, u, nu, y, ny) != 0) {
        ModelicaFormatError("PyCtrl.exchange: %s", pyctrl_last_error());
    }
}

/* Destructor of PyCtrl.Controller.  NULL-safe like pyctrl_free, because a
 * tool may destroy an object whose constructor failed. */
static inline void PyCtrl_free(void *ctrl)
{
    pyctrl_free((pyctrl_controller *)ctrl);
}

#endif /* PYCTRL_MODELICA_H */
