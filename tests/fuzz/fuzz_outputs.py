# SPDX-License-Identifier: BSD-3-Clause
"""Fuzz the output conversion: the C fast paths in pyctrl_exchange and pyctrl._embed.coerce.

A function controller returns an object the fuzzer built (floats, huge
ints, bools, None, strings, bytes, nested lists and tuples, generators,
numpy arrays of any dtype, shape, byte order and stride, array.array and
memoryview buffers, objects whose __float__/__len__/__iter__ lie or raise
KeyboardInterrupt or SystemExit).  The oracle is the Python converter
applied to an identical second copy of the object: the exchange succeeds
exactly when _embed.coerce accepts the object and every value is finite,
then y equals coerce's values bit for bit; on failure y is untouched and
the message says where.  No input may crash the process.

Run: python tests/fuzz/fuzz_outputs.py -max_total_time=30   (see tools/fuzz.sh)
"""
import array
import ctypes
import math
import struct
import sys

import atheris
import numpy as np

with atheris.instrument_imports():
    from pyctrl import _embed

sys.path.insert(0, __file__.rsplit("/", 1)[0])
import _abi  # noqa: E402

LIB = _abi.load()
SENTINEL = -7.25
EXC = [KeyboardInterrupt, SystemExit, ValueError, TypeError, OverflowError, RecursionError, MemoryError]
DTYPES = ["<f8", ">f8", "<f4", ">f4", "<i8", "i4", "u1", "?", "c16", "O", "f2", "<U3", "V8"]


class Lying:
    """A number-like or sequence-like object that misbehaves as told."""

    def __init__(self, how, exc, value, n):
        self.how, self.exc, self.value, self.n = how, exc, value, n

    def __float__(self):
        if self.how == 0:
            raise self.exc("fuzz __float__")
        if self.how == 1:
            return "not a float"  # __float__ returning a non-float
        return self.value

    def __len__(self):
        if self.how == 2:
            raise self.exc("fuzz __len__")
        return self.n

    def __iter__(self):
        if self.how == 3:
            raise self.exc("fuzz __iter__")
        return iter([self.value] * (self.n + (self.how == 4)))  # how 4: length lies

    def __repr__(self):
        if self.how == 5:
            raise self.exc("fuzz __repr__")
        return f"Lying({self.how})"


def build(fdp, depth=0):
    """One object from the fuzzer's bytes; called twice on equal bytes it builds equal objects."""
    kind = fdp.ConsumeIntInRange(0, 14 if depth < 2 else 8)
    if kind == 0:
        return fdp.ConsumeFloat()  # includes NaN, Inf, -0.0, subnormals
    if kind == 1:
        return fdp.ConsumeInt(fdp.ConsumeIntInRange(1, 1100))  # up to ~10^330: overflows a double
    if kind == 2:
        return fdp.ConsumeBool()
    if kind == 3:
        return None
    if kind == 4:
        return fdp.ConsumeUnicodeNoSurrogates(fdp.ConsumeIntInRange(0, 8))
    if kind == 5:
        return fdp.ConsumeBytes(fdp.ConsumeIntInRange(0, 16))
    if kind == 6:
        return np.float32(fdp.ConsumeFloat()) if fdp.ConsumeBool() else np.int64(fdp.ConsumeIntInRange(-9, 9))
    if kind == 7:
        return Lying(fdp.ConsumeIntInRange(0, 6), fdp.PickValueInList(EXC), fdp.ConsumeFloat(),
                     fdp.ConsumeIntInRange(0, 4))
    if kind == 8:
        return complex(fdp.ConsumeFloat(), fdp.ConsumeFloat())
    if kind in (9, 10):
        items = [build(fdp, depth + 1) for _ in range(fdp.ConsumeIntInRange(0, 4))]
        return items if kind == 9 else tuple(items)
    if kind == 11:
        items = [build(fdp, depth + 1) for _ in range(fdp.ConsumeIntInRange(0, 4))]
        return (v for v in items)
    if kind == 12:  # numpy array: dtype, shape, stride, byte order, 0-d
        dtype = np.dtype(fdp.PickValueInList(DTYPES))
        shape = tuple(fdp.ConsumeIntInRange(0, 3) for _ in range(fdp.ConsumeIntInRange(0, 3)))
        n = int(np.prod(shape)) if shape else 1
        raw = fdp.ConsumeBytes(n * dtype.itemsize * 2)
        raw = raw + b"\0" * (n * dtype.itemsize * 2 - len(raw))
        if dtype.kind == "O":
            a = np.array([fdp.ConsumeFloat() for _ in range(2 * n)], dtype=object)
        else:
            a = np.frombuffer(raw, dtype=dtype).copy()
        a = a[::2] if fdp.ConsumeBool() else a[:n]
        return a[:n].reshape(shape) if a.size >= n else a
    if kind == 13:  # buffers that are not numpy
        n = fdp.ConsumeIntInRange(0, 4)
        vals = [fdp.ConsumeFloat() for _ in range(n)]
        pick = fdp.ConsumeIntInRange(0, 3)
        if pick == 0:
            return array.array("d", vals)
        if pick == 1:
            return array.array("f", vals)
        if pick == 2:
            return memoryview(struct.pack(f"{n}d", *vals)).cast("B").cast("d")
        return bytearray(struct.pack(f"{n}d", *vals))
    return Lying(fdp.ConsumeIntInRange(0, 6), fdp.PickValueInList(EXC), fdp.ConsumeFloat(),
                 fdp.ConsumeIntInRange(0, 4))


CURRENT = {"data": b""}


def controller(t, u):
    """The target: rebuilds the fuzzer's object from the current input."""
    fdp = atheris.FuzzedDataProvider(CURRENT["data"])
    fdp.ConsumeIntInRange(0, 4)  # ny, consumed the same way as in TestOneInput
    fdp.ConsumeBool()
    return build(fdp)


sys.modules.setdefault("pyctrl_fuzz_outputs", sys.modules[__name__])
HANDLES = {}


def handle(ny, allow):
    key = (ny, allow)
    if key not in HANDLES:
        settings = b'{"pyctrl_allow_nonfinite": true}' if allow else b""
        # A function target takes no settings; a class wrapper is not needed for the default.
        target = b"pyctrl_fuzz_outputs:Wrapped" if allow else b"pyctrl_fuzz_outputs:controller"
        HANDLES[key] = LIB.pyctrl_new(target, settings, 0, ny)
        assert HANDLES[key], _abi.last_error(LIB)
    return HANDLES[key]


class Wrapped:
    def exchange(self, t, u):
        return controller(t, u)


def same(a, b):
    return struct.pack("d", a) == struct.pack("d", b) or (math.isnan(a) and math.isnan(b))


def TestOneInput(data):
    CURRENT["data"] = data
    fdp = atheris.FuzzedDataProvider(data)
    ny = fdp.ConsumeIntInRange(0, 4)
    allow = fdp.ConsumeBool()
    try:
        expected = _embed.coerce(build(fdp), ny)
    except BaseException:  # noqa: B036 - KeyboardInterrupt/SystemExit from a Lying object are expected
        expected = None
    ok_expected = expected is not None and (allow or all(math.isfinite(v) for v in expected))
    y = (ctypes.c_double * max(ny, 1))(*([SENTINEL] * max(ny, 1)))
    rc = LIB.pyctrl_exchange(handle(ny, allow), 12.5, None, 0, y, ny)
    if rc == 0:
        assert ok_expected, f"C accepted what coerce refuses (ny={ny}): {list(y)[:ny]}"
        for i in range(ny):
            assert same(y[i], expected[i]), f"y[{i}]={y[i]!r}, coerce gives {expected[i]!r}"
    else:
        msg = _abi.last_error(LIB)
        assert " at t=12.5 s: " in msg, msg
        assert all(y[i] == SENTINEL for i in range(ny)), "outputs touched on failure"
        assert not ok_expected, f"C refused what coerce accepts ({list(expected)}): {msg}"


if __name__ == "__main__":
    atheris.Setup(sys.argv, TestOneInput)
    atheris.Fuzz()
