# SPDX-License-Identifier: BSD-3-Clause
"""Where pyctrl's compiled parts, headers and Modelica package are.

An installed wheel holds them inside the package (pyctrl/_lib,
pyctrl/include, pyctrl/modelica/PyCtrl).  For work on a build tree, the
environment variables override each location:

PYCTRL_LIB_DIR        folder(s) with libpyctrl.so, libpyctrl_sim.so and
                      pyctrl-sim; several folders may be given separated by
                      os.pathsep (":"), since a CMake build tree keeps them in
                      different subfolders (csrc/lib, csrc/sim)
PYCTRL_INCLUDE_DIR    folder with pyctrl.h
PYCTRL_MODELICA_DIR   the PyCtrl Modelica package folder (holding package.mo)

Every function returns an absolute pathlib.Path that exists, or raises
FileNotFoundError saying what was looked for, where, and how to fix it.
"""
import os
import sys
from pathlib import Path

PACKAGE_DIR = Path(__file__).resolve().parent

LIB_DIR_ENV = "PYCTRL_LIB_DIR"
INCLUDE_DIR_ENV = "PYCTRL_INCLUDE_DIR"
MODELICA_DIR_ENV = "PYCTRL_MODELICA_DIR"

if sys.platform == "darwin":
    _SHLIB = "lib{}.dylib"
elif sys.platform == "win32":
    _SHLIB = "{}.dll"
else:
    _SHLIB = "lib{}.so"
_EXE = "{}.exe" if sys.platform == "win32" else "{}"

_FIX_INSTALL = "reinstall pyctrl (pip install .) so that the wheel contains it"


def _env_dirs(var):
    value = os.environ.get(var, "")
    return [Path(p).expanduser().resolve() for p in value.split(os.pathsep) if p.strip()]


def lib_dirs():
    """The folders searched for compiled parts, in order."""
    return _env_dirs(LIB_DIR_ENV) or [PACKAGE_DIR / "_lib"]


def lib_dir():
    """The first folder searched for compiled parts (PYCTRL_LIB_DIR or <package>/_lib)."""
    return lib_dirs()[0]


def _find_in_lib_dirs(filename, what):
    dirs = lib_dirs()
    for d in dirs:
        candidate = d / filename
        if candidate.is_file():
            return candidate
    where = ", ".join(str(d) for d in dirs)
    if os.environ.get(LIB_DIR_ENV, "").strip():
        fix = (f"{LIB_DIR_ENV} is set; point it at the build folder(s) that hold {filename} "
               f"(separate several with {os.pathsep!r}) or unset it to use the installed copy")
    else:
        fix = (f"{_FIX_INSTALL}, or set {LIB_DIR_ENV} to the build folder(s) that hold it "
               f"(separate several with {os.pathsep!r})")
    raise FileNotFoundError(f"pyctrl: {what} ({filename}) not found in {where}; {fix}")


def libpyctrl_path():
    """libpyctrl, the embedded-Python controller library."""
    return _find_in_lib_dirs(_SHLIB.format("pyctrl"), "the controller library libpyctrl")


def libpyctrl_sim_path():
    """libpyctrl_sim, the simulation harness as a library (what pyctrl.simulate loads)."""
    return _find_in_lib_dirs(_SHLIB.format("pyctrl_sim"), "the simulation library libpyctrl_sim")


def sim_executable():
    """pyctrl-sim, the simulation harness as a program."""
    return _find_in_lib_dirs(_EXE.format("pyctrl-sim"), "the simulation program pyctrl-sim")


def include_dir():
    """The folder holding pyctrl.h."""
    dirs = _env_dirs(INCLUDE_DIR_ENV)
    d = dirs[0] if dirs else PACKAGE_DIR / "include"
    if (d / "pyctrl.h").is_file():
        return d
    if dirs:
        fix = f"{INCLUDE_DIR_ENV} is set; point it at the folder that holds pyctrl.h (csrc/include in the source tree)"
    else:
        fix = f"{_FIX_INSTALL}, or set {INCLUDE_DIR_ENV} to the folder that holds it (csrc/include in the source tree)"
    raise FileNotFoundError(f"pyctrl: the C header pyctrl.h not found in {d}; {fix}")


def modelica_package():
    """The package.mo of the PyCtrl Modelica package."""
    dirs = _env_dirs(MODELICA_DIR_ENV)
    if dirs:
        d = dirs[0]
        # Accept the package.mo file itself as well as its folder.
        candidate = d if d.name == "package.mo" else d / "package.mo"
        fix = f"{MODELICA_DIR_ENV} is set; point it at the PyCtrl folder (modelica/PyCtrl in the source tree)"
    else:
        candidate = PACKAGE_DIR / "modelica" / "PyCtrl" / "package.mo"
        fix = f"{_FIX_INSTALL}, or set {MODELICA_DIR_ENV} to the PyCtrl folder (modelica/PyCtrl in the source tree)"
    if candidate.is_file():
        return candidate
    raise FileNotFoundError(f"pyctrl: the Modelica package PyCtrl ({candidate}) not found; {fix}")
