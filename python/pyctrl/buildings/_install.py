# SPDX-License-Identifier: BSD-3-Clause
"""Placing the Buildings drop-in where a Modelica tool finds it, and taking it away again.

OpenModelica links and runs a model with ``~/.openmodelica/binaries/<Library>``
ahead of the library's own ``Resources/Library/<platform>`` folders, so the
drop-in goes to ``~/.openmodelica/binaries/Buildings`` for one user and leaves
Buildings untouched.  With a Buildings tree named instead, it goes to that
tree's ``Resources/Library/x86_64-linux``, which omc searches before
``linux64`` (where Buildings ships its own binary).

Per Buildings package (``Python_3_12``, ``Python_3_8``) two files:

- ``libModelicaBuildingsPython_<v>.so``: a copy of pyctrl's build whose run
  path is rewritten to the folder of the libpyctrl it was built with (the
  copy cannot use ``$ORIGIN`` from there);
- ``libpython<v>.so``: a one-line linker script, so that the ``"python3.12"``
  of Buildings' ``Library`` annotation resolves to the Python libpyctrl embeds
  (``AS_NEEDED``: the model's own code needs none of it).

Files that are not pyctrl's are never overwritten or removed.
"""
import os
import shutil
import sysconfig
from pathlib import Path

#: Buildings package -> (library file, stub file).
VERSIONS = {
    "Python_3_12": ("libModelicaBuildingsPython_3_12.so", "libpython3.12.so"),
    "Python_3_8": ("libModelicaBuildingsPython_3_8.so", "libpython3.8.so"),
}
STUB_MARK = "pyctrl Buildings drop-in stub"
#: A string compiled into the drop-in (its adapter's target): how a copy is recognised.
LIBRARY_MARK = b"pyctrl.buildings._adapter:Exchange"
_ROOM = b"/pyctrl-runpath-room"


class InstallError(Exception):
    """The drop-in cannot be installed, removed or located; the message is one line."""


def default_destination():
    """``~/.openmodelica/binaries/Buildings``: searched by omc before Buildings' own folders."""
    return Path(os.path.expanduser("~")) / ".openmodelica" / "binaries" / "Buildings"


def destination(buildings=None):
    """The folder to use: the default, or ``<Buildings>/Resources/Library/x86_64-linux`` of a named tree."""
    if buildings is None:
        return default_destination()
    p = Path(buildings).expanduser().resolve()
    for candidate in (p, p / "Buildings"):
        if (candidate / "package.mo").is_file() and (candidate / "Utilities" / "IO").is_dir():
            return candidate / "Resources" / "Library" / "x86_64-linux"
    raise InstallError(f"{buildings}: no Modelica Buildings library there (no Buildings/package.mo with "
                       f"Utilities/IO)")


def built_library(name):
    """pyctrl's build of the drop-in library ``name`` (the wheel's _lib, or the build tree)."""
    from .. import _paths

    dirs = _paths.lib_dirs()
    for d in dirs:
        for candidate in (d / name, d.parent / "buildings" / name):
            if candidate.is_file():
                return candidate
    raise InstallError(f"{name} is not built (looked in {', '.join(str(d) for d in dirs)} and their "
                       f"../buildings); build pyctrl (cmake --build build, or pip install .)")


def _python_library():
    """The libpython that libpyctrl embeds: this interpreter's (pyctrl is installed in its environment)."""
    libdir = sysconfig.get_config_var("LIBDIR") or ""
    for name in (sysconfig.get_config_var("LDLIBRARY"), sysconfig.get_config_var("INSTSONAME")):
        if name and (Path(libdir) / name).exists():
            return Path(libdir) / name
    raise InstallError(f"this Python ({sysconfig.get_config_var('VERSION')}) has no shared libpython in "
                       f"{libdir or '?'}; pyctrl needs a Python built with --enable-shared")


def _runpath_span(data):
    at = data.find(_ROOM)
    if at < 0:
        return None
    start = data.rfind(b"\0", 0, at) + 1
    end = data.find(b"\0", at)
    return start, end


def _rewrite_runpath(data, folders):
    span = _runpath_span(data)
    if span is None:
        raise InstallError("the built drop-in has no room for a run path (built by another pyctrl?); rebuild it")
    start, end = span
    new = ":".join(str(f) for f in folders).encode()
    if len(new) > end - start:
        raise InstallError(f"the run path {new.decode()} is longer than the {end - start} bytes reserved for it")
    return data[:start] + new + b"\0" * (end - start - len(new)) + data[end:]


def _is_ours(path):
    try:
        if path.name.startswith("libpython"):
            return STUB_MARK in path.read_text(errors="replace")[:400]
        return LIBRARY_MARK in path.read_bytes()
    except OSError:
        return False


def install(buildings=None, versions=tuple(VERSIONS), folder=None):
    """Install the drop-in; returns the list of files written.  ``folder`` overrides the destination."""
    from .. import _paths

    dest = Path(folder) if folder is not None else destination(buildings)
    try:
        libpyctrl = _paths.libpyctrl_path()
    except FileNotFoundError as e:
        raise InstallError(str(e)) from None
    pylib = _python_library()
    planned = []
    for v in versions:
        lib_name, stub_name = VERSIONS[v]
        src = built_library(lib_name)
        for name in (lib_name, stub_name):
            target = dest / name
            if (target.exists() or target.is_symlink()) and not _is_ours(target):
                raise InstallError(f"{target} exists and is not pyctrl's drop-in (Buildings' own build?); "
                                   f"move it away first")
        planned.append((src, dest / lib_name, dest / stub_name))
    try:
        dest.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise InstallError(f"cannot create {dest}: {e.strerror or e}") from None
    if not os.access(dest, os.W_OK):
        raise InstallError(f"{dest} is not writable")
    written = []
    for src, lib, stub in planned:
        data = _rewrite_runpath(src.read_bytes(), [libpyctrl.parent, pylib.parent])
        tmp = lib.with_name(lib.name + ".tmp")
        tmp.write_bytes(data)
        shutil.copymode(src, tmp)
        os.replace(tmp, lib)
        stub.write_text(f"/* {STUB_MARK}: -l{stub.name[3:-3]} resolves to the Python of libpyctrl "
                        f"({libpyctrl}) */\nINPUT(AS_NEEDED({pylib}))\n")
        written += [lib, stub]
    return written


def uninstall(buildings=None):
    """Remove pyctrl's files from the destination; returns those removed (others are left alone)."""
    dest = destination(buildings)
    removed = []
    for lib_name, stub_name in VERSIONS.values():
        for name in (lib_name, stub_name):
            p = dest / name
            if p.exists() and _is_ours(p):
                try:
                    p.unlink()
                except OSError as e:
                    raise InstallError(f"cannot remove {p}: {e.strerror or e}") from None
                removed.append(p)
    return removed


def status(buildings=None):
    """One dict per Buildings package: what is in the destination and what a rebuilt model would use."""
    dest = destination(buildings)
    rows = []
    for v, (lib_name, stub_name) in VERSIONS.items():
        lib, stub = dest / lib_name, dest / stub_name
        row = {"package": v, "folder": str(dest), "library": None, "stub": None, "active": False}
        if lib.exists():
            row["library"] = "pyctrl" if _is_ours(lib) else "other"
        if stub.exists():
            row["stub"] = "pyctrl" if _is_ours(stub) else "other"
        row["active"] = row["library"] == "pyctrl" and row["stub"] == "pyctrl"
        if row["active"]:
            row["libpyctrl"] = _linked_libpyctrl(lib)
        rows.append(row)
    return rows


def _linked_libpyctrl(lib):
    """The folder the installed copy's run path names first, if it still holds libpyctrl."""
    data = lib.read_bytes()
    # The string the install wrote: "<libpyctrl folder>:<libpython folder>", NUL-padded.
    pylib = str(_python_library().parent).encode()
    at = data.find(b":" + pylib + b"\0")
    if at < 0:
        return None
    start = data.rfind(b"\0", 0, at) + 1
    folder = data[start:at].decode(errors="replace")
    return folder if (Path(folder) / "libpyctrl.so").is_file() else f"{folder} (libpyctrl.so missing)"
