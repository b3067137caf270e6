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
                    "method (native C, pyctrl, a new interpreter per call, FMU + fmpy, process restart per step) "
                    "at each communication step, interleaved, and write DIR/coupling.csv, DIR/coupling.json, "
                    "DIR/coupling_<model>.png and DIR/figure1.png.")
    p.add_argument("--days", type=float, default=7.0, help="simulated days per run (default 7)")
    p.add_argument("--steps", type=_floats, default=list(DEFAULT_STEPS), metavar="S,S,...",
                   help="communication steps in seconds (default 60,120,900,1800,3600)")
    p.add_argument("--methods", type=_names, default=list(DEFAULT_METHODS), metavar="M,M,...",
                   help=f"methods to run (default all: {','.join(DEFAULT_METHODS)})")
    p.add_argument("--models", type=_names, default=list(DEFAULT_MODELS), metavar="M,M,...",
                   help="models (default building,hydronic)")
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


def _run_coupling(args):
    from .coupling import Config, run
    from .methods import BenchError
    from ..fmu import FMUExportError

    cfg = Config(output=Path(args.output), days=args.days, steps=args.steps, models=args.models,
                 methods=args.methods, repeat=args.repeat, weather=args.weather, max_calls=args.max_calls,
                 rtol=args.rtol, quiet=args.quiet)
    try:
        report = run(cfg)
    except (BenchError, FMUExportError, FileNotFoundError) as e:
        print(f"pyctrl bench coupling: {e}", file=sys.stderr)
        return 1
    print(format_table(report))
    return 0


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
    return "\n".join(lines)


def _run_micro(args):
    from . import micro

    try:
        report = micro.run(calls=args.calls, slow_calls=args.slow_calls, pingpong_calls=args.pingpong_calls,
                           repeat=args.repeat, workdir=args.workdir, output=args.output)
    except (micro.MicroError, FileNotFoundError) as e:
        print(f"pyctrl bench micro: {e}", file=sys.stderr)
        return 1
    print(micro.format_table(report))
    return 0


def _run(args):
    return args._bench(args)


COMMAND = Command(
    name="bench",
    help="coupling benchmarks: pyctrl bench coupling --output DIR, pyctrl bench micro",
    description="Benchmarks of pyctrl against the other ways of coupling Python control to a simulation.",
    configure=_configure,
    run=_run,
)
