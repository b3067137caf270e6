# SPDX-License-Identifier: BSD-3-Clause
"""A drop-in for the Modelica Buildings library's Python coupling, on libpyctrl.

``Buildings.Utilities.IO.Python_3_12`` (and the obsolete ``Python_3_8``) link
``libModelicaBuildingsPython_3_12`` and ``libpython3.12``.  pyctrl builds a
library with the same symbols on libpyctrl (``csrc/buildings``) and the
Python side that keeps Buildings' rules (:mod:`pyctrl.buildings._adapter`).
:func:`install` puts it, with a linker script named ``libpython3.12.so``,
where OpenModelica looks before Buildings' own library; models must then be
rebuilt.  See docs/buildings.md.

The adapter module is what a simulation imports; this module is for the
command line (``pyctrl buildings install | uninstall | status``).
"""
_PUBLIC = ("InstallError", "VERSIONS", "default_destination", "install", "status", "uninstall")
__all__ = list(_PUBLIC)


def __getattr__(name):
    # Loaded on first use: a simulation imports the adapter, which must not pay for pathlib and shutil.
    if name in _PUBLIC:
        from . import _install

        return getattr(_install, name)
    raise AttributeError(f"module 'pyctrl.buildings' has no attribute {name!r}")
