/*
 * ModelicaUtilities.h (test stub) - just enough of the Modelica tool
 * interface for tests/c/test_modelica_wrapper.c to include
 * modelica/PyCtrl/Resources/Include/pyctrl_modelica.h outside a tool.
 *
 * Like OpenModelica, ModelicaFormatError formats the message into a buffer
 * and longjmps back to where the caller armed pyctrl_test_error_jump; it
 * never returns.  The definitions are in the test itself.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#ifndef MODELICA_UTILITIES_H
#define MODELICA_UTILITIES_H

#include <setjmp.h>

/* Where ModelicaFormatError jumps to; armed by the test with setjmp. */
extern jmp_buf pyctrl_test_error_jump;
/* The last message passed to ModelicaFormatError, formatted. */
extern char pyctrl_test_error_text[65536];
/* How often ModelicaFormatError was called. */
extern int pyctrl_test_error_count;

#if defined(__GNUC__)
__attribute__((noreturn, format(printf, 1, 2)))
#endif
void ModelicaFormatError(const char *format, ...);

#endif /* MODELICA_UTILITIES_H */
