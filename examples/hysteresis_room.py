#!/usr/bin/env python3
# SPDX-License-Identifier: BSD-3-Clause
"""One week of the HysteresisRoom under the Python hysteresis controller.

Runs the C harness in this process with pyctrl.simulate (the Python
controller is called from C in this interpreter), prints when the heater
switched, and with --plot FILE draws the temperatures and the heater
command.  Usage:

    python examples/hysteresis_room.py [--controller native:hysteresis] [--plot week.png]
"""
import argparse
import sys

import numpy as np

import pyctrl


def clock(t):
    """Seconds since the start -> 'day 2 14:15'."""
    day, rest = divmod(int(round(t)), 86400)
    return f"day {day + 1} {rest // 3600:02d}:{rest % 3600 // 60:02d}"


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--controller", default="pyctrl.controllers:Hysteresis",
                        help="controller target (default: the Python Hysteresis)")
    parser.add_argument("--low", type=float, default=20.0, help="switch on below (degC)")
    parser.add_argument("--high", type=float, default=21.0, help="switch off above (degC)")
    parser.add_argument("--plot", metavar="FILE", help="save a plot there (needs matplotlib)")
    args = parser.parse_args(argv)

    settings = None if args.controller.startswith("native:") else {"low": args.low, "high": args.high}
    result = pyctrl.simulate("room", args.controller, settings, period=900.0, stop_time=7 * 86400.0)

    t, y = result.time, result["y"]
    changed = np.flatnonzero(np.diff(y) != 0) + 1
    print(f"{args.controller}: {len(changed)} switchings in one week")
    for i in changed:
        print(f"  {clock(t[i])}  heater {'on ' if y[i] else 'off'}  T_a = {result['T_a'][i]:.3f} degC")
    # y is held between samples, so each row's command lasts one period (but the last row).
    duty = float(np.mean(y[:-1]))
    energy_kwh = float(np.sum(result["Q"][:-1] * np.diff(t))) / 3.6e6
    print(f"heater on {100 * duty:.1f} % of the time, {energy_kwh:.1f} kWh;"
          f" T_a between {result['T_a'].min():.2f} and {result['T_a'].max():.2f} degC")
    if result.stats:
        print("solver: {steps} steps, {rhs_evals} right-hand sides, {exchanges} exchanges".format(**result.stats))

    if args.plot:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        hours = t / 3600.0
        fig, (ax1, ax2) = plt.subplots(2, 1, sharex=True, figsize=(10, 6))
        ax1.plot(hours, result["T_a"], label="T_a (air)")
        ax1.plot(hours, result["T_w"], label="T_w (wall)")
        ax1.plot(hours, result["T_out"], label="T_out (outdoor)")
        ax1.axhspan(args.low, args.high, color="0.9", label="hysteresis band")
        ax1.set_ylabel("degC")
        ax1.legend(loc="upper right")
        ax2.step(hours, y, where="post")
        ax2.set_ylabel("heater y")
        ax2.set_xlabel("time (h)")
        fig.tight_layout()
        fig.savefig(args.plot)
        print(f"plot written to {args.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
