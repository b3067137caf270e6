# SPDX-License-Identifier: BSD-3-Clause
"""libpyctrl through ctypes for the fuzz harnesses (tests/fuzz/fuzz_*.py).

Loaded into the fuzzing Python process, libpyctrl uses this interpreter, so
the fuzzer drives the C entry points and the Python resolution/conversion
code behind them in one process; a crash in either ends the run.
"""
import ctypes

from pyctrl import _paths


def load():
    lib = ctypes.CDLL(str(_paths.libpyctrl_path()))
    lib.pyctrl_new.restype = ctypes.c_void_p
    lib.pyctrl_new.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_int, ctypes.c_int]
    lib.pyctrl_exchange.restype = ctypes.c_int
    lib.pyctrl_exchange.argtypes = [ctypes.c_void_p, ctypes.c_double, ctypes.POINTER(ctypes.c_double),
                                    ctypes.c_int, ctypes.POINTER(ctypes.c_double), ctypes.c_int]
    lib.pyctrl_last_error.restype = ctypes.c_char_p
    lib.pyctrl_free.argtypes = [ctypes.c_void_p]
    lib.pyctrl_debug_live_handles.restype = ctypes.c_int
    return lib


def last_error(lib):
    """The message as text.  Never NULL.  Not necessarily UTF-8: it repeats the
    caller's target bytes as given, so undecodable bytes are replaced."""
    raw = lib.pyctrl_last_error()
    assert raw is not None, "pyctrl_last_error() returned NULL"
    return raw.decode("utf-8", "replace")
