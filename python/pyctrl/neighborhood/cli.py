# SPDX-License-Identifier: BSD-3-Clause
"""``pyctrl neighborhood scenario|run|plot-day|sweep|windows``: the neighbourhood case study from the
command line.

Periods ``peak-spring`` and ``peak-summer`` are chosen from the weather
(:mod:`pyctrl.neighborhood.windows`): each command resolves them before any work, prints the
dates with the criterion's value on stderr, and passes the labelled period
``NAME@START:END`` on, which runs are keyed by (its start and stop) and folders and summaries
are named by (both the name and the dates).

Kept light at import (the parser is built for every ``pyctrl`` call): numpy, pvlib and the
simulation are imported inside the run functions.

Exit status of every action: 0 on success; 1 when a run (or, in a sweep, at least one run)
failed, or a file could not be written; 2 for bad input, found before any work starts
(arguments, settings, strategies, periods, the weather file, an output folder that is a file
or cannot be written, a ``--scenario`` folder of another seed, period or weather, a sweep
folder in use by another sweep); 128 + the signal (130 for SIGINT, 143 for SIGTERM) when a
sweep was stopped, after writing the summary of the runs that finished.
"""
import argparse
import json
import sys

from ..cli import Command, json_object

EXIT_FAILED = 1
EXIT_BAD_INPUT = 2


def _period_help():
    return ("winter (2011-03-18..20), summer (2011-07-22..24), peak-spring or peak-summer (the sunniest 3 days of "
            "1 Feb-31 May or 1 Jun-31 Aug on the weather: `pyctrl neighborhood windows`) or START:END as "
            "YYYY-MM-DD (END exclusive, after START and within its year, or 1 January of the next)")


def _check_periods(texts):
    """Refuse a malformed period before the weather is read; a window name (or a labelled
    window) waits for the weather (:func:`_resolve_windows`)."""
    from .periods import WINDOW_NAMES, parse_period, split_label

    for text in texts:
        if text.strip() not in WINDOW_NAMES and split_label(text)[0] is None:
            parse_period(text)


def _resolve_windows(action, texts, weather):
    """The periods with every window name resolved on ``weather`` (after
    :func:`_check_weather`), one line on stderr per window: its dates and the criterion."""
    from .windows import resolve_periods

    periods, used = resolve_periods(texts, weather)
    for w in used:
        print(f"pyctrl neighborhood {action}: {w.describe()}, the most of any {w.days} days of its season; "
              f"period {w.period}", file=sys.stderr)
    return periods


def _seed(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be 0 or more, got {value}")
    return value


def _numbers(text):
    try:
        values = tuple(float(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be comma-separated numbers, got {text!r}") from None
    if not values or any(not (v >= 0 and v < 100) for v in values):
        raise argparse.ArgumentTypeError(f"must be numbers from 0 to 100, got {text!r}")
    return values


def _workers(text):
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a whole number, got {text!r}") from None
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be 1 or more (leave it out for one per core), got {value}")
    return value


def _timeout(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number of seconds, got {text!r}") from None
    if not value >= 0 or value == float("inf"):
        raise argparse.ArgumentTypeError(f"must be 0 (no limit) or a positive number of seconds, got {text!r}")
    return value


def _fail(action, message, code):
    print(f"pyctrl neighborhood {action}: {message}", file=sys.stderr)
    return code


def _weather_arg(text):
    """--weather: a shipped weather's name ('uccle') becomes its file."""
    from ..weather import resolve

    return resolve(text)


def _check_weather(weather):
    from .run import weather_id

    weather_id(weather)  # a missing or unreadable file: SettingsError
    if weather not in (None, "synthetic"):
        from .. import weather as _w
        from ._weather import hourly

        # Its content too (markers, ranges, spikes, a year with wind), so that a bad file is
        # exit 2 before any scenario or run starts, not a failure inside each run; a fraction
        # of a second for a year of hours.
        hourly(_w.read(weather, check_timing=False), str(weather))


def _scenario_configure(p):
    p.add_argument("--period", required=True, metavar="PERIOD", help=_period_help())
    p.add_argument("--seed", type=_seed, default=0, help="seed of the occupants, 0 or more (default 0)")
    p.add_argument("--weather", metavar="FILE", default=None, type=_weather_arg,
                   help="EPW or Modelica .mos weather file, or 'uccle' for the shipped Uccle TMYx year "
                        "(default: the synthetic year)")
    p.add_argument("--output", "-o", required=True, metavar="DIR",
                   help="folder to write scenario.json and profiles.csv into")
    p.add_argument("--pv-factor", type=float, default=1.0, metavar="F",
                   help="PV size over the dwelling's simulated yearly use, in (0, 10] (default 1.0: the paper's rule)")


def _scenario_run(args):
    from ..errors import PyctrlError
    from .periods import parse_period
    from .run import check_pv_factor
    from .scenario import write_scenario
    from .sweep import check_output_dir

    try:
        _check_periods([args.period])
        _check_weather(args.weather)
        args.period = _resolve_windows("scenario", [args.period], args.weather)[0]
        parse_period(args.period)
        check_output_dir(args.output)
        check_pv_factor(args.pv_factor)
    except PyctrlError as e:
        return _fail("scenario", e, EXIT_BAD_INPUT)
    try:
        s = write_scenario(args.output, args.period, args.seed, args.weather, pv_factor=args.pv_factor)
    except PyctrlError as e:
        return _fail("scenario", e, EXIT_BAD_INPUT)
    except OSError as e:
        return _fail("scenario", f"cannot write {args.output}: {e}", EXIT_FAILED)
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
    p.add_argument("--seed", type=_seed, default=0, help="scenario seed, 0 or more (default 0)")
    p.add_argument("--weather", metavar="FILE", default=None, type=_weather_arg,
                   help="EPW or .mos file, or 'uccle' for the shipped Uccle TMYx year (default synthetic)")
    p.add_argument("--scenario", metavar="DIR", default=None,
                   help="scenario folder to use (it must be of this period, seed and weather) or a folder "
                        "to make it in (default OUTPUT/scenario)")
    p.add_argument("--python", action="store_true",
                   help="run the Python implementation even where a native one exists")
    p.add_argument("--warmup-days", type=int, default=None, metavar="DAYS",
                   help="whole days simulated under the same strategy before the period, not counted in "
                        "the metrics (default 4; 0 for none)")
    p.add_argument("--plant", choices=("c", "modelica"), default="c",
                   help="c: pyctrl-sim's C plant (default); modelica: PyCtrl.Examples.Neighbourhood.CaseStudy "
                        "in OpenModelica (compiled once, cached; Python controllers only)")
    p.add_argument("--pv-factor", type=float, default=1.0, metavar="F",
                   help="PV size over the dwelling's simulated yearly use (default 1.0, the paper's rule); "
                        "part of the run's identity (C plant only)")
    p.add_argument("--output", "-o", required=True, metavar="DIR",
                   help="folder for metrics.json, timeseries.npz and run.json")


def _settings_failure(message):
    """The one-line reason when a simulation failed because the controller refused its settings
    (a SettingsError raised in its constructor reaches us as the simulation's error text), else
    None: that is bad input (exit 2), not a failed run."""
    lines = [ln.strip() for ln in message.strip().splitlines() if ln.strip()]
    if not lines or "cannot create controller" not in lines[0]:
        return None
    for prefix in ("pyctrl.errors.SettingsError:", "pyctrl.errors.TargetError:"):
        if lines[-1].startswith(prefix):
            return lines[-1][len(prefix):].strip()
    return None


def _run_run(args):
    from ..errors import PyctrlError, SimulationError
    from .periods import parse_period
    from .run import (DEFAULT_WARMUP_DAYS, check_pv_factor, check_warmup, controller_target, ensure_scenario,
                      run_case, scenario_period)
    from .sweep import Case, check_case, check_output_dir

    try:
        _check_periods([args.period])
        _check_weather(args.weather)
        args.period = _resolve_windows("run", [args.period], args.weather)[0]
        parse_period(args.period)
        check_case(Case(args.strategy, args.strategy, None, controller_target(args.strategy, not args.python),
                        dict(args.settings or {})))
        out = check_output_dir(args.output)
        warmup = check_warmup(DEFAULT_WARMUP_DAYS if args.warmup_days is None else args.warmup_days, args.period)
        pv_factor = check_pv_factor(args.pv_factor)
        if args.plant == "modelica" and pv_factor != 1.0:
            raise PyctrlError("--pv-factor: the Modelica plant runs the paper's sizing (1.0) only")
        if args.plant == "modelica":
            from .modelica_plant import check_supported, find_omc

            # As the sweep does: a strategy the plant cannot run and a missing omc are bad input,
            # said before the scenario is made, not a run that failed after it (exit 1).
            check_supported(controller_target(args.strategy, False), strategy=args.strategy)
            find_omc()
        if args.scenario is not None:  # a folder of another seed or period is refused here, not replaced
            ensure_scenario(scenario_period(args.period, warmup), args.seed, args.scenario, args.weather, pv_factor)
    except PyctrlError as e:
        return _fail("run", e, EXIT_BAD_INPUT)
    import faulthandler

    # A controller that crashes the process still says where (the Python stack on stderr).
    faulthandler.enable()
    try:
        run, extra = run_case, {"pv_factor": pv_factor}
        if args.plant == "modelica":
            from .modelica_plant import run_case as run  # the same call on the omc plant
            extra = {}
        m = run(args.strategy, args.settings, args.period, out, seed=args.seed,
                scenario_dir=args.scenario, weather=args.weather, native=not args.python,
                warmup_days=warmup, **extra)
    except SimulationError as e:
        why = _settings_failure(str(e))
        if why:
            return _fail("run", f"strategy {args.strategy!r}: {why}", EXIT_BAD_INPUT)
        return _fail("run", e, EXIT_FAILED)
    except PyctrlError as e:
        return _fail("run", e, EXIT_BAD_INPUT)
    except KeyboardInterrupt:
        # simulate() stopped the run at its next sample; nothing of it is written here.
        return _fail("run", "interrupted; nothing written", 128 + 2)
    except OSError as e:
        return _fail("run", f"cannot write into {out}: {e}", EXIT_FAILED)
    print(json.dumps(m, indent=2))
    return 0


def _sweep_configure(p):
    from .sweep import DEFAULT_RUN_TIMEOUT_S

    p.add_argument("--periods", default="winter,summer", metavar="LIST",
                   help="comma-separated periods, each " + _period_help() + " (default winter,summer)")
    p.add_argument("--strategies", default=None, metavar="LIST",
                   help="comma-separated families (reference, clock_dhw, vgrid_var, mpc12, mpc24) and user "
                        "controllers as package.module:Class (default: all the paper's strategies)")
    p.add_argument("--delta-ts", type=_numbers, default=None, metavar="LIST",
                   help="the delta T (K) of Clock_DHW and VGrid_var (default 2,4,6,8,10)")
    p.add_argument("--ks", type=_numbers, default=None, metavar="LIST",
                   help="the k of MPC12 and MPC24, upper comfort bound 60 + k (default 0,2,4,6,8)")
    p.add_argument("--settings", "-s", type=json_object, default=None, metavar="JSON",
                   help="settings added to every chosen strategy; each name must be one the strategy "
                        "takes, and not one its family varies (delta_T, N, T_max)")
    seeds = p.add_mutually_exclusive_group()
    seeds.add_argument("--seed", type=_seed, default=0, help="scenario seed, 0 or more (default 0)")
    seeds.add_argument("--seeds", default=None, metavar="LIST",
                       help="several seeds, each its own scenario (occupants and PV), as a list and/or "
                            "ranges: 0-9, 0,3,5-7; every strategy runs on every seed, runs go into "
                            "OUTPUT/seed<N>/, and stats.md gives each strategy's mean with its 95 %% "
                            "interval over seeds and the paper's claims tested on paired differences")
    p.add_argument("--weather", metavar="FILE", default=None, type=_weather_arg,
                   help="EPW or .mos file, or 'uccle' for the shipped Uccle TMYx year (default synthetic)")
    p.add_argument("--dask", metavar="ADDRESS", default=None,
                   help="run on this Dask distributed scheduler (e.g. tcp://127.0.0.1:8786) "
                        "instead of local worker processes")
    p.add_argument("--workers", type=_workers, default=None,
                   help="local worker processes, 1 or more (default: one per core)")
    p.add_argument("--run-timeout", type=_timeout, default=DEFAULT_RUN_TIMEOUT_S, metavar="S",
                   help=f"kill a run still going after S seconds and mark it failed; 0 for no limit "
                        f"(default {DEFAULT_RUN_TIMEOUT_S:g})")
    p.add_argument("--plant", choices=("c", "modelica"), default="c",
                   help="c: pyctrl-sim's C plant (default); modelica: PyCtrl.Examples.Neighbourhood.CaseStudy "
                        "in OpenModelica (Python controllers only, every 60 s; compiled once into the cache); "
                        "its runs have keys of their own")
    p.add_argument("--warmup-days", type=int, default=None, metavar="DAYS",
                   help="whole days simulated under each strategy before its period (default 4)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.add_argument("--output", "-o", required=True, metavar="DIR",
                   help="folder of the runs, summary.csv, summary.md and the loss-benefit plots")


def _report(rows, out, wall, plots):
    failed = [r for r in rows if r["status"] not in ("ok", "interrupted")]
    skipped = [r for r in rows if r["status"] == "interrupted"]
    text = f"{len(rows) - len(skipped)} runs ({len(failed)} failed) in {wall:.1f} s; summary: {out}/summary.md"
    if len({r.get("seed") for r in rows}) > 1 and plots is not None:
        text += f", statistics and claims: {out}/stats.md"
    if plots is not None:
        text += f"; plots: {', '.join(str(p) for p in plots) or 'none'}"
    if skipped:
        text += f"; {len(skipped)} not run"
    print(text)
    for r in rows:
        if r.get("note") and r["note"] != "not run":
            print(f"  {r['note'].split(':', 1)[0]}: {r['period']} {r['label']}: {r['note'].split(':', 1)[-1].strip()}")
    for r in failed:
        print(f"  FAILED {r['period']} {r['label']}: {r['status']}", file=sys.stderr)
    return failed


def _sweep_run(args):
    import time

    from . import sweep
    from .periods import parse_period

    t0 = time.perf_counter()
    try:
        return _sweep(args, sweep, parse_period, t0)
    except sweep.SweepInterrupted:
        raise
    except KeyboardInterrupt:  # outside the sweep's own handlers (checks, plots)
        return _fail("sweep", "interrupted; the finished runs are kept", 128 + 2)


def _sweep(args, sweep, parse_period, t0):
    from ..errors import PyctrlError
    from .stats import parse_seeds

    try:
        args.seed_list = parse_seeds(args.seeds) if args.seeds is not None else [args.seed]
        cases = sweep.select_cases(args.strategies, args.settings, args.delta_ts, args.ks)
        periods = [p.strip() for p in args.periods.split(",") if p.strip()]
        if not periods:
            raise sweep.SettingsError(f"--periods {args.periods!r} names no period")
        _check_periods(periods)
        _check_weather(args.weather)
        # Window names become their dates on this weather here, before any work: what the
        # sweep runs, keys and summarises is the labelled period NAME@START:END.
        periods = _resolve_windows("sweep", periods, args.weather)
        for p in periods:
            parse_period(p)
        for c in cases:
            sweep.check_case(c)
        sweep.check_plant(args.plant, cases)
        if args.warmup_days is not None:
            from .run import check_warmup

            for p in periods:
                check_warmup(args.warmup_days, p)
        if args.dask is not None:
            from .. import _optional

            if _optional.missing("distributed"):
                raise sweep.SettingsError(_optional.message("distributed", "--dask"))
        if args.plant == "modelica":
            from .modelica_plant import find_omc

            find_omc()  # no omc: said now, not by every run
        sweep.check_output_dir(args.output)
    except PyctrlError as e:
        return _fail("sweep", e, EXIT_BAD_INPUT)
    try:
        # One hold from the first run to the last line of the summary: no other sweep writes here.
        with sweep.hold(args.output):
            return _sweep_and_summarise(args, sweep, cases, periods, t0)
    except sweep.SweepBusy as e:
        return _fail("sweep", e, EXIT_BAD_INPUT)


def _sweep_and_summarise(args, sweep, cases, periods, t0):
    import time

    from ..errors import PyctrlError

    try:
        rows = sweep.execute(cases, periods, args.output, seeds=args.seed_list, dask=args.dask,
                             workers=args.workers, progress=not args.no_progress, weather=args.weather,
                             run_timeout=args.run_timeout, plant=args.plant, warmup_days=args.warmup_days)
    except sweep.SweepInterrupted as e:
        try:
            sweep.write_summary(e.rows, args.output)
        except OSError as err:
            return _fail("sweep", f"stopped by {e}; the summary could not be written: {err}", 128 + e.signum)
        _report(e.rows, args.output, time.perf_counter() - t0, None)
        print(f"pyctrl neighborhood sweep: stopped by {sweep._signal_name(e.signum)}; the finished runs are kept, "
              "run the same command again to do the rest", file=sys.stderr)
        return 128 + e.signum
    except PyctrlError as e:  # the folder is in use, a weather file that cannot be read...
        return _fail("sweep", e, EXIT_BAD_INPUT)
    except OSError as e:
        return _fail("sweep", f"cannot write into {args.output}: {e}", EXIT_FAILED)
    wall = time.perf_counter() - t0
    try:
        sweep.write_summary(rows, args.output)
        if len(args.seed_list) > 1:  # means with intervals over seeds, and the claims
            from .plots import plot_loss_benefit_stats
            from .stats import write_stats

            summary, _ = write_stats(rows, args.output, args.seed_list)
            plots = plot_loss_benefit_stats(summary, args.output, args.seed_list)
        else:
            plots = sweep.plot(rows, args.output)
    except OSError as e:
        return _fail("sweep", f"cannot write the summary into {args.output}: {e}", EXIT_FAILED)
    failed = _report(rows, args.output, wall, plots)
    return EXIT_FAILED if failed else 0


def _plot_configure(p):
    p.add_argument("run_dir", metavar="RUN_DIR", help="a folder written by pyctrl neighborhood run")
    p.add_argument("--day", type=int, default=None,
                   help="which simulated day, 0 = the first (default: the day of the highest voltage)")
    p.add_argument("--output", "-o", required=True, metavar="FILE.png", help="the picture to write")


def _plot_run(args):
    from pathlib import Path

    from .plots import plot_day
    from .run import RUN_FIELDS, check_timeseries

    d = Path(args.run_dir)
    if not d.is_dir():
        return _fail("plot-day", f"{d} is not a folder written by `pyctrl neighborhood run`", EXIT_BAD_INPUT)
    why = check_timeseries(d / "timeseries.npz")
    if not why:
        try:
            record = json.loads((d / "run.json").read_text(encoding="utf-8"))
            missing = [k for k in ("strategy", "period", "scenario") if k not in record] if isinstance(
                record, dict) else list(RUN_FIELDS)
            why = f"run.json lacks {', '.join(missing)}" if missing else ""
        except FileNotFoundError:
            why = "run.json is missing"
        except (OSError, ValueError) as e:
            why = f"run.json is unreadable ({type(e).__name__})"
    if why:
        return _fail("plot-day", f"{d}: {why}; run it again with `pyctrl neighborhood run`", EXIT_BAD_INPUT)
    try:
        print(plot_day(args.run_dir, args.output, day=args.day))
    except (OSError, ValueError, KeyError) as e:
        return _fail("plot-day", e, EXIT_FAILED)
    return 0


def _windows_configure(p):
    p.add_argument("--weather", metavar="FILE", default=None, type=_weather_arg,
                   help="EPW or .mos file, or 'uccle' for the shipped Uccle TMYx year (default synthetic)")


def _windows_run(args):
    from ..errors import PyctrlError
    from .windows import report

    try:
        _check_weather(args.weather)
        lines = report(args.weather)
    except PyctrlError as e:
        return _fail("windows", e, EXIT_BAD_INPUT)
    print("\n".join(lines))
    return 0


_SUB = {
    "scenario": ("write the profiles of a period (weather, PV, occupants) into a scenario folder",
                 _scenario_configure, _scenario_run),
    "run": ("simulate the neighbourhood under a strategy and write metrics and time series",
            _run_configure, _run_run),
    "plot-day": ("draw a day of voltages, PV and tank temperatures of a run", _plot_configure, _plot_run),
    "sweep": ("run every strategy in both periods and place them in the loss-benefit space",
              _sweep_configure, _sweep_run),
    "windows": ("print the windows peak-spring and peak-summer chosen from the weather: the rule, the dates, "
                "the criterion and the best candidates", _windows_configure, _windows_run),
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
                "plant under a DHW control strategy, writing metrics.json and the time series. "
                "Exit status: 0 ok, 1 a run failed, 2 bad input (before any work), "
                "130/143 a sweep stopped by SIGINT/SIGTERM.",
    configure=_configure,
    run=_run,
)
