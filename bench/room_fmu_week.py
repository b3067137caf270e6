# SPDX-License-Identifier: BSD-3-Clause
"""One week of the 2-state room at a 60 s step with the FMU method: the room exported as a
Co-Simulation FMU, stepped by fmpy's FMU2Slave against the Python Hysteresis (best and median
of 5).  Compare with bench/room_week.py (pyctrl in-process, same model and controller).

Usage: python bench/room_fmu_week.py [--step 60]
"""
import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi2 import FMU2Slave

from pyctrl.controllers import Hysteresis
from pyctrl.fmu import export_fmu

WEEK = 604800.0


def week(md, unzipped, step):
    vr = {v.name: v.valueReference for v in md.modelVariables}
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName="room")
    t0 = time.perf_counter()
    fmu.instantiate()
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    h = Hysteresis(low=20.0, high=21.0)
    u = np.zeros(1)
    t = 0.0
    while t < WEEK - 1e-9:
        u[0] = fmu.getReal([vr["T_a"]])[0]
        fmu.setReal([vr["y"]], [h.exchange(t, u)[0]])
        fmu.doStep(t, step)
        t += step
    fmu.terminate()
    fmu.freeInstance()
    return time.perf_counter() - t0


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--step", type=float, default=60.0)
    a = ap.parse_args(argv)
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "room.fmu"
        export_fmu("room", path)
        md = read_model_description(str(path))
        unzipped = extract(str(path))
        times = [week(md, unzipped, a.step) for _ in range(5)]
    print(f"room, one week at {a.step:g} s through the FMU and fmpy: best {min(times):.4f} s, "
          f"median {statistics.median(times):.4f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
