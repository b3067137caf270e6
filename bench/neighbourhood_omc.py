# SPDX-License-Identifier: BSD-3-Clause
"""Wall time of the neighbourhood's 3-day window in OpenModelica against the C plant, by phase.

OpenModelica (PyCtrl.Examples.Neighbourhood.CaseStudy, IDA with omc's sparsity pattern):

- cold: one ``simulate()`` in omc from the sources, split by the record's timeFrontend
  (translation), timeBackend, timeSimCode, timeTemplates (code generation), timeCompile (C
  compiler) and the executable's ``-lv=LOG_STATS`` timers (initialization, simulation);
- warm: the executable run again (``pyctrl neighborhood run --plant modelica`` does this),
  ``--repeat`` times: wall time and the LOG_STATS timers.

The C plant: ``pyctrl.simulate("neighborhood", ...)`` with the same Python controller, best of
``--repeat``.  Goal: the OpenModelica simulation phase of the 3-day window in at most 60 s.

Usage: python bench/neighbourhood_omc.py [--period winter] [--strategy reference] [--repeat 3]
       [--scenario DIR] [--json OUT.json]
"""
import argparse
import json
import re
import sys
import tempfile
import time
from pathlib import Path

from pyctrl import _omc
from pyctrl.neighborhood import modelica_plant
from pyctrl.neighborhood import run as nbh_run
from pyctrl.neighborhood.scenario import read_scenario
from pyctrl.simulate import simulate

PHASES = ("timeFrontend", "timeBackend", "timeSimCode", "timeTemplates", "timeCompile", "timeSimulation")


def cold(omc, scenario, meta, work):
    """omc simulate() from the sources: the record's phase times and the LOG_STATS timers."""
    package = modelica_plant.package_dir() / "package.mo"
    script = (f'setCommandLineOptions("--generateDynamicJacobian=numeric"); getErrorString();\n'
              f'loadModel(Modelica, {{"4.1.0"}}); getErrorString();\n'
              f'loadFile("{package}"); getErrorString();\n'
              f'simulate({modelica_plant.MODEL}, startTime={meta["start"]!r}, stopTime={meta["stop"]!r}, '
              f'tolerance=1e-6, stepSize=60, method="{modelica_plant.SOLVER}", fileNamePrefix="CaseStudy", '
              f'variableFilter="time", simflags="-override=scenario={scenario} '
              f'-initialStepSize={modelica_plant.INITIAL_STEP_S!r} -lv=LOG_STATS"); getErrorString();\n')
    t0 = time.perf_counter()
    out = _omc.run_script(omc, script, work, timeout=7200, name="cold.mos")
    wall = time.perf_counter() - t0
    if "The simulation finished successfully" not in _omc.simulate_messages(out):
        sys.exit(f"neighbourhood_omc: the cold simulate() failed:\n{out[-3000:]}")
    rec = {k: float(v) for k, v in re.findall(r"\b(time\w+) = ([0-9.eE+-]+)", out)}
    stats = modelica_plant.log_stats(_omc.simulate_messages(out).replace("\\n", "\n"))
    return {"wall_s": wall, **{k: rec.get(k) for k in PHASES + ("timeTotal",)},
            "initialization_s": stats.get("initialization"), "simulation_s": stats.get("simulation"),
            "log_stats": stats}


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--period", default="winter")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--strategy", default="reference", help="a Python target (reference, market_mpc, ...)")
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--scenario", default=None, help="scenario folder (made if missing)")
    ap.add_argument("--no-cold", action="store_true", help="skip the cold simulate() from the sources")
    ap.add_argument("--json", default=None, help="write the report there too")
    a = ap.parse_args(argv)
    omc = _omc.find_omc()
    if omc is None:
        sys.exit("neighbourhood_omc: " + _omc.not_found_message())
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        scen = nbh_run.ensure_scenario(a.period, a.seed, Path(a.scenario) if a.scenario else tmp / "scenarios")
        meta = read_scenario(scen).meta
        settings = {"scenario": str(scen)} if a.strategy in ("market_mpc",) else {}
        report = {"period": a.period, "days": (meta["stop"] - meta["start"]) / 86400.0,
                  "strategy": a.strategy, "solver": modelica_plant.SOLVER}
        if not a.no_cold:
            report["omc_cold"] = cold(omc, scen, meta, tmp / "cold")
        exe, build = modelica_plant.build(omc)
        report["omc_build_s"] = build.get("build_s")
        warm = []
        for i in range(a.repeat):
            _, stats = modelica_plant.simulate(exe, scen, a.strategy, settings, meta["start"], meta["stop"],
                                               tmp / f"warm{i}")
            warm.append({"wall_s": stats["wall_s"], "initialization_s": stats.get("omc_initialization"),
                         "simulation_s": stats.get("omc_simulation"),
                         "jacobian_s": None})
            log = (tmp / f"warm{i}" / "omc.log").read_text()
            m = re.search(r"\|\s*([0-9.eE+-]+)s time of jacobian evaluation", log)
            warm[-1]["jacobian_s"] = float(m.group(1)) if m else None
            m = re.search(r"\|\s*(\d+) steps taken", log)
            warm[-1]["steps"] = int(m.group(1)) if m else None
        report["omc_warm"] = warm
        c = []
        for _ in range(a.repeat):
            t0 = time.perf_counter()
            simulate("neighborhood", a.strategy, settings or None, period=60.0, start_time=meta["start"],
                     stop_time=meta["stop"], params={"scenario": str(scen)})
            c.append(time.perf_counter() - t0)
        report["c_plant_s"] = {"best": min(c), "all": c}
        best = min(w["simulation_s"] or w["wall_s"] for w in warm)
        report["goal_simulation_le_60_s"] = best <= 60.0
    text = json.dumps(report, indent=2)
    print(text)
    if a.json:
        Path(a.json).write_text(text + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main())
