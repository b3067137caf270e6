# SPDX-License-Identifier: BSD-3-Clause
"""The controllers that ship with pyctrl (registered names in pyctrl.targets.BUILTINS)."""

from .hysteresis import Hysteresis

__all__ = ["Hysteresis"]
