# SPDX-License-Identifier: BSD-3-Clause
"""``pyctrl fmu export MODEL --output FILE.fmu``: the command-line face of :func:`pyctrl.fmu.export_fmu`."""
import sys

from ..cli import Command


def _configure(parser):
    sub = parser.add_subparsers(dest="fmu_command", metavar="ACTION", title="actions")
    sub.required = True
    p = sub.add_parser("export", help="build the FMI 2.0 Co-Simulation FMU of a model",
                       description="Compile MODEL (one of pyctrl-sim --list-models) with CVODE and the FMI 2.0 "
                                   "glue into an FMI 2.0 Co-Simulation FMU. Needs a C compiler ($CC or cc), "
                                   "the SUNDIALS development files and fmpy (for the FMI headers).")
    p.add_argument("model", metavar="MODEL", help="model name, e.g. room")
    p.add_argument("--output", "-o", required=True, metavar="FILE.fmu", help="the FMU file to write")
    p.add_argument("--start-time", type=float, default=0.0, metavar="S", help="DefaultExperiment start (s, default 0)")
    p.add_argument("--stop-time", type=float, default=604800.0, metavar="S",
                   help="DefaultExperiment stop (s, default 604800, one week)")
    p.add_argument("--step", type=float, default=900.0, metavar="S",
                   help="DefaultExperiment communication step (s, default 900)")
    p.add_argument("--rtol", type=float, default=1e-6, help="DefaultExperiment tolerance (default 1e-6)")
    p.add_argument("--keep-build", metavar="DIR", default=None,
                   help="leave the build tree (objects, generator, unpacked FMU) in DIR, which must not exist")
    c = sub.add_parser(
        "export-controller", help="build an FMI 2.0 or 3.0 Co-Simulation FMU around a Python controller",
        description="Wrap a Python controller (the targets libpyctrl takes) in a Co-Simulation FMU whose binary "
                    "is a thin C layer over libpyctrl: pyctrl must be installed where the FMU runs. Needs a C "
                    "compiler ($CC or cc) and fmpy (for the FMI headers) at export time.")
    c.add_argument("target", metavar="TARGET", help="'package.module:Name' or a registered name, e.g. hysteresis")
    c.add_argument("--nu", type=int, required=True, help="number of inputs")
    c.add_argument("--ny", type=int, required=True, help="number of outputs")
    c.add_argument("--settings", default=None, metavar="JSON",
                   help="settings as a JSON object: the default of the string parameter pyctrl_settings")
    c.add_argument("--inputs", default=None, metavar="a,b,...", help="input names (default u1, u2, ...)")
    c.add_argument("--outputs", default=None, metavar="a,b,...", help="output names (default y1, y2, ...)")
    c.add_argument("--sample-period", type=float, default=None, metavar="S",
                   help="call exchange every S seconds inside each step (outputs held between); default: once "
                        "per step, at its communication point")
    c.add_argument("--fmi", type=int, choices=(2, 3), default=2, help="FMI version (default 2)")
    c.add_argument("--output", "-o", required=True, metavar="CTRL.fmu", help="the FMU file to write")
    c.add_argument("--keep-build", metavar="DIR", default=None,
                   help="leave the build tree in DIR, which must not exist")


def _run(args):
    if args.fmu_command == "export-controller":
        return _run_controller(args)
    from . import FMUArgumentError, FMUExportError, export_fmu

    try:
        path = export_fmu(args.model, args.output, start_time=args.start_time, stop_time=args.stop_time,
                          step_size=args.step, tolerance=args.rtol, keep_build=args.keep_build)
    except FMUArgumentError as e:  # bad input, said before any compiling
        print(e, file=sys.stderr)
        return 2
    except FMUExportError as e:
        print(e, file=sys.stderr)
        return 1
    except OSError as e:  # e.g. no writable temporary folder: still one line, no traceback
        print(f"pyctrl fmu export: {e.strerror or e}{f': {e.filename}' if e.filename else ''}", file=sys.stderr)
        return 1
    print(path)
    return 0


def _run_controller(args):
    from . import FMUArgumentError, FMUExportError, export_controller

    try:
        made = export_controller(args.target, args.output, nu=args.nu, ny=args.ny, settings=args.settings,
                                 inputs=args.inputs, outputs=args.outputs, sample_period=args.sample_period,
                                 fmi_version=args.fmi, keep_build=args.keep_build)
    except FMUArgumentError as e:
        print(e, file=sys.stderr)
        return 2
    except FMUExportError as e:
        print(e, file=sys.stderr)
        return 1
    except OSError as e:
        print(f"pyctrl fmu export-controller: {e.strerror or e}{f': {e.filename}' if e.filename else ''}",
              file=sys.stderr)
        return 1
    if not made.can_get_and_set_state:
        print(f"pyctrl fmu: canGetAndSetFMUstate is false: {made.state_reason}", file=sys.stderr)
    print(made.path)
    return 0


COMMAND = Command(
    name="fmu",
    help="export a model, or a Python controller, as a Co-Simulation FMU (pyctrl fmu export MODEL ..., "
         "pyctrl fmu export-controller TARGET ...)",
    description="FMI 2.0 Co-Simulation FMUs of pyctrl's C plant models, with CVODE inside, and FMI 2.0/3.0 "
                "Co-Simulation FMUs of Python controllers over libpyctrl.",
    configure=_configure,
    run=_run,
)
