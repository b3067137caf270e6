# SPDX-License-Identifier: BSD-3-Clause
"""``pyctrl neighborhood scenario|run``: the neighbourhood case study from the command line.

Kept light at import (the parser is built for every ``pyctrl`` call): numpy, pvlib and the
simulation are imported inside the run functions.
"""
import json
import sys

from ..cli import Command, json_object

def _period_help():
    return "winter (2011-03-18..20), summer (2011-07-22..24) or START:END as YYYY-MM-DD (END exclusive)"


def _scenario_configure(p):
    p.add_argument("--period", required=True, metavar="PERIOD", help=_period_help())
    p.add_argument("--seed", type=int, default=0, help="seed of the occupants (default 0)")
    p.add_argument("--weather", metavar="FILE", default=None,
                   help="EPW or Modelica .mos weather file (default: the synthetic year)")
    p.add_argument("--output", "-o", required=True, metavar="DIR",
                   help="folder to write scenario.json and profiles.csv into")


def _scenario_run(args):
    from ..errors import PyctrlError
    from .scenario import write_scenario

    try:
        s = write_scenario(args.output, args.period, args.seed, args.weather)
    except PyctrlError as e:
        print(f"pyctrl neighborhood scenario: {e}", file=sys.stderr)
        return 1
    m = s.meta
    print(f"wrote {args.output}: {m['period']} {m['start']:.0f}..{m['stop']:.0f} s, {m['n_dwellings']} dwellings, "
          f"{len(s.data)} steps, PV {sum(m['pv_kwp']):.1f} kWp in total")
    return 0


def _run_configure(p):
    p.add_argument("--strategy", required=True, metavar="NAME",
                   help="reference (native C unless --python), another registered controller "
                        "(clock_dhw, vgrid_var, market_mpc, ...) or package.module:Class")
    p.add_argument("--settings", "-s", type=json_object, default=None, metavar="JSON",
                   help="controller settings as a JSON object")
    p.add_argument("--period", required=True, metavar="PERIOD", help=_period_help())
    p.add_argument("--seed", type=int, default=0, help="scenario seed (default 0)")
    p.add_argument("--weather", metavar="FILE", default=None, help="EPW or .mos file (default synthetic)")
    p.add_argument("--scenario", metavar="DIR", default=None,
                   help="scenario folder to use or make (default OUTPUT/scenario)")
    p.add_argument("--python", action="store_true",
                   help="run the Python implementation even where a native one exists")
    p.add_argument("--output", "-o", required=True, metavar="DIR",
                   help="folder for metrics.json, timeseries.npz and run.json")


def _run_run(args):
    from ..errors import PyctrlError
    from .run import run_case

    try:
        m = run_case(args.strategy, args.settings, args.period, args.output, seed=args.seed,
                     scenario_dir=args.scenario, weather=args.weather, native=not args.python)
    except (PyctrlError, FileNotFoundError) as e:
        print(f"pyctrl neighborhood run: {e}", file=sys.stderr)
        return 1
    print(json.dumps(m, indent=2))
    return 0


def _sweep_configure(p):
    p.add_argument("--periods", default="winter,summer", metavar="LIST",
                   help="comma-separated periods (default winter,summer)")
    p.add_argument("--strategies", default=None, metavar="LIST",
                   help="comma-separated families (reference, clock_dhw, vgrid_var, mpc12, mpc24) and user "
                        "controllers as package.module:Class (default: all the paper's strategies)")
    p.add_argument("--settings", "-s", type=json_object, default=None, metavar="JSON",
                   help="settings for the user controllers given in --strategies")
    p.add_argument("--seed", type=int, default=0, help="scenario seed (default 0)")
    p.add_argument("--weather", metavar="FILE", default=None, help="EPW or .mos file (default synthetic)")
    p.add_argument("--dask", metavar="ADDRESS", default=None,
                   help="run on this Dask distributed scheduler (e.g. tcp://127.0.0.1:8786) "
                        "instead of a local process pool")
    p.add_argument("--workers", type=int, default=None, help="local worker processes (default: every core)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--output", "-o", required=True, metavar="DIR",
                   help="folder of the runs, summary.csv, summary.md and the loss-benefit plots")


def _sweep_run(args):
    from ..errors import PyctrlError
    from . import sweep

    try:
        cases = sweep.select_cases(args.strategies, args.settings)
        periods = [p.strip() for p in args.periods.split(",") if p.strip()]
        t0 = __import__("time").perf_counter()
        rows = sweep.execute(cases, periods, args.output, seed=args.seed, dask=args.dask, workers=args.workers,
                             progress=not args.no_progress, weather=args.weather)
        wall = __import__("time").perf_counter() - t0
    except (PyctrlError, ValueError, FileNotFoundError) as e:
        print(f"pyctrl neighborhood sweep: {e}", file=sys.stderr)
        return 2
    sweep.write_summary(rows, args.output)
    plots = sweep.plot(rows, args.output)
    failed = [r for r in rows if r["status"] != "ok"]
    print(f"{len(rows)} runs ({len(failed)} failed) in {wall:.1f} s; summary: {args.output}/summary.md; "
          f"plots: {', '.join(str(p) for p in plots)}")
    for r in failed:
        print(f"  FAILED {r['period']} {r['label']}: {r['status']}", file=sys.stderr)
    return 1 if failed else 0


def _plot_configure(p):
    p.add_argument("run_dir", metavar="RUN_DIR", help="a folder written by pyctrl neighborhood run")
    p.add_argument("--day", type=int, default=None,
                   help="which simulated day, 0 = the first (default: the day of the highest voltage)")
    p.add_argument("--output", "-o", required=True, metavar="FILE.png", help="the picture to write")


def _plot_run(args):
    from .plots import plot_day

    try:
        print(plot_day(args.run_dir, args.output, day=args.day))
    except (OSError, ValueError, KeyError) as e:
        print(f"pyctrl neighborhood plot-day: {e}", file=sys.stderr)
        return 1
    return 0


_SUB = {
    "scenario": ("write the profiles of a period (weather, PV, occupants) into a scenario folder",
                 _scenario_configure, _scenario_run),
    "run": ("simulate the neighbourhood under a strategy and write metrics and time series",
            _run_configure, _run_run),
    "plot-day": ("draw a day of voltages, PV and tank temperatures of a run", _plot_configure, _plot_run),
    "sweep": ("run every strategy in both periods and place them in the loss-benefit space",
              _sweep_configure, _sweep_run),
}


def _configure(parser):
    sub = parser.add_subparsers(dest="neighborhood_command", metavar="ACTION", title="actions")
    sub.required = True
    for name, (help_text, configure, _) in _SUB.items():
        configure(sub.add_parser(name, help=help_text, description=help_text))


def _run(args):
    return _SUB[args.neighborhood_command][2](args)


COMMAND = Command(
    name="neighborhood",
    help="the 33-dwelling neighbourhood case study: scenarios and runs",
    description="Make scenario folders (weather, PV, stochastic occupants) and run the neighbourhood "
                "plant under a DHW control strategy, writing metrics.json and the time series.",
    configure=_configure,
    run=_run,
)
