# SPDX-License-Identifier: BSD-3-Clause
"""One controller call in a fresh interpreter: the Python side of benchmark method 3.

``python -m pyctrl.bench.onecall STATEFILE TARGET SETTINGS NY t u0 u1 ...``

The ``spawn:<target>`` controller of pyctrl-sim (csrc/sim/spawn_controller.c)
runs this once per exchange, as the Modelica Buildings library's external C
function did in 2015: the interpreter starts, restores the controller from
STATEFILE (a pickle; the first call, when the file does not exist yet,
constructs TARGET with the JSON SETTINGS and checks it against NY outputs), calls ``exchange(t, u)``, saves the
object back and prints the outputs, space-separated with full precision, on
standard output.  Errors go to standard error with a non-zero exit status.

Only what a call needs is imported: the cost being measured is the
interpreter's start plus the controller's own imports (numpy for Hysteresis),
and anything more would inflate it.
"""
import json
import os
import pickle
import sys


def call(state_file, target, settings_json, ny, t, u):
    """Restore (or construct), exchange once, save; returns the outputs as floats."""
    import numpy as np

    from pyctrl import targets

    if os.path.exists(state_file):
        with open(state_file, "rb") as f:
            saved = pickle.load(f)
        if saved["target"] != target:
            raise RuntimeError(f"onecall: {state_file} holds a {saved['target']!r} controller, not {target!r}")
        instance = saved["instance"]
        exchange = instance.exchange if instance is not None else targets.resolve(target)
    else:
        settings = json.loads(settings_json) if settings_json else {}
        if not isinstance(settings, dict):
            raise RuntimeError(f"onecall: SETTINGS must be a JSON object, got {settings_json!r}")
        loaded = targets.load(target, settings, len(u), ny)
        instance, exchange = loaded.instance, loaded.exchange
    # The same read-only float64 array libpyctrl hands to exchange().
    view = np.array(u, dtype=np.float64)
    view.flags.writeable = False
    y = [float(v) for v in exchange(float(t), view)]
    # Write then rename: a crash mid-write must not leave half a state.
    partial = state_file + ".tmp"
    with open(partial, "wb") as f:
        pickle.dump({"target": target, "instance": instance}, f, protocol=pickle.HIGHEST_PROTOCOL)
    os.replace(partial, state_file)
    return y


def main(argv=None):
    argv = sys.argv[1:] if argv is None else list(argv)
    if len(argv) < 5:
        print("usage: python -m pyctrl.bench.onecall STATEFILE TARGET SETTINGS NY t [u ...]", file=sys.stderr)
        return 2
    state_file, target, settings_json = argv[0], argv[1], argv[2]
    try:
        ny = int(argv[3])
        t = float(argv[4])
        u = [float(v) for v in argv[5:]]
    except ValueError as e:
        print(f"onecall: NY, t and u must be numbers: {e}", file=sys.stderr)
        return 2
    y = call(state_file, target, settings_json, ny, t, u)
    if len(y) != ny:
        print(f"onecall: {target!r} returned {len(y)} outputs, expected {ny}", file=sys.stderr)
        return 1
    sys.stdout.write(" ".join(repr(v) for v in y) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
