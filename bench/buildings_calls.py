#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""Buildings' own Python coupling, pyctrl's drop-in for it and the PyCtrl block, on one model (issue 21).

    python bench/buildings_calls.py --buildings DIR [--calls 10000,100000,1000000] [--output out/buildings_calls]

DIR is a folder holding Buildings/package.mo (``bash ../shared/tools/buildings/install.sh PREFIX`` prints
one); Buildings' own library is compiled into its Resources/Library/x86_64-linux for the Python 3.12 of
$PYCTRL_BUILDINGS_PYTHON (give a copy of Buildings of its own, not one other runs share).

The model is PyCtrl.Examples.HysteresisRoom at a 60 s step (pyctrl.bench.omc), under four controllers:
omc_native (the hysteresis in Modelica: the baseline), omc_pyctrl (PyCtrl.Blocks.SampledController),
omc_buildings (the same law in Python through Buildings.Utilities.IO.Python_3_12 and Buildings' own
library), omc_dropin (the same model and Python, through pyctrl's drop-in) and omc_buildings_nopython
(the same Modelica block over bench/buildings_null.c, the law in C: what Buildings' Modelica side costs
without Python, so that "Python cost" = a method less this one).  Each executable is built once; then,
in one run:

- start-up: a 2-call run of each, three times; start-up = the median of (init + loop) less omc_native's
  (Buildings and the drop-in start Python at their first call, PyCtrl at initialisation);
- for each N: one run of N calls; per call = ((init + loop) less omc_native's less the start-up) / N, in
  omc's real-time timers, and the CPU slope between consecutive N (the process's user + system time,
  less omc_native's, over the difference in calls), which cancels every start-up; max RSS by
  /usr/bin/time -v.

Each result is appended to DIR/buildings_calls.json as soon as it is measured, so a long run that is
stopped keeps what it measured.  The largest N of omc_buildings takes the longest (half an hour at 10^6
on a loaded machine): it runs last.
"""
import argparse
import json
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

METHODS = ("omc_native", "omc_pyctrl", "omc_buildings", "omc_dropin", "omc_buildings_nopython")
STEP = 60.0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--buildings", help="the folder holding Buildings/package.mo")
    ap.add_argument("--calls", default="10000,100000,1000000")
    ap.add_argument("--methods", default=",".join(METHODS))
    ap.add_argument("--output", default="out/buildings_calls")
    ap.add_argument("--startup-repeat", type=int, default=3)
    ap.add_argument("--summarise", metavar="JSON", default=None,
                    help="only print the table of a buildings_calls.json (of a run that was stopped, too)")
    args = ap.parse_args(argv)
    if args.summarise:
        report = json.loads(Path(args.summarise).read_text())
        print(format_table(summarise(report)))
        return 0
    calls = [int(float(x)) for x in args.calls.split(",")]
    methods = [m for m in args.methods.split(",") if m]
    if "omc_native" not in methods or any(m not in METHODS for m in methods):
        print(f"buildings_calls: --methods must include omc_native and be among {', '.join(METHODS)}",
              file=sys.stderr)
        return 2
    if not args.buildings:
        print("buildings_calls: --buildings DIR is needed", file=sys.stderr)
        return 2
    package = Path(args.buildings).expanduser().resolve() / "Buildings" / "package.mo"
    if not package.is_file():
        print(f"buildings_calls: {package} not found", file=sys.stderr)
        return 2
    os.environ["PYCTRL_BUILDINGS_LIBRARY"] = str(package)

    from pyctrl.bench import omc

    out = Path(args.output).resolve()
    out.mkdir(parents=True, exist_ok=True)
    if os.environ.get("PYTHONDONTWRITEBYTECODE"):
        # Then every start compiles pyctrl's modules from source, which an installed pyctrl
        # (byte-compiled by pip) never does: the start-up figures would be too high.
        print("buildings_calls: warning: PYTHONDONTWRITEBYTECODE is set; unset it (and byte-compile "
              "pyctrl: python -m compileall) for start-up figures an installed pyctrl gives", file=sys.stderr)
    if "omc_buildings" in methods:
        lib = package.parent / "Resources" / "Library" / "x86_64-linux" / omc.BUILDINGS_LIB
        if not lib.is_file():
            print(f"building Buildings' own library: {omc.build_buildings_library(package)}", file=sys.stderr)
    log = lambda t: print(t, file=sys.stderr, flush=True)  # noqa: E731
    exes = {}
    for m in methods:
        if m == "omc_buildings_nopython":
            home = out / "nopython_home"
            dest = home / ".openmodelica" / "binaries" / "Buildings"
            dest.mkdir(parents=True, exist_ok=True)
            src = Path(__file__).resolve().parent / "buildings_null.c"
            subprocess.run([os.environ.get("CC", "cc"), "-std=c99", "-O2", "-fPIC", "-shared", "-Wall", "-Werror",
                            "-o", str(dest / omc.BUILDINGS_LIB), str(src)], check=True)
            # -lpython3.12 must resolve to something: a linker script with nothing in it that is needed.
            (dest / "libpython3.12.so").write_text("INPUT(AS_NEEDED(-lc))\n")
            exes[m] = omc.compile_model("room", omc.DROPIN, out / "omc" / f"room_{m}", None, 1e-6, log=log,
                                        buildings_home=home)
        else:
            exes[m] = omc.compile_model("room", m, out / "omc" / f"room_{m}", None, 1e-6, log=log)
    report_path = out / "buildings_calls.json"
    report = {"model": "PyCtrl.Examples.HysteresisRoom", "step_s": STEP, "calls": calls, "methods": methods,
              "pythondontwritebytecode": os.environ.get("PYTHONDONTWRITEBYTECODE", ""),
              "started": time.strftime("%Y-%m-%d %H:%M:%S %Z"), "runs": [], "loadavg": []}

    def run(method, n):
        stop = (n - 1) * STEP
        res = out / f"room_{method}_{n}.mat"
        rss_file = out / f"room_{method}_{n}.time"
        wall, stats, _ = omc.run_executable(exes[method], STEP, stop, 1e-6, res,
                                            wrap=["/usr/bin/time", "-v", "-o", str(rss_file)],
                                            output_step=stop / 1000.0, flags=("-noEventEmit",))
        ph = omc.phases(stats)
        row = {"method": method, "calls": n, "wall_s": wall, "max_rss_mb": omc._max_rss_mb(rss_file), **ph}
        res.unlink()
        report["runs"].append(row)
        report["loadavg"].append(os.getloadavg()[0])
        report_path.write_text(json.dumps(report, indent=1))
        log(f"{method:14s} {n:8d} calls: init {ph['init_s']:.3f} s, loop {ph['loop_s']:.3f} s, "
            f"cpu {ph['cpu_s']:.3f} s, RSS {row['max_rss_mb']:.1f} MB")
        return row

    for _ in range(args.startup_repeat):
        for m in methods:
            run(m, 2)
    # Buildings' own library is the slowest by far at large N: all the others first.
    order = [(n, m) for n in calls for m in methods if not (m == "omc_buildings" and n == max(calls))]
    if "omc_buildings" in methods:
        order.append((max(calls), "omc_buildings"))
    for n, m in order:
        run(m, n)
    report["finished"] = time.strftime("%Y-%m-%d %H:%M:%S %Z")
    report["summary"] = summarise(report)
    report_path.write_text(json.dumps(report, indent=1))
    print(format_table(report["summary"]))
    return 0


def summarise(report):
    runs = report["runs"]

    def med(method, n, key):
        vals = [r[key] for r in runs if r["method"] == method and r["calls"] == n]
        return statistics.median(vals) if vals else None

    busy = lambda m, n: med(m, n, "init_s") + med(m, n, "loop_s")  # noqa: E731
    rows = []
    calls = sorted({r["calls"] for r in runs if r["calls"] > 2})
    for m in report["methods"]:
        startup = busy(m, 2) - busy("omc_native", 2)
        prev = None
        for n in calls:
            if med(m, n, "loop_s") is None:
                continue
            per_call = (busy(m, n) - busy("omc_native", n) - startup) / n * 1e6
            slope = None
            if prev is not None:
                slope = ((med(m, n, "cpu_s") - med(m, prev, "cpu_s"))
                         - (med("omc_native", n, "cpu_s") - med("omc_native", prev, "cpu_s"))) / (n - prev) * 1e6
            python = python_cpu = None
            if "omc_buildings_nopython" in report["methods"] and m in ("omc_buildings", "omc_dropin") \
                    and med("omc_buildings_nopython", n, "loop_s") is not None:
                startup_np = busy("omc_buildings_nopython", 2) - busy("omc_native", 2)
                python = ((busy(m, n) - startup) - (busy("omc_buildings_nopython", n) - startup_np)) / n * 1e6
                # The same in CPU time (user + system), which other work on the machine disturbs less.
                np_ = "omc_buildings_nopython"
                python_cpu = ((med(m, n, "cpu_s") - med(m, 2, "cpu_s"))
                              - (med(np_, n, "cpu_s") - med(np_, 2, "cpu_s"))) / n * 1e6
            rows.append({"method": m, "calls": n, "startup_s": startup, "busy_s": busy(m, n),
                         "python_us_per_call": python, "python_cpu_us_per_call": python_cpu,
                         "cpu_s": med(m, n, "cpu_s"),
                         "us_per_call": per_call, "cpu_slope_us": slope, "cpu_slope_from": prev,
                         "max_rss_mb": med(m, n, "max_rss_mb"), "wall_s": med(m, n, "wall_s")})
            prev = n
    return rows


def format_table(rows):
    lines = ["| calls | method | start-up (s) | init + loop (s) | µs per call over omc_native, start-up apart | "
             "Python µs per call (over omc_buildings_nopython): real, CPU | CPU (s) | "
             "CPU slope (µs per call over omc_native) | max RSS (MB) |", "|---|---|---|---|---|---|---|---|---|"]
    for r in sorted(rows, key=lambda r: (r["calls"], METHODS.index(r["method"]))):
        slope = "-" if r["cpu_slope_us"] is None else f"{r['cpu_slope_us']:.2f} ({r['cpu_slope_from']:,}→{r['calls']:,})"
        rss = "-" if r["max_rss_mb"] is None else f"{r['max_rss_mb']:.1f}"
        py = "-" if r.get("python_us_per_call") is None else \
            f"{r['python_us_per_call']:.2f}, {r['python_cpu_us_per_call']:.2f}"
        lines.append(f"| {r['calls']:,} | {r['method']} | {r['startup_s']:.3f} | {r['busy_s']:.3f} | "
                     f"{r['us_per_call']:.2f} | {py} | {r['cpu_s']:.3f} | {slope} | {rss} |")
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
