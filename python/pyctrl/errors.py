# SPDX-License-Identifier: BSD-3-Clause
"""The exception hierarchy of pyctrl.

Every error pyctrl raises derives from PyctrlError and from the builtin that
fits it, so callers can catch either ``pyctrl.errors.TargetError`` or a plain
``ValueError``.
"""


class PyctrlError(Exception):
    """Base class of every pyctrl error."""


class TargetError(PyctrlError, ValueError):
    """A controller target cannot be resolved or instantiated."""


class SettingsError(PyctrlError, ValueError):
    """Controller settings are not valid (bad JSON, unknown or wrong-typed key)."""


class ExchangeError(PyctrlError, RuntimeError):
    """A controller's exchange failed or returned unusable outputs."""


class SimulationError(PyctrlError, RuntimeError):
    """A pyctrl-sim run failed.

    ``partial`` holds the results computed before the failure (or None), so
    nothing already computed is lost.
    """

    def __init__(self, message, partial=None):
        super().__init__(message)
        self.partial = partial
