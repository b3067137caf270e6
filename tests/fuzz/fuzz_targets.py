# SPDX-License-Identifier: BSD-3-Clause
"""Fuzz target and settings parsing through pyctrl_new (C) and pyctrl.targets (Python).

Each input becomes one pyctrl_new(target, settings, nu, ny) call, then, if
a handle came back, a few exchanges and pyctrl_free.  Properties checked:
no crash; NULL comes with a non-empty message naming pyctrl; a handle
exchanges or fails with a message; every handle is freed (live count 0).

Targets are built so that the fuzzer cannot import arbitrary modules (an
import can have side effects: ``antigravity`` opens a browser): the module
part is one of the fixture/pyctrl modules or a name that cannot exist, and
attribute paths have no dots.  Fixture controllers that sleep or spin
(Sleeper, HoldsGIL*) are skipped: they would only make the run slow.

Run: python tests/fuzz/fuzz_targets.py -max_total_time=30   (see tools/fuzz.sh)
"""
import ctypes
import json
import sys

import atheris

with atheris.instrument_imports():
    import pyctrl._embed  # noqa: F401  (instrumented: the code pyctrl_new runs)
    import pyctrl.targets

sys.path.insert(0, __file__.rsplit("/", 1)[0])
import _abi  # noqa: E402

LIB = _abi.load()
MODULES = ["pyctrl_fixtures.core", "pyctrl_fixtures.faulty", "pyctrl.controllers", "pyctrl_fuzz_absent",
           "pyctrl_fixtures", ""]
NAMES = ["Counter", "echo", "Declared", "RaisesInInit", "RaisesInExchange", "RaisesInClose", "Returns",
         "AllowsNonfinite", "read_marker", "Hysteresis", "KeyboardInterrupts", "SystemExits", "CallsSysExit",
         "Recurses", "Prints", "RaisesUnprintable", "CloseRaises", "InitRaises", "np", "sys", "IMPORTS", ""]
SLOW = ("Sleeper", "HoldsGIL")
KEYS = ["start", "kind", "fail_at", "every", "low", "high", "initial", "code", "pyctrl_allow_nonfinite",
        "pyctrl_other", "gain", ""]
EXTREME = [0, 1, -1, 2, 3, 1000000, 1000001, 2**31 - 1, -2**31]
IDENT = "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ_0123456789"


def ident(fdp, n):
    raw = fdp.ConsumeBytes(n)
    return "".join(IDENT[b % len(IDENT)] for b in raw)


def make_target(fdp):
    mode = fdp.ConsumeIntInRange(0, 4)
    if mode == 0:  # free text without a colon: the registry path
        return fdp.ConsumeBytes(fdp.ConsumeIntInRange(0, 40)).replace(b":", b"")
    if mode == 1:  # known module, known or fuzzed attribute
        name = fdp.PickValueInList(NAMES) if fdp.ConsumeBool() else ident(fdp, fdp.ConsumeIntInRange(0, 12))
        return f"{fdp.PickValueInList(MODULES)}:{name}".encode()
    if mode == 2:  # a module that cannot exist, fuzzed punctuation around the colon
        seps = [":", "::", " : ", ":.", ".:", ": ", ""]
        return (f"pyctrl_fuzz_absent_{ident(fdp, 6)}{fdp.PickValueInList(seps)}{ident(fdp, 6)}").encode()
    if mode == 3:  # colon edge cases with fuzzed bytes (no module can be named by them: no dots, odd chars)
        text = fdp.ConsumeBytes(fdp.ConsumeIntInRange(0, 12)).replace(b".", b"")
        return fdp.PickValueInList([b":", b":" + text, text + b":", b"\x00" + text])
    return fdp.PickValueInList([b"hysteresis", b" hysteresis ", b"pyctrl.controllers:Hysteresis", b"HYSTERESIS"])


def make_value(fdp, depth=0):
    kind = fdp.ConsumeIntInRange(0, 9 if depth < 2 else 6)
    if kind == 0:
        return fdp.ConsumeRegularFloat()
    if kind == 1:
        return fdp.ConsumeInt(fdp.ConsumeIntInRange(1, 80))
    if kind == 2:
        return fdp.ConsumeBool()
    if kind == 3:
        return None
    if kind == 4:
        return fdp.ConsumeUnicodeNoSurrogates(fdp.ConsumeIntInRange(0, 20))
    if kind == 5:
        return fdp.PickValueInList(["list", "tuple", "ints", "bools", "numpy_scalars", "array", "float32_array",
                                    "strided", "generator", "huge", "huge_int", "2d", "none", "three", "string",
                                    "nan", "inf", "KeyboardInterrupt", "SystemExit", "RecursionError", "OSError"])
    if kind == 6:
        return fdp.ConsumeProbability() * 1e4
    if kind == 7:
        return [make_value(fdp, depth + 1) for _ in range(fdp.ConsumeIntInRange(0, 3))]
    return {fdp.PickValueInList(KEYS): make_value(fdp, depth + 1) for _ in range(fdp.ConsumeIntInRange(0, 3))}


def make_settings(fdp):
    mode = fdp.ConsumeIntInRange(0, 3)
    if mode == 0:
        return None
    if mode == 1:  # arbitrary bytes: JSON errors, invalid UTF-8, NUL cuts the C string
        return fdp.ConsumeBytes(fdp.ConsumeIntInRange(0, 60))
    settings = {fdp.PickValueInList(KEYS): make_value(fdp) for _ in range(fdp.ConsumeIntInRange(0, 4))}
    text = json.dumps(settings if mode == 2 else list(settings.values()))
    return text.encode()


def size(fdp):
    return fdp.PickValueInList(EXTREME) if fdp.ConsumeIntInRange(0, 7) == 0 else fdp.ConsumeIntInRange(0, 4)


def TestOneInput(data):
    fdp = atheris.FuzzedDataProvider(data)
    target = make_target(fdp)
    settings = make_settings(fdp)
    nu, ny = size(fdp), size(fdp)
    if any(s.encode() in target for s in SLOW):
        return
    h = LIB.pyctrl_new(target, settings, nu, ny)
    msg = _abi.last_error(LIB)
    if not h:
        assert msg.startswith("pyctrl"), f"NULL handle without a pyctrl message: {msg!r}"
        return
    assert 0 <= nu <= 1000000 and 0 <= ny <= 1000000, f"accepted nu={nu} ny={ny}"
    u = (ctypes.c_double * max(nu, 1))(*([20.5] * max(nu, 1)))
    y = (ctypes.c_double * max(ny, 1))()
    for k in range(fdp.ConsumeIntInRange(0, 3)):
        rc = LIB.pyctrl_exchange(h, fdp.ConsumeRegularFloat(), u, nu, y, ny)
        if rc != 0:
            m = _abi.last_error(LIB)
            assert m.startswith("pyctrl: ") and " at t=" in m, f"exchange failed without a message: {m!r}"
    LIB.pyctrl_free(h)
    assert LIB.pyctrl_debug_live_handles() == 0


if __name__ == "__main__":
    atheris.Setup(sys.argv, TestOneInput)
    atheris.Fuzz()
