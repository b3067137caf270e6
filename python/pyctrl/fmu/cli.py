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


def _run(args):
    from . import FMUExportError, export_fmu

    try:
        path = export_fmu(args.model, args.output, start_time=args.start_time, stop_time=args.stop_time,
                          step_size=args.step, tolerance=args.rtol, keep_build=args.keep_build)
    except FMUExportError as e:
        print(e, file=sys.stderr)
        return 1
    except OSError as e:  # e.g. no writable temporary folder: still one line, no traceback
        print(f"pyctrl fmu export: {e.strerror or e}{f': {e.filename}' if e.filename else ''}", file=sys.stderr)
        return 1
    print(path)
    return 0


COMMAND = Command(
    name="fmu",
    help="export a model as an FMI 2.0 Co-Simulation FMU (pyctrl fmu export MODEL --output FILE.fmu)",
    description="FMI 2.0 Co-Simulation FMUs of pyctrl's C plant models, with CVODE inside.",
    configure=_configure,
    run=_run,
)
