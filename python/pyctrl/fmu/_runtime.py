# SPDX-License-Identifier: BSD-3-Clause
"""What a controller FMU's binary asks of Python besides the controller itself."""
import sys


class SysPath:
    """Put an FMU's ``resources/python`` folder (its carried module) on ``sys.path``.

    Created once through libpyctrl before the controller, so that the FMU
    binary needs nothing of Python but libpyctrl's C calls.  First on the
    path: the module the FMU carries wins over one of the same name in the
    working folder.  Never exchanged with.
    """

    def __init__(self, folder):
        if folder not in sys.path:
            sys.path.insert(0, folder)

    def exchange(self, t, u):
        return ()
