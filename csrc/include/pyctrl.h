/*
 * pyctrl.h - the public C ABI of libpyctrl.
 *
 * libpyctrl lets a simulation (Modelica-generated code, pyctrl-sim, an FMU,
 * any C program) call a controller written in Python. The controller lives
 * in memory behind an opaque handle for the whole simulation: the embedded
 * interpreter starts once per process and is never finalized.
 *
 * Every function may be called from any thread; each takes and releases
 * the Python GIL itself. Calls on the same handle are serialised.
 *
 * SPDX-License-Identifier: BSD-3-Clause
 */
#ifndef PYCTRL_H
#define PYCTRL_H

#include <stddef.h> /* size_t, for the state calls */

#ifdef __cplusplus
extern "C" {
#endif

#if defined(_WIN32)
#  if defined(PYCTRL_BUILDING)
#    define PYCTRL_API __declspec(dllexport)
#  else
#    define PYCTRL_API __declspec(dllimport)
#  endif
#else
#  define PYCTRL_API __attribute__((visibility("default")))
#endif

/** Opaque handle of one live controller. */
typedef struct pyctrl_controller pyctrl_controller;

/**
 * Create a controller.
 *
 * @param target   "package.module:Name" (a class, instantiated once with the
 *                 settings as keyword arguments, whose exchange(t, u) is
 *                 called at each exchange; or a function called as f(t, u)),
 *                 or the name of a registered controller (entry-point group
 *                 "pyctrl.controllers").  Copied; need not outlive the call.
 * @param settings a JSON object as text; NULL, "" or "{}" mean none.
 * @param nu       number of inputs passed to each exchange (0 ... 1000000).
 * @param ny       number of outputs expected from each exchange.
 * @return the handle, or NULL on failure (see pyctrl_last_error()).
 */
PYCTRL_API pyctrl_controller *pyctrl_new(const char *target, const char *settings, int nu, int ny);

/**
 * Call the controller once.
 *
 * @param c     handle from pyctrl_new()
 * @param time  simulation time in seconds
 * @param u     -> nu inputs (may be NULL only if nu == 0)
 * @param nu    must equal the nu given to pyctrl_new()
 * @param y     <- ny outputs (may be NULL only if ny == 0); left untouched on failure
 * @param ny    must equal the ny given to pyctrl_new()
 * @return 0 on success, non-zero on failure (see pyctrl_last_error()).
 *         After a failure the handle stays usable and must still be freed.
 */
PYCTRL_API int pyctrl_exchange(pyctrl_controller *c, double time, const double *u, int nu, double *y, int ny);

/**
 * The message of the last failure in the calling thread: what failed, for
 * which target, at which simulation time, with the Python exception and its
 * traceback.  Never NULL; "" if nothing failed yet.  Valid until the next
 * pyctrl call in the same thread.
 */
PYCTRL_API const char *pyctrl_last_error(void);

/**
 * Close the controller (its close() method, if any, is called) and free the
 * handle.  NULL is accepted.  Never finalizes the interpreter.
 */
PYCTRL_API void pyctrl_free(pyctrl_controller *c);

/*
 * Interrupting a controller (csrc/lib/interrupt.c).  For hosts that own
 * SIGINT/SIGTERM (pyctrl-sim): libpyctrl starts Python without its signal
 * handlers, so without these a controller that sleeps or loops in
 * exchange() cannot be stopped by the host's signal handler.
 */

/**
 * Make pyctrl_interrupt() work: Python's own SIGINT handler becomes
 * signal.default_int_handler (KeyboardInterrupt), while the process's C
 * handler stays the host's.  Call once, from the main thread, after the
 * first pyctrl_new().
 *
 * @return 0, or -1 if there is no interpreter or this is not the main thread.
 */
PYCTRL_API int pyctrl_interrupt_prepare(void);

/**
 * Async-signal-safe; meant for the host's SIGINT/SIGTERM handler.  Python
 * code running in the main thread raises KeyboardInterrupt at its next
 * bytecode, and a time.sleep() there that the signal woke returns at once
 * with it (the exchange then fails with that error).  Does nothing before
 * pyctrl_interrupt_prepare().
 */
PYCTRL_API void pyctrl_interrupt(void);

/** Drop an interrupt that no Python code has seen yet (main thread; takes the GIL). */
PYCTRL_API void pyctrl_interrupt_discard(void);

/*
 * Checkpoint and rollback (csrc/lib/state.c).  For hosts that must step
 * back in time (an FMI master's fmi2GetFMUstate/fmi2SetFMUstate).  The
 * state is the controller object's __getstate__() pickled; restoring calls
 * its __setstate__() (or refills its __dict__), in place, on a controller
 * created with the same target and settings.  A function target, or a
 * class with pyctrl_checkpoint = False, has no state to save: both calls
 * fail with a message saying so.
 */

/**
 * Save the controller's state.
 *
 * @param c     handle from pyctrl_new()
 * @param state <- a buffer of *size bytes, malloc'ed by libpyctrl; release it
 *              with pyctrl_state_free()
 * @param size  <- its length in bytes
 * @return 0 on success, non-zero on failure (see pyctrl_last_error());
 *         *state is then NULL.
 */
PYCTRL_API int pyctrl_get_state(pyctrl_controller *c, void **state, size_t *size);

/**
 * Put the controller back in a state pyctrl_get_state() saved (from this
 * handle, or another one of the same target and settings, in any process).
 *
 * @return 0 on success, non-zero on failure (see pyctrl_last_error()).
 */
PYCTRL_API int pyctrl_set_state(pyctrl_controller *c, const void *state, size_t size);

/** Release a buffer from pyctrl_get_state(); NULL is accepted. */
PYCTRL_API void pyctrl_state_free(void *state);

#ifdef __cplusplus
}
#endif

#endif /* PYCTRL_H */
