# SPDX-License-Identifier: BSD-3-Clause
"""The ``pyctrl`` command line (console script ``pyctrl = pyctrl.cli:main``) and ``pyctrl-sim``.

Each subcommand is a :class:`Command` (name, help, a function that adds its
arguments, a function that runs it) living in the module of its feature.
:data:`COMMANDS` is the one list of them, as "module:attribute" strings, so
a new feature adds one line here and keeps its code in its own module:

    "pyctrl.bench.cli:COMMAND"      -> pyctrl bench ...
    "pyctrl.fmu.cli:COMMAND"        -> pyctrl fmu export ...  (nested subparsers in its configure)

The modules are imported to build the parser, so their top level must stay
light; heavy imports (numpy, cffi, the C libraries) belong inside run().
"""
import argparse
import importlib
import json
import os
import sys
from dataclasses import dataclass
from typing import Callable


@dataclass(frozen=True)
class Command:
    """One ``pyctrl`` subcommand."""

    name: str
    help: str
    configure: Callable[[argparse.ArgumentParser], None]
    run: Callable[[argparse.Namespace], int]
    description: str = ""


#: Every subcommand, in the order ``pyctrl --help`` lists them.
COMMANDS = [
    "pyctrl.cli:INFO",
    "pyctrl.cli:SIMULATE",
    "pyctrl.neighborhood.cli:COMMAND",
    "pyctrl.fmu.cli:COMMAND",
    "pyctrl.bench.cli:COMMAND",
    "pyctrl.buildings.cli:COMMAND",
]


def _load_command(spec):
    module_name, _, attr = spec.partition(":")
    return getattr(importlib.import_module(module_name), attr)


# ---------------------------------------------------------------- pyctrl info

def _info_configure(parser):
    parser.add_argument("--indent", type=int, default=2, help="JSON indentation (default 2)")


def info():
    """The facts ``pyctrl info`` prints, as a dict; missing parts are None, with the reason in "problems"."""
    from . import __version__, _paths

    problems = {}

    def where(key, locate):
        try:
            return str(locate())
        except FileNotFoundError as e:
            problems[key] = str(e)
            return None

    return {
        "version": __version__,
        "package": str(_paths.PACKAGE_DIR),
        "libpyctrl": where("libpyctrl", _paths.libpyctrl_path),
        "libpyctrl_sim": where("libpyctrl_sim", _paths.libpyctrl_sim_path),
        "pyctrl_sim": where("pyctrl_sim", _paths.sim_executable),
        "include_dir": where("include_dir", _paths.include_dir),
        "modelica_package": where("modelica_package", _paths.modelica_package),
        # The interpreter running this command is the environment libpyctrl
        # embeds when a simulation is started from here; PYCTRL_PYTHON
        # overrides it for hosts that are not Python.
        "python_executable": sys.executable,
        "python_prefix": sys.prefix,
        "python_version": sys.version.split()[0],
        "pyctrl_python_override": os.environ.get("PYCTRL_PYTHON"),
        "problems": problems,
    }


def _info_run(args):
    facts = info()
    print(json.dumps(facts, indent=args.indent))
    for message in facts["problems"].values():
        print(message, file=sys.stderr)
    # Non-zero when something is missing, so scripts can check an install.
    return 1 if facts["problems"] else 0


INFO = Command(
    name="info",
    help="print versions and where the libraries, headers and Modelica package are (JSON)",
    description="Print, as JSON, the pyctrl version, the paths of libpyctrl, libpyctrl_sim, "
                "pyctrl-sim, the C headers and the PyCtrl Modelica package, and the Python "
                "interpreter (executable, prefix) that simulations started from here embed. "
                "Exits with status 1 if a part is missing.",
    configure=_info_configure,
    run=_info_run,
)


# ------------------------------------------------------------ pyctrl simulate

def _param(text):
    name, sep, value = text.partition("=")
    if not sep or not name.strip():
        raise argparse.ArgumentTypeError(f"expected NAME=VALUE, got {text!r}")
    try:
        return name.strip(), float(value)
    except ValueError:
        raise argparse.ArgumentTypeError(f"value of {name.strip()!r} is not a number: {value!r}") from None


def json_object(text):
    """argparse type for --settings: a JSON object, returned as a dict (every subcommand uses it)."""
    try:
        value = json.loads(text)
    except json.JSONDecodeError as e:
        raise argparse.ArgumentTypeError(f"not valid JSON ({e.msg} at column {e.colno}): {text!r}") from None
    if not isinstance(value, dict):
        raise argparse.ArgumentTypeError(f"must be a JSON object like '{{\"low\": 20}}', got {text!r}")
    return value


def _simulate_configure(parser):
    parser.add_argument("model", metavar="MODEL", help="model name known to pyctrl-sim, e.g. room (the HysteresisRoom)")
    parser.add_argument("--controller", "-c", required=True, metavar="TARGET",
                        help="'native:<name>', 'package.module:Name' or a registered name (e.g. hysteresis)")
    parser.add_argument("--settings", "-s", type=json_object, default=None, metavar="JSON",
                        help="controller settings as a JSON object, e.g. '{\"low\": 20, \"high\": 21}'")
    parser.add_argument("--period", type=float, required=True, metavar="S", help="controller sample period (s)")
    parser.add_argument("--stop-time", type=float, required=True, metavar="S", help="end of the simulation (s)")
    parser.add_argument("--start-time", type=float, default=0.0, metavar="S",
                        help="start of the simulation and first sample (s, default 0)")
    parser.add_argument("--rtol", type=float, default=1e-6, help="solver relative tolerance (default 1e-6)")
    parser.add_argument("--integrator", choices=("auto", "cvode", "blocks"), default="auto",
                        help="auto (default: blocks for a model with independent blocks of states, such as "
                             "neighborhood, else cvode), cvode or blocks (see pyctrl-sim --help)")
    parser.add_argument("--param", "-p", type=_param, action="append", default=[], metavar="NAME=VALUE",
                        help="override a model parameter; repeat for several")
    parser.add_argument("--output", "-o", required=True, metavar="FILE",
                        help="result file, .csv or .mat, replaced only when the run has started ('-': CSV on standard output)")


def _simulate_run(args):
    # PYCTRL_SIM_NO_SUPERVISOR=1 runs in this process, as it does for pyctrl-sim (e.g. under a debugger).
    if not hasattr(os, "fork") or os.environ.get("PYCTRL_SIM_NO_SUPERVISOR") == "1":
        return _simulate_here(args)
    from ._supervise import supervised

    return supervised(lambda: _simulate_here(args), model=args.model, controller=args.controller,
                      output=None if args.output == "-" else args.output)


def _simulate_here(args):
    import signal

    from .errors import SimulationError
    from .simulate import simulate

    to_stdout = args.output == "-"

    def on_term(signum, frame):
        raise KeyboardInterrupt(f"signal {signum}")

    # SIGTERM stops the run as Ctrl-C does (the harness chains to this
    # handler), instead of killing the process with the output unfinished.
    previous = signal.signal(signal.SIGTERM, on_term)
    try:
        result = simulate(args.model, args.controller, args.settings,
                          period=args.period, stop_time=args.stop_time, start_time=args.start_time,
                          rtol=args.rtol, integrator=args.integrator, params=dict(args.param) or None,
                          output=None if to_stdout else args.output, hard_stop=True)
    except SimulationError as e:
        print(f"pyctrl simulate: {e}", file=sys.stderr)
        return 2 if getattr(e, "status", 1) == 2 else 1
    except FileNotFoundError as e:  # libpyctrl_sim not installed / built
        print(f"pyctrl simulate: {e}", file=sys.stderr)
        return 1
    except KeyboardInterrupt as e:
        partial = getattr(e, "partial", None)
        rows = 0 if partial is None else len(partial)
        where = f" at t={partial.time[-1]:g} s" if rows else ""
        kept = "" if to_stdout else f"; {args.output} holds the {rows} rows computed{where}"
        print(f"pyctrl simulate: stopped by a signal{kept}", file=sys.stderr)
        if to_stdout and partial is not None:
            partial.to_csv(sys.stdout)
        return 130
    finally:
        signal.signal(signal.SIGTERM, previous)
    if to_stdout:
        result.to_csv(sys.stdout)
    return 0


SIMULATE = Command(
    name="simulate",
    help="simulate a pyctrl-sim model under a controller and write the results as CSV",
    description="Run MODEL in the pyctrl-sim harness in this process (a Python controller runs "
                "in this interpreter) and write time and all model variables to --output as CSV.",
    configure=_simulate_configure,
    run=_simulate_run,
)


# --------------------------------------------------------------------- entry

def build_parser():
    from . import __version__

    parser = argparse.ArgumentParser(
        prog="pyctrl", description="Python controllers in Modelica simulations.")
    parser.add_argument("--version", action="version", version=f"pyctrl {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND", title="commands")
    for spec in COMMANDS:
        command = _load_command(spec)
        p = sub.add_parser(command.name, help=command.help, description=command.description or command.help)
        command.configure(p)
        p.set_defaults(_run=command.run)
    return parser


def _put_working_directory_on_path():
    """Make a controller module in the current folder importable here and in every process started from here.

    The README and the error for a missing module promise that a controller is found in the
    folder the command runs in, as pyctrl-sim finds it; the ``pyctrl`` console script, unlike
    ``python -m``, has no such entry on sys.path.  The folder is taken once, now, as an absolute
    path: a controller that later calls os.chdir must not change where modules come from (a ''
    entry, as ``python -c`` leaves, would follow it, so it is pinned to the same folder).  It goes
    after the entries already there, as pyctrl-sim appends it, so an installed package or a
    PYTHONPATH folder of the same name wins.  Children (sweep workers, the Modelica plant's
    executables, the interpreter they embed) get it through PYTHONPATH, also last.
    """
    try:
        cwd = os.path.abspath(os.getcwd())
    except OSError:  # the folder was removed under us: nothing to add, and no reason to fail here
        return
    sys.path[:] = [cwd if p == "" else p for p in sys.path]
    if cwd not in sys.path:
        sys.path.append(cwd)
    parts = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p]
    if cwd not in parts:
        os.environ["PYTHONPATH"] = os.pathsep.join(parts + [cwd])


def main(argv=None):
    _put_working_directory_on_path()
    parser = build_parser()
    args = parser.parse_args(argv)
    run = getattr(args, "_run", None)
    if run is None:
        parser.print_help(sys.stderr)
        return 2
    try:
        return run(args)
    except ModuleNotFoundError as e:
        # An extra that a command needs and did not check for itself: one line, not a traceback.
        from . import _optional

        top = (e.name or "").split(".")[0]
        if top not in _optional.EXTRAS:
            raise
        print(_optional.message(top, "this pyctrl command"), file=sys.stderr)
        return 1
    except BrokenPipeError:
        # The reader went away (pyctrl info | head): not an error of ours.
        # Point stdout at /dev/null so the interpreter's final flush is quiet.
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141


def sim_main(argv=None):
    """``pyctrl-sim``: replace this process with the C pyctrl-sim program, same arguments."""
    from . import _paths

    argv = sys.argv[1:] if argv is None else list(argv)
    try:
        exe = _paths.sim_executable()
    except FileNotFoundError as e:
        print(e, file=sys.stderr)
        return 127
    env = dict(os.environ)
    # The program embeds Python; without an override it would embed the
    # interpreter pyctrl was built against, not this environment (the one
    # where pyctrl and the user's controllers are installed).
    env.setdefault("PYCTRL_PYTHON", sys.executable)
    try:
        os.execve(str(exe), [str(exe)] + argv, env)
    except OSError as e:
        print(f"pyctrl-sim: cannot run {exe}: {e}", file=sys.stderr)
        return 126
    return 0  # not reached: execve replaced the process


if __name__ == "__main__":
    sys.exit(main())
