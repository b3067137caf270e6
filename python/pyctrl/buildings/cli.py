# SPDX-License-Identifier: BSD-3-Clause
"""``pyctrl buildings install | uninstall | status``: switch Buildings' Python blocks to the pyctrl drop-in."""
import sys

from ..cli import Command

_REBUILD = ("models built before this change must be rebuilt: an executable keeps the library it was "
            "linked with (and one linked against libpython3.12 stops at its first Python call)")


def _configure(parser):
    sub = parser.add_subparsers(dest="buildings_command", metavar="ACTION", title="actions")
    sub.required = True
    for name, text in (
            ("install", "put the drop-in where OpenModelica finds it before Buildings' own library"),
            ("uninstall", "remove the drop-in's files (and only those)"),
            ("status", "say which files are there and which library a model built now would use")):
        p = sub.add_parser(name, help=text, description=text + ". Default folder: "
                           "~/.openmodelica/binaries/Buildings (this user, Buildings untouched).")
        p.add_argument("--buildings", metavar="DIR", default=None,
                       help="a Buildings tree (the folder holding Buildings/package.mo, or Buildings/ itself): "
                            "use its Resources/Library/x86_64-linux instead")
        if name == "install":
            p.add_argument("--only", choices=("Python_3_12", "Python_3_8"), default=None,
                           help="install for one Buildings package only (default: both)")


def _run(args):
    from . import _install

    try:
        if args.buildings_command == "install":
            versions = (args.only,) if args.only else tuple(_install.VERSIONS)
            for path in _install.install(args.buildings, versions):
                print(f"installed {path}")
            print(f"warning: {_REBUILD}", file=sys.stderr)
            return 0
        if args.buildings_command == "uninstall":
            removed = _install.uninstall(args.buildings)
            for path in removed:
                print(f"removed {path}")
            if not removed:
                print(f"nothing of pyctrl's in {_install.destination(args.buildings)}")
            else:
                print(f"warning: {_REBUILD}", file=sys.stderr)
            return 0
        for row in _install.status(args.buildings):
            if row["active"]:
                what = f"pyctrl drop-in (libpyctrl in {row['libpyctrl']})"
            elif "other" in (row["library"], row["stub"]):
                what = "files that are not pyctrl's are there; omc uses them"
            elif row["library"] or row["stub"]:
                what = "incomplete pyctrl drop-in (run pyctrl buildings install again)"
            else:
                what = "Buildings' own library (no drop-in here)"
            print(f"{row['package']}: {what} [{row['folder']}]")
        return 0
    except _install.InstallError as e:
        print(f"pyctrl buildings {args.buildings_command}: {e}", file=sys.stderr)
        return 2


COMMAND = Command(
    name="buildings",
    help="run Buildings.Utilities.IO.Python_3_12 blocks through pyctrl (install, uninstall, status)",
    description="The Modelica Buildings library's Python blocks through libpyctrl: one interpreter, Python "
                "errors with their traceback, no leak. See docs/buildings.md.",
    configure=_configure,
    run=_run,
)
