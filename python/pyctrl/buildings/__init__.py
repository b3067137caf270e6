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
from ._install import (InstallError, VERSIONS, default_destination, install, status,  # noqa: F401
                       uninstall)
