# SPDX-License-Identifier: BSD-3-Clause
"""Controllers for bench/exchange_cost.c: the same arithmetic as its C baseline, y = 2 u + 1."""
import numpy as np


class Identity:
    """y = u: the cost of the coupling alone."""

    def exchange(self, t, u):
        return u


class Affine:
    """y = 2 u + 1 with numpy, into a preallocated output."""

    def __init__(self):
        self.y = None

    def exchange(self, t, u):
        if self.y is None:
            self.y = np.empty_like(u)
        np.multiply(u, 2.0, out=self.y)
        self.y += 1.0
        return self.y


class AffineList:
    """y = 2 u + 1 in plain Python, returning a list."""

    def exchange(self, t, u):
        return [2.0 * v + 1.0 for v in u.tolist()]
