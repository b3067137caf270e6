# SPDX-License-Identifier: BSD-3-Clause
"""What PyCtrl costs inside OpenModelica, counted in instructions instead of seconds.

The timed goals of the OpenModelica benchmark (omc_pyctrl / omc_native <= 1.02 in simulation +
event handling at a 60 s step, and <= 1 us per call over omc_native on HysteresisRoom) ask for
differences of 1-2 %, while one run of the same executable varies by 10-20 % from run to run on
this kind of shared virtual machine, quiet or not.  The number of instructions a run executes
does not vary: this script runs each executable under valgrind (cachegrind, no cache
simulation, which counts every instruction retired in user space, the embedded Python's
included) and reports

  per call    (I(N2) - I(N1)) of omc_pyctrl minus the same of omc_native, over N2 - N1 calls:
              the instructions PyCtrl adds per call, the start-up (interpreter, imports) and the
              result file cancelling out (HysteresisRoom, 10^4 and 10^5 calls at 60 s);
  loop ratio  (I(2 days) - I(1 day)) of omc_pyctrl over the same of omc_native: the ratio of
              the loop's instructions, the initialisation cancelling out (building, hydronic).

Keep the lengths long (the defaults): omc's garbage collector runs in lumps of millions of
instructions, so over a few thousand calls the difference can come out at any sign (200 -> 2000
-> 4000 room calls gave +5,483 and then -11,605 instructions per call); from 10^4 calls on the
lumps average out (5,823 from 10^4 to 10^5, 6,256 from 10^5 to 10^6).

An instruction is not a fixed time (cache misses, branch mispredictions), so these figures say
how much work the coupling adds, not exactly how long it takes; the timed runs of `pyctrl bench
coupling` and `pyctrl bench calls` stay the measure of time.  The executables are compiled as
the benchmark compiles them (pyctrl.bench.omc).

Usage: python bench/omc_instructions.py [--models room,building,hydronic] [--room-calls 10000,100000]
                                         [--output DIR]
Needs omc (tools/omc.sh or ../shared/tools/openmodelica) and valgrind.
"""
import argparse
import json
import re
import shutil
import sys
import time
from pathlib import Path

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO / "python"))

from pyctrl.bench import omc  # noqa: E402

METHODS = ("omc_native", "omc_pyctrl")
RTOL = 1e-6
# (step, [N1, N2] as numbers of samples): the room at the per-call lengths of `bench calls`,
# the buildings one and two days at the 60 s step of the goal.
PLAN = {"room": (60.0, (10_000, 100_000)), "building": (60.0, (1441, 2881)), "hydronic": (60.0, (1441, 2881))}


def instructions(ex, step, samples, folder):
    """Instructions retired by one run of ``ex`` over ``samples`` samples (valgrind's I refs)."""
    log = folder / f"{ex.model}_{ex.method}_{samples}.vg"
    wrap = ["valgrind", "--tool=cachegrind", "--cache-sim=no", "--cachegrind-out-file=/dev/null",
            f"--log-file={log}"]
    res = folder / f"{ex.model}_{ex.method}_{samples}.mat"
    stop = (samples - 1) * step
    # One result row per 1000th of the run and no event rows, so that writing the result costs
    # the same for both lengths (as in `bench calls`).
    wall, stats, _ = omc.run_executable(ex, step, stop, RTOL, res, wrap=wrap, output_step=stop / 1000.0,
                                        flags=("-noEventEmit",))
    res.unlink()
    m = re.search(r"I\s+refs:\s+([\d,]+)", log.read_text())
    if not m:
        raise RuntimeError(f"no instruction count in {log}")
    return int(m.group(1).replace(",", "")), wall, stats


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--models", default="room,building,hydronic")
    ap.add_argument("--room-calls", default="10000,100000", metavar="N1,N2,...",
                    help="HysteresisRoom lengths in calls (default 10000,100000); each pair of neighbours "
                         "gives a cost per call")
    ap.add_argument("--output", default="out/omc_instructions")
    args = ap.parse_args(argv)
    try:
        room_calls = tuple(int(n) for n in args.room_calls.split(","))
    except ValueError:
        room_calls = ()
    if len(room_calls) < 2 or any(n < 2 for n in room_calls) or list(room_calls) != sorted(set(room_calls)):
        print(f"omc_instructions: --room-calls must be two or more increasing whole numbers >= 2, got "
              f"{args.room_calls!r}", file=sys.stderr)
        return 2
    plan = dict(PLAN, room=(PLAN["room"][0], room_calls))
    models = [m for m in args.models.split(",") if m]
    bad = [m for m in models if m not in PLAN]
    if bad:
        print(f"omc_instructions: unknown model(s) {', '.join(bad)}; known: {', '.join(PLAN)}", file=sys.stderr)
        return 2
    if shutil.which("valgrind") is None:
        print("omc_instructions: valgrind is not installed (apt-get install valgrind)", file=sys.stderr)
        return 2
    folder = Path(args.output).resolve()
    folder.mkdir(parents=True, exist_ok=True)
    report = {"rtol": RTOL, "models": {}}
    for model in models:
        step, lengths = plan[model]
        counts = {}
        for method in METHODS:
            ex = omc.compile_model(model, method, folder / "omc" / f"{model}_{method}", None, RTOL,
                                   log=lambda s: print(s, flush=True))
            for n in lengths:
                t0 = time.perf_counter()
                i, _, stats = instructions(ex, step, n, folder)
                counts[(method, n)] = i
                print(f"{model:9s} {method:11s} {n:7d} samples: {i:15,d} instructions "
                      f"({time.perf_counter() - t0:.0f} s under valgrind, {stats.get('time events', 0):.0f} "
                      f"time events)", flush=True)
        pairs = []
        for n1, n2 in zip(lengths, lengths[1:]):
            loop = {m: counts[(m, n2)] - counts[(m, n1)] for m in METHODS}
            extra = (loop["omc_pyctrl"] - loop["omc_native"]) / (n2 - n1)
            pairs.append({"samples": [n1, n2], "loop_instructions": loop,
                          "loop_ratio_pyctrl_over_native": loop["omc_pyctrl"] / loop["omc_native"],
                          "instructions_per_call_over_native": extra,
                          "start_instructions_over_native": (counts[("omc_pyctrl", n1)] -
                                                             counts[("omc_native", n1)] - extra * n1)})
            print(f"{model} {n1}->{n2}: loop ratio omc_pyctrl/omc_native "
                  f"{pairs[-1]['loop_ratio_pyctrl_over_native']:.4f}, {extra:,.0f} instructions per call over "
                  f"omc_native, start-up {pairs[-1]['start_instructions_over_native'] / 1e6:,.0f} M instructions",
                  flush=True)
        report["models"][model] = {"step_s": step, "samples": list(lengths),
                                   "instructions": {f"{m} {n}": counts[(m, n)] for m in METHODS for n in lengths},
                                   "pairs": pairs}
    (folder / "omc_instructions.json").write_text(json.dumps(report, indent=2))
    print(f"written {folder / 'omc_instructions.json'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
