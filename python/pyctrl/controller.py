# SPDX-License-Identifier: BSD-3-Clause
"""The plugin contract: the base class of pyctrl controllers.

A controller is any object with ``exchange(t, u)``; deriving from
:class:`Controller` adds settings handling and checks of the declared input
and output names against the sizes the simulation passes.
"""


class Controller:
    """Base class of a pyctrl controller.

    Subclasses override :meth:`exchange` and may declare ``inputs`` and
    ``outputs`` as tuples of names; when declared, their lengths must equal
    the ``nu`` and ``ny`` the simulation constructs the controller with.

    Class attributes
    ----------------
    inputs, outputs : tuple of str or None
        Names of the inputs ``u`` and outputs ``y``, in order.
    allow_nonfinite : bool
        If True, NaN and Inf outputs are passed to the simulation instead of
        being reported as an error. The setting ``pyctrl_allow_nonfinite``
        overrides it per instance.
    """

    inputs = None
    outputs = None
    allow_nonfinite = False

    def __init__(self, **settings):
        if settings:
            names = ", ".join(sorted(settings))
            raise TypeError(
                f"{type(self).__name__} takes no settings, got: {names}")

    def exchange(self, t, u):
        """Return the outputs for time ``t`` (s) and inputs ``u`` (float64 array).

        ``u`` is a read-only view that pyctrl reuses on the next call: copy
        it (``u.copy()``) if it must outlive this call.
        """
        raise NotImplementedError(f"{type(self).__name__}.exchange is not implemented")

    def close(self):
        """Release resources at the end of the simulation (optional)."""
