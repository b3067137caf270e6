# SPDX-License-Identifier: BSD-3-Clause
"""Summarise and plot HysteresisRoom results written by pyctrl-sim (the quick start's last step).

Usage: python tools/show_result.py PYTHON.csv NATIVE.csv [--plot FILE.png]
"""
import argparse
import sys

import numpy as np


def load(path):
    data = np.genfromtxt(path, delimiter=",", names=True)
    return data


def switching_times(data):
    y = data["y"]
    return data["time"][1:][np.diff(y) != 0]


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("python_csv")
    ap.add_argument("native_csv")
    ap.add_argument("--plot")
    a = ap.parse_args(argv)
    py, c = load(a.python_csv), load(a.native_csv)
    sw_py, sw_c = switching_times(py), switching_times(c)
    same = len(sw_py) == len(sw_c) and np.array_equal(sw_py, sw_c)
    dT = float(np.max(np.abs(py["T_a"] - c["T_a"]))) if len(py) == len(c) else float("nan")
    on = py["y"][:-1]
    dt = np.diff(py["time"])
    energy_kwh = float(np.sum(on * dt) * 3000.0 / 3.6e6)
    print(f"HysteresisRoom, one week, controller period 900 s ({len(py)} rows)")
    print(f"  zone air temperature: min {py['T_a'].min():.2f} degC, max {py['T_a'].max():.2f} degC"
          f" (after the first day: min {py['T_a'][py['time'] >= 86400].min():.2f})")
    print(f"  heater switchings: {len(sw_py)} (Python) vs {len(sw_c)} (C): "
          f"{'identical times' if same else 'DIFFERENT'}; max |dT_a| {dT:.2e} K")
    print(f"  heating energy: {energy_kwh:.1f} kWh")
    if a.plot:
        import matplotlib
        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
        fig, ax = plt.subplots(2, 1, sharex=True, figsize=(9, 5))
        d = py["time"] / 86400
        ax[0].plot(d, py["T_a"], label="zone air (Python controller)")
        ax[0].plot(d, c["T_a"], "--", label="zone air (C controller)")
        ax[0].plot(d, py["T_out"], label="outdoor", alpha=0.6)
        ax[0].axhspan(20, 21, color="0.9")
        ax[0].set_ylabel("temperature (degC)")
        ax[0].legend(loc="lower right", fontsize=8)
        ax[1].step(d, py["y"] * 3000, where="post")
        ax[1].set_ylabel("heat input (W)")
        ax[1].set_xlabel("time (days)")
        fig.suptitle("PyCtrl.Examples.HysteresisRoom: hysteresis 20-21 degC, 900 s")
        fig.tight_layout()
        fig.savefig(a.plot, dpi=100)
        print(f"  plot: {a.plot}")
    return 0 if same else 1


if __name__ == "__main__":
    sys.exit(main())
