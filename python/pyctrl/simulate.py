# SPDX-License-Identifier: BSD-3-Clause
"""Run the pyctrl-sim harness in this process: pyctrl.simulate() and pyctrl.describe().

libpyctrl_sim is loaded with cffi in ABI mode (no compiler needed at install
or run time).  Because the harness runs inside this interpreter, a Python
controller runs here too: libpyctrl sees that Python is already initialised
and only takes the GIL around each exchange.  cffi releases the GIL for the
duration of each C call, which is what lets libpyctrl take it again.
"""
import json
import math
import os
import signal
import sys
import threading
import types

import numpy as np

from ._clib import load_sim
from .errors import SimulationError

# Kept identical to csrc/include/pyctrl_sim.h; ABI mode trusts these
# declarations, so a mismatch would not be caught at load time.
_CDEF = """
typedef struct pyctrl_sim_result pyctrl_sim_result;
int pyctrl_sim_run(const char *model, const char *controller, const char *settings,
                   double start_time, double stop_time, double period, double rtol,
                   const char *params, const char *output, pyctrl_sim_result **result);
int pyctrl_sim_result_rows(const pyctrl_sim_result *r);
int pyctrl_sim_result_cols(const pyctrl_sim_result *r);
int pyctrl_sim_run_columns(const char *model, const char *controller, const char *settings,
                           double start_time, double stop_time, double period, double rtol,
                           const char *params, const char *output, const char *initial_state,
                           const char *final_state, const char *columns, pyctrl_sim_result **result);
const char *pyctrl_sim_result_name(const pyctrl_sim_result *r, int col);
const double *pyctrl_sim_result_data(const pyctrl_sim_result *r);
void pyctrl_sim_result_free(pyctrl_sim_result *r);
int pyctrl_sim_result_stats(const pyctrl_sim_result *r, long *steps, long *rhs_evals, long *exchanges);
int pyctrl_sim_result_counter(const pyctrl_sim_result *r, const char *name, long *value);
const char *pyctrl_sim_result_integrator(const pyctrl_sim_result *r);
int pyctrl_sim_set_integrator(const char *name);
const char *pyctrl_sim_last_error(void);
const char *pyctrl_sim_describe(const char *model);
void pyctrl_sim_request_stop(void);
int pyctrl_sim_catch_signals(int flags);
void pyctrl_sim_release_signals(void);
int pyctrl_sim_signal_count(void);
typedef struct pyctrl_sim_progress {
    volatile int phase;
    volatile int rows;
    volatile double time;
    volatile double last_row_time;
} pyctrl_sim_progress;
void pyctrl_sim_set_progress(pyctrl_sim_progress *progress);
long pyctrl_sim_recover_output(const char *output, long pid, double *t_last);
int pyctrl_sim_die_with_parent(long parent, double grace_s, int pdeathsig);
"""

#: The integrators of pyctrl_sim_set_integrator() (csrc/include/pyctrl_sim.h).
INTEGRATORS = ("auto", "cvode", "blocks")
#: pyctrl_sim_run's status for a run stopped by pyctrl_sim_request_stop() or a signal.
_ESTOPPED = 3
#: pyctrl_sim_catch_signals() flags (csrc/include/pyctrl_sim.h).
_SIGNALS_CHAIN = 1
_SIGNALS_HARD_STOP = 2

def _load():
    """Load libpyctrl_sim once per process; later calls reuse it."""
    return load_sim(_CDEF, "pyctrl.simulate")


#: True while a run in the main thread holds SIGINT/SIGTERM (the harness' handlers in front of
#: the caller's): what a fork made then inherits.
_holding_signals = False


def _forget_run_in_child():
    """A controller's fork child (a multiprocessing worker) gets the default SIGINT/SIGTERM.

    The harness' C handlers are already gone in it (csrc/sim/forks.c); this puts Python's table in
    line, so that the handlers the run chained to (KeyboardInterrupt, ``pyctrl simulate``'s SIGTERM
    one) do not come back in the worker: there, Pool.terminate()'s SIGTERM must end it.
    """
    global _holding_signals
    if not _holding_signals:
        return
    _holding_signals = False
    for sig in (signal.SIGINT, signal.SIGTERM):
        try:
            if signal.getsignal(sig) is not signal.SIG_IGN:  # an ignored one stays ignored
                signal.signal(sig, signal.SIG_DFL)
        except (OSError, ValueError):  # not the main thread of the child: nothing to put in line
            pass


if hasattr(os, "register_at_fork"):
    os.register_at_fork(after_in_child=_forget_run_in_child)


class Result:
    """The table a simulation produced: one row per output instant.

    ``names`` are the column names (the first is ``"time"``), ``data`` a
    float64 array of shape (rows, len(names)).  ``result["T_a"]`` is one
    column; ``result.time`` the time column.  ``stats`` holds the solver
    and controller counters of the run ({"steps", "rhs_evals",
    "exchanges"}) when the harness reported them, else None.
    """

    __slots__ = ("names", "data", "stats", "_index")

    def __init__(self, names, data, stats=None):
        names = [str(n) for n in names]
        data = np.asarray(data, dtype=np.float64)
        if data.ndim != 2 or data.shape[1] != len(names):
            raise ValueError(f"Result: data of shape {data.shape} does not match {len(names)} column names")
        self.names = names
        self.data = data
        self.stats = stats
        self._index = {n: i for i, n in enumerate(names)}

    def __getitem__(self, name):
        try:
            return self.data[:, self._index[name]]
        except KeyError:
            raise KeyError(f"no column {name!r} in the result; columns: {', '.join(self.names)}") from None

    def __contains__(self, name):
        return name in self._index

    def __len__(self):
        return self.data.shape[0]

    @property
    def time(self):
        return self["time"] if "time" in self._index else self.data[:, 0]

    def to_csv(self, file):
        """Write the table as CSV (header line of names, values with full precision)."""
        if isinstance(file, (str, os.PathLike)):
            from ._atomic import replacing

            # A path is replaced only once the whole table is written.
            with replacing(file, "w", encoding="utf-8", newline="") as f:
                self.to_csv(f)
            return
        file.write(",".join(self.names) + "\n")
        for row in self.data:
            file.write(",".join(repr(float(v)) for v in row) + "\n")

    def __repr__(self):
        return f"Result({len(self)} rows x {len(self.names)} columns: {', '.join(self.names)})"


def _settings_text(settings):
    if settings is None:
        return None
    if isinstance(settings, str):
        return settings
    if isinstance(settings, dict):
        try:
            return json.dumps(settings, allow_nan=False)
        except (TypeError, ValueError) as e:
            raise TypeError(f"pyctrl.simulate: settings cannot be written as JSON: {e}") from None
    raise TypeError(f"pyctrl.simulate: settings must be a dict, a JSON string or None, "
                    f"got {type(settings).__name__}")


def _params_text(params):
    """{"C_a": 1e6, "Q_h": 4000} -> "C_a=1000000.0,Q_h=4000.0" (what the harness parses)."""
    if params is None:
        return None
    if isinstance(params, str):
        return params
    if not isinstance(params, dict):
        raise TypeError(f"pyctrl.simulate: params must be a dict of name -> number or string, got {type(params).__name__}")
    parts = []
    for name, value in params.items():
        if not isinstance(name, str) or not name or any(c in name for c in ",= \t\n"):
            raise ValueError(f"pyctrl.simulate: parameter name {name!r} is not a plain identifier")
        if isinstance(value, (str, os.PathLike)):
            # A string parameter (a file the model reads, e.g. weather or scenario).
            text = os.fspath(value)
            if "," in text:
                raise ValueError(f"pyctrl.simulate: string parameter {name!r} must not contain ',': {text!r}")
            parts.append(f"{name}={text}")
            continue
        if isinstance(value, bool) or not isinstance(value, (int, float, np.integer, np.floating)):
            raise TypeError(f"pyctrl.simulate: parameter {name!r} must be a number or a string, got {value!r}")
        value = float(value)
        if not math.isfinite(value):
            raise ValueError(f"pyctrl.simulate: parameter {name!r} must be finite, got {value!r}")
        # repr() keeps every digit, so the harness sees exactly this double.
        parts.append(f"{name}={value!r}")
    return ",".join(parts)


def _text(ffi, ptr):
    return "" if ptr == ffi.NULL else ffi.string(ptr).decode("utf-8", "replace")


def _take_result(ffi, lib, handle):
    """Copy a pyctrl_sim_result into a Result (the C memory is freed by the caller)."""
    rows = lib.pyctrl_sim_result_rows(handle)
    cols = lib.pyctrl_sim_result_cols(handle)
    names = [_text(ffi, lib.pyctrl_sim_result_name(handle, j)) for j in range(cols)]
    counters = ffi.new("long[3]")
    stats = None
    if lib.pyctrl_sim_result_stats(handle, counters, counters + 1, counters + 2) == 0:
        stats = {"steps": int(counters[0]), "rhs_evals": int(counters[1]), "exchanges": int(counters[2])}
        for name in ("rejected_steps", "events"):
            if lib.pyctrl_sim_result_counter(handle, name.encode(), counters) == 0:
                stats[name] = int(counters[0])
        stats["integrator"] = _text(ffi, lib.pyctrl_sim_result_integrator(handle))
    if rows <= 0 or cols <= 0:
        return Result(names, np.empty((0, max(cols, 0)), dtype=np.float64), stats)
    buf = ffi.buffer(lib.pyctrl_sim_result_data(handle), rows * cols * ffi.sizeof("double"))
    # .copy(): the buffer dies with the C result.
    data = np.frombuffer(buf, dtype=np.float64).reshape(rows, cols).copy()
    return Result(names, data, stats)


def _cstr(ffi, text, keep):
    if text is None:
        return ffi.NULL
    p = ffi.new("char[]", text.encode("utf-8"))
    keep.append(p)
    return p


def simulate(model, controller, settings=None, *, period, stop_time, start_time=0.0,
             rtol=1e-6, params=None, output=None, hard_stop=False, columns=None, integrator="auto"):
    """Simulate ``model`` under ``controller`` and return the :class:`Result`.

    model      name of a model compiled into pyctrl-sim, e.g. "room" (see :func:`describe`)
    controller "native:<name>" for a C controller, or a Python target:
               "package.module:Name" or a registered name such as "hysteresis";
               Python controllers run in this interpreter
    settings   controller settings: a dict (sent as JSON), JSON text, or None
    period     controller sample period in s; first sample at start_time
    stop_time, start_time  in s
    rtol       relative tolerance of the integrator (atol is 1e-8)
    integrator "auto" (blocks for a model whose states split into independent
               blocks, as the neighbourhood's dwellings, else cvode), "cvode"
               (CVODE BDF over all states) or "blocks" (each block on its own,
               explicit Dormand-Prince 5(4)); see ``pyctrl-sim --help``
    params     model parameter overrides, {"name": value}
    output     if given, the harness also writes the table there (.csv or .mat),
               through a temporary file renamed into place when the run ends:
               a run that fails to start leaves an existing file alone
    hard_stop  for command-line use: a second Ctrl-C (0.2 s or more after the
               first) renames the output, with the rows so far, into place
               and ends the process at once with status 130
    columns    names of the columns to keep in the Result ("time" is always
               kept, first); None keeps all.  A long run's memory is rows x
               columns x 8 bytes; the output file still gets every column.
               A name the model's result lacks is a SimulationError (status 2)

    Raises pyctrl.errors.SimulationError with the harness' error text (for a
    failing Python controller: its exception and traceback); its ``partial``
    attribute holds the rows computed before the failure, or None.

    Ctrl-C (KeyboardInterrupt) stops the run at its next sample instant, or
    at once if a Python controller is busy in exchange (a time.sleep or a
    loop there raises the KeyboardInterrupt): the output file is complete up
    to there, and KeyboardInterrupt is raised with a ``partial`` attribute
    holding the rows computed so far (a Result, or None).  Called from the
    main thread, the harness runs in it, so that a Python controller runs
    where CPython delivers signals; the handlers in force (yours) still run.
    """
    ffi, lib = _load()
    if integrator not in INTEGRATORS:
        raise ValueError(f"pyctrl.simulate: integrator must be one of {', '.join(INTEGRATORS)}, got {integrator!r}")
    settings_text = _settings_text(settings)
    params_text = _params_text(params)
    output_text = None if output is None else os.fspath(output)
    keep = []  # the char[] buffers must outlive the call
    out = ffi.new("pyctrl_sim_result **")
    if columns is not None:
        columns = [str(c) for c in columns]
        bad = [c for c in columns if not c or "," in c]
        if bad:
            raise ValueError(f"pyctrl.simulate: column name {bad[0]!r} is empty or contains ','")
    columns_text = None if columns is None else ",".join(columns)
    args = (_cstr(ffi, str(model), keep), _cstr(ffi, str(controller), keep), _cstr(ffi, settings_text, keep),
            float(start_time), float(stop_time), float(period), float(rtol),
            _cstr(ffi, params_text, keep), _cstr(ffi, output_text, keep), ffi.NULL, ffi.NULL,
            _cstr(ffi, columns_text, keep), out)
    # Process-wide in the harness: set for every run, so none inherits another's.
    if lib.pyctrl_sim_set_integrator(integrator.encode()) != 0:
        raise ValueError(_text(ffi, lib.pyctrl_sim_last_error()))
    rc, message, interrupt = _run_interruptibly(ffi, lib, args, hard_stop)
    handle = out[0]
    result = None
    if handle != ffi.NULL:
        try:
            result = _take_result(ffi, lib, handle)
        finally:
            lib.pyctrl_sim_result_free(handle)
    if interrupt is not None:
        interrupt.partial = result if result is not None and len(result) else None
        raise interrupt
    if rc != 0:
        if not message:
            message = f"pyctrl.simulate: pyctrl_sim_run failed with code {rc} and gave no message"
        error = SimulationError(message, partial=result if result is not None and len(result) else None)
        # 2: bad input found before the run started (argument, parameter, settings).
        error.status = rc
        raise error
    if result is None:
        raise SimulationError("pyctrl.simulate: pyctrl_sim_run succeeded but returned no result")
    return result


def _run_interruptibly(ffi, lib, args, hard_stop):
    """pyctrl_sim_run_columns(*args); returns (rc, message, KeyboardInterrupt or None).

    In the main thread the C handlers of pyctrl_sim_catch_signals() go in
    front of Python's (and call them): the first signal asks the run to stop
    at once, and Python's handler raises KeyboardInterrupt in a Python
    controller's exchange, which the run counts as the stop.  With a C
    controller no Python code runs until the C call returns; the
    KeyboardInterrupt then comes right after it, and is caught here.
    Elsewhere (another thread), signals are not this call's business.
    """
    interrupt = None
    if threading.current_thread() is not threading.main_thread():
        rc = lib.pyctrl_sim_run_columns(*args)
        return rc, _text(ffi, lib.pyctrl_sim_last_error()) if rc != 0 else "", None
    global _holding_signals
    rc = None
    message = ""
    signals = 0
    lib.pyctrl_sim_catch_signals(_SIGNALS_CHAIN | (_SIGNALS_HARD_STOP if hard_stop else 0))
    _holding_signals = True
    try:
        try:
            rc = lib.pyctrl_sim_run_columns(*args)
            message = _text(ffi, lib.pyctrl_sim_last_error()) if rc != 0 else ""
        except KeyboardInterrupt as e:
            interrupt = e
    finally:
        _holding_signals = False
        signals = lib.pyctrl_sim_signal_count()
        lib.pyctrl_sim_release_signals()
    if rc is None:
        # The KeyboardInterrupt came as the call returned: the run saw the
        # stop request first (the C handler runs before Python's).
        rc = _ESTOPPED
    elif rc == _ESTOPPED and interrupt is None and signals > 0:
        # The controller consumed Python's KeyboardInterrupt in exchange.
        interrupt = KeyboardInterrupt()
    return rc, message, interrupt


def describe(model):
    """What pyctrl-sim knows about ``model`` (its inputs, outputs, parameters...), as a dict."""
    ffi, lib = _load()
    ptr = lib.pyctrl_sim_describe(str(model).encode("utf-8"))
    if ptr == ffi.NULL:
        message = _text(ffi, lib.pyctrl_sim_last_error()) or f"pyctrl.describe: unknown model {model!r}"
        raise SimulationError(message)
    text = _text(ffi, ptr)
    try:
        return json.loads(text)
    except json.JSONDecodeError as e:
        raise SimulationError(f"pyctrl.describe: the harness returned invalid JSON for {model!r}: {e}") from None


class _CallableModule(types.ModuleType):
    """Lets ``pyctrl.simulate(...)`` work even after ``import pyctrl.simulate``.

    That import makes the attribute ``simulate`` of the package this module
    instead of the function; calling the module then calls the function.
    """

    def __call__(self, *args, **kwargs):
        return simulate(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
