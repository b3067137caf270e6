# SPDX-License-Identifier: BSD-3-Clause
"""Packages that only some commands need, and the one-line message that names what to install.

fmpy (FMU export, the FMU method of the coupling benchmark, ``bench micro``) and distributed
(``sweep --dask``) are extras, not dependencies: fmpy brings the CMake and lxml wheels with it, which
a user who couples a Modelica model through the ExternalObject does not need.  A command that needs
one checks for it before doing any work (:func:`missing`), and ``pyctrl``'s entry point turns a
late ``ModuleNotFoundError`` of these packages into the same message.
"""
import importlib.util
import sys

# the package -> the extra of pyctrl that installs it (pyproject.toml [project.optional-dependencies])
EXTRAS = {"fmpy": "fmu", "distributed": "dask"}


def missing(package: str) -> bool:
    """True if ``package`` cannot be imported in this environment."""
    try:
        return importlib.util.find_spec(package) is None
    except (ValueError, ImportError):  # ValueError: a None left in sys.modules, i.e. blocked
        return True


def message(package: str, what: str) -> str:
    """``what needs <package>, which is not installed ...: pip install 'pyctrl[extra]'``."""
    extra = EXTRAS.get(package)
    how = f"pip install 'pyctrl[{extra}]' (or pip install {package})" if extra else f"pip install {package}"
    return f"{what} needs the Python package {package}, which is not installed for {sys.executable}: {how}"
