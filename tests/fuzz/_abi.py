# SPDX-License-Identifier: BSD-3-Clause
"""libpyctrl through ctypes for the fuzz harnesses (tests/fuzz/fuzz_*.py).

Loaded into the fuzzing Python process, libpyctrl uses this interpreter, so
the fuzzer drives the C entry points and the Python resolution/conversion
code behind them in one process; a crash in either ends the run.
"""

from pyctrl import _paths
from pyctrl_fixtures.abi import load_libpyctrl


def load():
    return load_libpyctrl(_paths.libpyctrl_path())


def last_error(lib):
    """The message as text.  Never NULL.  Not necessarily UTF-8: it repeats the
    caller's target bytes as given, so undecodable bytes are replaced."""
    raw = lib.pyctrl_last_error()
    assert raw is not None, "pyctrl_last_error() returned NULL"
    return raw.decode("utf-8", "replace")
