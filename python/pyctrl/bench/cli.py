# SPDX-License-Identifier: BSD-3-Clause
"""``pyctrl bench coupling`` and ``pyctrl bench micro``: the command-line face of :mod:`pyctrl.bench`."""
import argparse
import sys
from pathlib import Path

from ..cli import Command


def _floats(text):
    try:
        values = [float(v) for v in text.split(",") if v.strip()]
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected numbers separated by commas, got {text!r}") from None
    if not values:
        raise argparse.ArgumentTypeError("expected at least one number")
    return values


def _names(text):
    values = [v.strip() for v in text.split(",") if v.strip()]
    if not values:
        raise argparse.ArgumentTypeError("expected at least one name")
    return values


def _configure(parser):
    sub = parser.add_subparsers(dest="bench_command", metavar="BENCHMARK", title="benchmarks")
    sub.required = True
    from . import DEFAULT_METHODS, DEFAULT_MODELS, DEFAULT_STEPS

    p = sub.add_parser(
        "coupling", help="simulation time vs communication step for every coupling method (paper Figs. 1, 3, 4)",
        description="Simulate the building and hydronic models under a 20/21 degC hysteresis with every coupling "
                    "method (native C, pyctrl, a new interpreter per call, FMU + fmpy, process restart per step, "
                    "and in OpenModelica: the hysteresis in Modelica, through PyCtrl, through the Buildings "
                    "library) at each communication step, interleaved, and write DIR/coupling.csv, "
                    "DIR/coupling.json, DIR/coupling_<model>.png and DIR/figure1.png. The omc methods need omc "
                    "(and for omc_buildings $PYCTRL_BUILDINGS_LIBRARY, see pyctrl.bench.omc); where they cannot "
                    "run they are skipped with a message.")
    p.add_argument("--days", type=float, default=7.0, help="simulated days per run (default 7)")
    p.add_argument("--steps", type=_floats, default=list(DEFAULT_STEPS), metavar="S,S,...",
                   help="communication steps in seconds (default 60,120,900,1800,3600)")
    p.add_argument("--methods", type=_names, default=list(DEFAULT_METHODS), metavar="M,M,...",
                   help=f"methods to run (default all: {','.join(DEFAULT_METHODS)})")
    p.add_argument("--models", type=_names, default=list(DEFAULT_MODELS), metavar="M,M,...",
                   help="pyctrl-sim models (default building,hydronic; room is the 2-state HysteresisRoom)")
    p.add_argument("--repeat", type=int, default=3, help="runs per point; the median is reported (default 3)")
    p.add_argument("--weather", default=None, metavar="FILE",
                   help="weather file (.mos or .epw) for every method; default: pyctrl.weather.synthetic() "
                        "written to DIR/weather_synthetic.mos")
    p.add_argument("--max-calls", type=int, default=2000, metavar="N",
                   help="the slow methods (spawn, restart) make at most N exchanges per run; a longer run is "
                        "measured over N steps and extrapolated linearly, marked in the CSV (default 2000)")
    p.add_argument("--rtol", type=float, default=1e-6, help="solver relative tolerance (default 1e-6)")
    p.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    p.add_argument("--output", "-o", required=True, metavar="DIR", help="folder for the results (created)")
    p.set_defaults(_bench=_run_coupling)

    m = sub.add_parser(
        "micro", help="cost of one exchange (us): pyctrl, fmpy FMU step, subprocess per call, file ping-pong",
        description="Measure the cost of one controller exchange through pyctrl (pyctrl_exchange from C), one "
                    "fmpy FMU2Slave set/doStep/get, one new interpreter per call (method 3's onecall) and one "
                    "round trip of file ping-pong between two processes. Prints a table and writes JSON.")
    m.add_argument("--calls", type=int, default=100000, metavar="N",
                   help="exchanges for the in-memory mechanisms (pyctrl, FMU); default 100000")
    m.add_argument("--slow-calls", type=int, default=30, metavar="N",
                   help="calls for the process-per-call mechanism (default 30)")
    m.add_argument("--pingpong-calls", type=int, default=2000, metavar="N",
                   help="round trips of file ping-pong (default 2000)")
    m.add_argument("--repeat", type=int, default=3, help="repetitions; the median is reported (default 3)")
    m.add_argument("--output", "-o", default=None, metavar="FILE.json", help="JSON file to write")
    m.add_argument("--workdir", default=None, metavar="DIR",
                   help="where to export the FMU and keep temporary files (default: a temporary folder)")
    m.set_defaults(_bench=_run_micro)

    c = sub.add_parser(
        "calls", help="OpenModelica: cost per controller call and memory at 10^4..10^6 calls (HysteresisRoom)",
        description="Simulate PyCtrl.Examples.HysteresisRoom in OpenModelica for N samples at a fixed step with "
                    "the hysteresis in Modelica (omc_native), through PyCtrl (omc_pyctrl) and through the "
                    "Buildings library's Python_3_12 (omc_buildings, needs $PYCTRL_BUILDINGS_LIBRARY); report "
                    "omc's own timers, the cost per call over omc_native and the largest resident set "
                    "(/usr/bin/time -v). Writes DIR/calls.json.")
    c.add_argument("--calls", type=_floats, default=[1e4, 1e5, 1e6], metavar="N,N,...",
                   help="numbers of samples (default 10000,100000,1000000)")
    c.add_argument("--step", type=float, default=60.0, help="sample period in seconds (default 60)")
    c.add_argument("--methods", type=_names, default=["omc_native", "omc_pyctrl", "omc_buildings"],
                   metavar="M,M,...", help="omc methods (default omc_native,omc_pyctrl,omc_buildings)")
    c.add_argument("--repeat", type=int, default=1, help="runs per point; the median is reported (default 1)")
    c.add_argument("--quiet", action="store_true", help="no progress lines on stderr")
    c.add_argument("--output", "-o", required=True, metavar="DIR", help="folder for the results (created)")
    c.set_defaults(_bench=_run_calls)


def _run_coupling(args):
    from .coupling import Config, run
    from .methods import BenchError
    from ..fmu import FMUExportError

    from .coupling import check_config

    cfg = Config(output=Path(args.output), days=args.days, steps=args.steps, models=args.models,
                 methods=args.methods, repeat=args.repeat, weather=args.weather, max_calls=args.max_calls,
                 rtol=args.rtol, quiet=args.quiet)
    try:
        check_config(cfg)
    except BenchError as e:
        # A bad argument: said before any work, with argparse's exit code.
        print(str(e).splitlines()[0], file=sys.stderr)
        return 2
    try:
        report = run(cfg)
    except (BenchError, FMUExportError, FileNotFoundError) as e:
        print(f"pyctrl bench coupling: {e}", file=sys.stderr)
        return 1
    print(format_table(report))
    return 0


def _omc_table(report):
    """omc's own timers of the omc methods: initialisation, and simulation + event-handling."""
    rows = [r for r in report["results"] if r.get("loop_s") is not None]
    if not rows:
        return []
    lines = ["", f"{'model':10s}{'step_s':>8s}{'method':>15s}{'init_s':>9s}{'loop_s':>9s}{'event_s':>9s}"
                 f"{'run_s':>9s}{'cpu_s':>9s}{'loop/native':>13s}{'run/native':>12s}{'cpu/native':>12s}"]
    base = {(r["model"], r["step_s"]): r for r in rows if r["method"] == "omc_native"}
    for r in rows:
        b = base.get((r["model"], r["step_s"]))
        loop = f"{r['loop_s'] / b['loop_s']:.3f}" if b else "-"
        run = f"{r['run_s'] / b['run_s']:.3f}" if b else "-"
        cpu = f"{r['cpu_s'] / b['cpu_s']:.3f}" if b else "-"
        lines.append(f"{r['model']:10s}{r['step_s']:8g}{r['method']:>15s}{r['init_s']:9.4f}{r['loop_s']:9.4f}"
                     f"{r['event_s']:9.4f}{r['run_s']:9.4f}{r['cpu_s']:9.3f}{loop:>13s}{run:>12s}{cpu:>12s}")
    lines.append("omc LOG_STATS seconds, median: init = pre-initialization + initialization, loop = simulation + "
                 "event-handling, run = all after the initialisation (solver included), cpu = process user + system "
                 "time; ratios to omc_native")
    return lines


def format_table(report):
    """The median wall times as a text table: one row per model and step, one column per method."""
    cfg = report["config"]
    methods = cfg["methods"]
    by = {(r["model"], r["method"], r["step_s"]): r for r in report["results"]}
    width = max(10, max(len(m) for m in methods) + 1)
    lines = [f"{'model':10s}{'step_s':>8s}" + "".join(f"{m:>{width}s}" for m in methods)]
    for model in cfg["models"]:
        for step in cfg["steps"]:
            cells = []
            for m in methods:
                r = by.get((model, m, float(step)))
                cells.append(f"{r['wall_s']:.3f}{'*' if r['extrapolated'] else ' '}" if r else "-")
            lines.append(f"{model:10s}{step:8g}" + "".join(f"{c:>{width}s}" for c in cells))
    lines.append(f"wall seconds for {cfg['days']:g} days, median of {cfg['repeat']}; "
                 f"* = measured over at most {cfg['max_calls']} exchanges and extrapolated")
    lines += _omc_table(report)
    for s in report.get("skipped", []):
        lines.append(f"skipped: {s['method']} on {s['model']}: {s['reason'].splitlines()[0]}")
    return "\n".join(lines)


def check_output_file(path, what):
    """A one-line reason why ``path`` cannot be written as a file, or None."""
    import os

    text = str(path)
    p = Path(text)
    if text.endswith(os.sep) or p.is_dir():
        return f"{what}: {text} is a folder; give a file name such as {Path(text) / 'micro.json'}"
    parent = p.absolute().parent
    if not parent.is_dir():
        return f"{what}: folder {parent} does not exist"
    if not os.access(parent, os.W_OK | os.X_OK) or (p.exists() and not os.access(p, os.W_OK)):
        return f"{what}: {text} is not writable"
    return None


def _run_micro(args):
    from . import micro
    from .. import _optional

    if _optional.missing("fmpy"):  # its FMU step line
        print(_optional.message("fmpy", "pyctrl bench micro"), file=sys.stderr)
        return 2
    if args.output is not None:
        why = check_output_file(args.output, "pyctrl bench micro: --output")
        if why:
            print(why, file=sys.stderr)
            return 2
    if args.workdir is not None:
        from .coupling import check_output_folder
        from .methods import BenchError

        try:
            check_output_folder(args.workdir, "pyctrl bench micro: --workdir")
        except BenchError as e:
            print(e, file=sys.stderr)
            return 2
    try:
        report = micro.run(calls=args.calls, slow_calls=args.slow_calls, pingpong_calls=args.pingpong_calls,
                           repeat=args.repeat, workdir=args.workdir, output=args.output)
    except (micro.MicroError, FileNotFoundError) as e:
        print(f"pyctrl bench micro: {e}", file=sys.stderr)
        return 1
    print(micro.format_table(report))
    return 0


def _run_calls(args):
    from . import omc
    from .coupling import check_output_folder
    from .methods import BenchError

    bad = None
    if any(n < 2 or n != int(n) for n in args.calls):
        bad = f"--calls must be whole numbers >= 2, got {args.calls}"
    elif not args.step > 0:
        bad = f"--step must be > 0, got {args.step}"
    elif args.repeat < 1:
        bad = f"--repeat must be >= 1, got {args.repeat}"
    elif "omc_native" not in args.methods or any(m not in omc.METHOD_NAMES for m in args.methods):
        bad = f"--methods must include omc_native and be among {', '.join(omc.METHOD_NAMES)}, got {args.methods}"
    if bad is None:
        try:
            check_output_folder(args.output, "--output")
        except BenchError as e:
            bad = str(e)
    if bad:
        print(f"pyctrl bench calls: {bad}", file=sys.stderr)
        return 2
    log = None if args.quiet else (lambda t: print(t, file=sys.stderr, flush=True))
    try:
        report = omc.per_call([int(n) for n in args.calls], args.step, Path(args.output), methods=args.methods,
                              repeat=args.repeat, log=log)
    except (omc.Unavailable, BenchError, RuntimeError, ValueError) as e:
        print(f"pyctrl bench calls: {e}", file=sys.stderr)
        return 1
    print(omc.format_calls(report))
    return 0


def _run(args):
    return args._bench(args)


COMMAND = Command(
    name="bench",
    help="coupling benchmarks: pyctrl bench coupling --output DIR, pyctrl bench micro, pyctrl bench calls",
    description="Benchmarks of pyctrl against the other ways of coupling Python control to a simulation.",
    configure=_configure,
    run=_run,
)
