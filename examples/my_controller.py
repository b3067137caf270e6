#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""How to write your own pyctrl controller: a heater with a night setback.

A controller is a class deriving from pyctrl.Controller.  pyctrl builds it
once per simulation with the JSON settings as keyword arguments and then
calls exchange(t, u) at every sample instant; it stays alive in memory in
between, so it can keep state.  Use it from Modelica with

    PyCtrl.Controller(target="my_controller:NightSetback",
                      settings="{\"night_low\": 16}", nu=1, ny=1)

(the folder holding this file must be on PYTHONPATH), from the command line with

    PYTHONPATH=examples pyctrl simulate room -c my_controller:NightSetback \\
        -s '{"night_low": 16}' --period 900 --stop-time 604800 -o out.csv

or run this file, which simulates a week in-process and prints a summary.
"""
import os
import sys

import numpy as np

from pyctrl import Controller
from pyctrl.errors import SettingsError


class NightSetback(Controller):
    """On/off heating to a day band, and a lower band at night (22:00-06:00).

    u = [T_a] (zone air temperature, degC), y = [heater command 0/1].
    """

    # Declared names: pyctrl checks their counts against the simulation's nu and ny.
    inputs = ("T_a",)
    outputs = ("y",)

    def __init__(self, day_low=20.0, day_high=21.0, night_low=17.0, night_high=18.0,
                 night_start=22.0, night_end=6.0):
        super().__init__()
        for low, high, what in ((day_low, day_high, "day"), (night_low, night_high, "night")):
            if not low < high:
                raise SettingsError(f"NightSetback: {what}_low must be < {what}_high, got {low} and {high}")
        self.bands = {False: (float(day_low), float(day_high)), True: (float(night_low), float(night_high))}
        self.night_start, self.night_end = float(night_start), float(night_end)
        self.on = False  # state kept between calls: the controller object lives all simulation long

    def is_night(self, t):
        hour = (t / 3600.0) % 24.0
        return hour >= self.night_start or hour < self.night_end

    def exchange(self, t, u):
        low, high = self.bands[self.is_night(t)]
        if u[0] < low:
            self.on = True
        elif u[0] > high:
            self.on = False
        return [1.0 if self.on else 0.0]


def main():
    import pyctrl

    # The simulation runs in this interpreter, so putting this folder on
    # sys.path is enough for pyctrl to import "my_controller".
    sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
    week = dict(period=900.0, stop_time=7 * 86400.0)
    plain = pyctrl.simulate("room", "hysteresis", **week)
    setback = pyctrl.simulate("room", "my_controller:NightSetback", {"night_low": 16.0, "night_high": 17.0}, **week)
    for name, r in (("hysteresis", plain), ("night setback", setback)):
        kwh = float(np.sum(r["Q"][:-1] * np.diff(r.time))) / 3.6e6
        print(f"{name:14s} {kwh:7.1f} kWh, T_a {r['T_a'].min():.2f} .. {r['T_a'].max():.2f} degC")
    return 0


if __name__ == "__main__":
    sys.exit(main())
