# SPDX-License-Identifier: BSD-3-Clause
"""pyctrl: Python controllers called from Modelica simulations.

libpyctrl (C) imports this package from inside a running simulation, so
importing it must stay cheap: only the controller base class and the error
classes load here.  :func:`simulate`, :func:`describe` and :class:`Result`
pull in cffi and numpy, so they are loaded on first use (module
``__getattr__``, PEP 562).
"""

__version__ = "0.1.0"

from . import errors
from .controller import Controller

__all__ = ["__version__", "Controller", "errors", "simulate", "describe", "Result"]

# Names served lazily, with the module that holds them.
_LAZY = {
    "simulate": "pyctrl.simulate",
    "describe": "pyctrl.simulate",
    "Result": "pyctrl.simulate",
}


def __getattr__(name):
    module_name = _LAZY.get(name)
    if module_name is None:
        raise AttributeError(f"module 'pyctrl' has no attribute {name!r}")
    import importlib

    module = importlib.import_module(module_name)
    value = getattr(module, name)
    # Importing the submodule pyctrl.simulate set the attribute "simulate"
    # of this package to the module; put the function there instead, so that
    # pyctrl.simulate(...) is the function from now on.
    globals()[name] = value
    return value


def __dir__():
    return sorted(set(globals()) | set(_LAZY))
