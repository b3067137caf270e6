# SPDX-License-Identifier: BSD-3-Clause
"""Loading libpyctrl_sim through cffi (ABI mode), once per declaration set.

cffi's ABI mode trusts the declarations it is given, so each caller's cdef
must match csrc/include/*.h: tests/test_abi_agreement.py checks that every
declared function is in a header with the same signature.
"""
import threading

from . import _paths

_lock = threading.Lock()
_loaded = {}


def load_sim(cdef, who):
    """(ffi, lib) for libpyctrl_sim with these declarations; ``who`` names the caller in errors."""
    with _lock:
        if cdef not in _loaded:
            import cffi

            path = _paths.libpyctrl_sim_path()
            ffi = cffi.FFI()
            ffi.cdef(cdef)
            try:
                lib = ffi.dlopen(str(path))
            except OSError as e:
                raise OSError(f"{who}: cannot load {path}: {e}") from e
            _loaded[cdef] = (ffi, lib)
        return _loaded[cdef]
