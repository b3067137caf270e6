# SPDX-License-Identifier: BSD-3-Clause
"""The Python half of libpyctrl: what the C embedder calls.

Only construction, the slow path of output conversion and error formatting
live here.  The per-exchange fast path (copy u in, call the bound method,
read y out) is C, in csrc/lib/pyctrl.c.
"""
import math
import numbers
import os

from .errors import ExchangeError
from .targets import load, parse_settings


def new(target, settings_text, nu, ny):
    """Build one controller; returns the tuple the C handle keeps.

    (exchange, close, u_buffer, u_view, allow_nonfinite): ``u_buffer`` is the
    writable float64 array the C side copies inputs into; ``u_view`` is a
    read-only view of it that the controller receives, so a controller cannot
    scribble over the next call's inputs.
    """
    loaded = load(target, parse_settings(settings_text), nu, ny)
    if getattr(loaded.instance, "numpy_inputs", True) is False:
        # A controller that says so gets a read-only memoryview of doubles and
        # the process never imports numpy for it (the Buildings drop-in: its
        # first call costs what Buildings' own does).
        u_buffer = bytearray(8 * nu)  # a builtin: no extension module to load either
        u_view = memoryview(u_buffer).cast("d").toreadonly()
        return (loaded.exchange, loaded.close, u_buffer, u_view, loaded.allow_nonfinite)
    import numpy as np

    u_buffer = np.zeros(nu, dtype=np.float64)
    u_view = u_buffer.view()
    u_view.flags.writeable = False
    return (loaded.exchange, loaded.close, u_buffer, u_view, loaded.allow_nonfinite)


def _describe(value):
    text = repr(value)
    return text if len(text) <= 120 else text[:120] + "..."


def coerce(result, ny):
    """Turn what exchange returned into a float64 array of length ny, or explain why not.

    The C fast path already took flat float64 arrays, lists and tuples of
    floats; this handles the rest (numpy scalars, ints, bools, generators,
    other sequences) and words the errors.
    """
    import numpy as np

    if result is None:
        raise ExchangeError(f"returned None, expected {ny} numbers")
    if isinstance(result, (str, bytes)):
        raise ExchangeError(f"returned a {type(result).__name__} {_describe(result)}, expected {ny} numbers")
    # Not np.isscalar(): it counts memoryview as a scalar, so a memoryview of
    # doubles the C fast path takes would be refused here when it is not
    # exactly float64[ny] (found by tests/fuzz/fuzz_outputs.py).
    if isinstance(result, (numbers.Number, np.generic)) or (isinstance(result, np.ndarray) and result.ndim == 0):
        values = [result]
    elif isinstance(result, np.ndarray):
        if result.ndim != 1:
            raise ExchangeError(
                f"returned an array of shape {result.shape}, expected a flat sequence of {ny} numbers")
        values = result
    else:
        try:
            values = list(result)
        except TypeError:
            raise ExchangeError(
                f"returned a {type(result).__name__} {_describe(result)}, expected a sequence of {ny} numbers") from None
    if len(values) != ny:
        raise ExchangeError(f"returned {len(values)} values, expected {ny}")
    out = np.empty(ny, dtype=np.float64)
    for i, v in enumerate(values):
        # complex: numpy would drop the imaginary part with only a warning.
        if isinstance(v, (str, bytes, complex, np.complexfloating)) or v is None:
            raise ExchangeError(f"output {i} is {_describe(v)} ({type(v).__name__}), not a number")
        try:
            out[i] = float(v)
        except (TypeError, ValueError, OverflowError) as e:
            raise ExchangeError(f"output {i} is {_describe(v)} ({type(v).__name__}), not a number: {e}") from None
    return out


def nonfinite_message(y):
    """Say which outputs are NaN or Inf (called by C after it found one)."""
    bad = [f"y[{i}]={v!r}" for i, v in enumerate(y) if not math.isfinite(v)]
    shown = ", ".join(bad[:8]) + (" ..." if len(bad) > 8 else "")
    return (f"returned a non-finite output ({shown}); fix the controller, or set "
            f"\"pyctrl_allow_nonfinite\": true in its settings to pass NaN/Inf on")


_PLUMBING = tuple(os.path.join(os.path.dirname(os.path.abspath(__file__)), name)
                  for name in ("_embed.py", "targets.py", os.path.join("buildings", "_adapter.py")))


def _user_frames(tb):
    """The traceback without the frames of pyctrl's own plumbing."""
    import traceback  # here, not at the top: a simulation's start-up does not pay for it

    return [f for f in traceback.extract_tb(tb) if not f.filename.startswith(_PLUMBING)]


def format_exception(exc):
    """The exception with its chain and the user's traceback (file and line), as text.

    Frames of pyctrl's resolution code say nothing to the user, so they are
    dropped; an error pyctrl raised itself (a bad target, bad settings, a
    wrong output count) then reads as one line.
    """
    import traceback

    parts = []
    seen = set()
    while exc is not None and id(exc) not in seen:
        seen.add(id(exc))
        frames = _user_frames(exc.__traceback__)
        text = "".join(traceback.format_exception_only(type(exc), exc)).rstrip()
        if frames:
            text = ("Traceback (most recent call last):\n" + "".join(traceback.format_list(frames)) + text)
        parts.append(text)
        if exc.__cause__ is not None:
            parts.append("The above exception was the direct cause of:")
            exc = exc.__cause__
        elif exc.__context__ is not None and not exc.__suppress_context__:
            parts.append("During handling of the above exception, another exception occurred:")
            exc = exc.__context__
        else:
            exc = None
    # Chains are collected newest first; print oldest first like Python does.
    if len(parts) > 1:
        chunks = parts[::2][::-1]
        links = parts[1::2][::-1]
        out = [chunks[0]]
        for link, chunk in zip(links, chunks[1:]):
            out += ["", link, "", chunk]
        return "\n".join(out)
    return parts[0]
