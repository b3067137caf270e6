# SPDX-License-Identifier: BSD-3-Clause
"""Python controllers as FMUs: pyctrl's export-controller against PythonFMU, side by side in one run.

The same two controllers in both: pyctrl's Hysteresis (pure Python) and a small numpy controller
(a 4-weight affine law, clipped).  For each tool and controller:

  per step, fmpy   setReal + doStep + getReal from fmpy's FMU2Slave (a Python host), best of 5, alternating with the floor FMU in one process
  per step, C host the same three calls from tests/c/fmi2_host.c (no Python in the host)
  cycles           instantiate / initialise / one step / free, until failure or --cycles, in a child
  two FMUs         one FMU unzipped twice and loaded twice in one process, both stepped, both freed
                   and unloaded, then loaded a third time (PythonFMU issue #228), in a child
  error            what the user sees when the controller raises (the FMU's log and stderr)

The controller's own cost (its exchange called directly in Python) is printed too: overhead = per
step - that.  PythonFMU is not a dependency of pyctrl; install it to compare (pip install pythonfmu,
or --pythonfmu-path FOLDER for a `pip install --target FOLDER pythonfmu`); without it only pyctrl's
columns are measured.

Usage: python bench/fmu_controller_vs_pythonfmu.py [--steps 20000] [--cycles 10000] [--pythonfmu-path DIR]
"""
import argparse
import json
import os
import shutil
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]

CONTROLLERS = textwrap.dedent('''
    # The numpy controller and a failing one, shared by both tools.
    import numpy as np

    class Affine:
        """y = clip(w . [u, 1, u^2, sin u], 0, 1): a few numpy calls per step."""

        def __init__(self):
            self.w = np.array([-0.8, 17.0, 0.0, 0.01])

        def exchange(self, t, u):
            x = float(u[0])
            v = np.array([x, 1.0, x * x * 0.0, np.sin(x)])
            return [float(np.clip(self.w @ v, 0.0, 1.0))]

    class Raises:
        def exchange(self, t, u):
            if t >= 120.0:
                raise ValueError(f"sensor reading {u[0]} out of range at t={t}")
            return [0.0]
''')

PYTHONFMU_SLAVE = textwrap.dedent('''
    import numpy as np
    from pythonfmu import Fmi2Slave, Fmi2Causality, Real
    {import_line}

    class {name}(Fmi2Slave):
        def __init__(self, **kwargs):
            super().__init__(**kwargs)
            self.T_a = 0.0
            self.y = 0.0
            self.ctrl = {construct}
            self.u = np.zeros(1)
            self.register_variable(Real("T_a", causality=Fmi2Causality.input))
            self.register_variable(Real("y", causality=Fmi2Causality.output))

        def do_step(self, current_time, step_size):
            self.u[0] = self.T_a
            self.y = float(self.ctrl.exchange(current_time, self.u)[0])
            return True
''')

# The fmpy child: argv = fmu, mode, n; prints one JSON line "RESULT {...}".
CHILD = textwrap.dedent(r'''
    import json, sys, time
    import fmpy
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
    path, mode, n = sys.argv[1], sys.argv[2], int(sys.argv[3])
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    ins = [v.valueReference for v in md.modelVariables if v.causality == "input"]
    outs = [v.valueReference for v in md.modelVariables if v.causality == "output"]
    logs = []
    cb = fmi2CallbackFunctions()
    cb.logger = fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, msg: logs.append(msg.decode()))
    out = {}

    def slave(d, name="bench"):
        return FMU2Slave(guid=md.guid, unzipDirectory=d, modelIdentifier=md.coSimulation.modelIdentifier,
                         instanceName=name)

    def start(f):
        f.instantiate(callbacks=cb, loggingOn=mode == "error")
        f.setupExperiment(startTime=0.0)
        f.enterInitializationMode()
        f.exitInitializationMode()

    def step(f, k):
        f.setReal(ins, [19.0 + (k % 40) * 0.06])
        f.doStep(60.0 * k, 60.0)
        return f.getReal(outs)[0]

    d = fmpy.extract(path)
    if mode == "steps":
        # argv[4], if given, is the floor FMU: timed in this same process, its runs alternating
        # with the measured FMU's, so that the difference is not one between two processes.
        f = slave(d)
        start(f)
        timed = [("us_per_step", f)]
        if len(sys.argv) > 4:
            fmd = read_model_description(sys.argv[4])
            g = FMU2Slave(guid=fmd.guid, unzipDirectory=fmpy.extract(sys.argv[4]),
                          modelIdentifier=fmd.coSimulation.modelIdentifier, instanceName="floor")
            start(g)
            timed.append(("floor_us_per_step", g))
        for key, h in timed:
            for k in range(200):
                step(h, k)
        best = {key: float("inf") for key, _ in timed}
        for rep in range(5):
            for key, h in timed:
                t0 = time.perf_counter()
                for k in range(n):
                    step(h, k)
                best[key] = min(best[key], (time.perf_counter() - t0) / n)
        for key, h in timed:
            out[key] = best[key] * 1e6
            h.freeInstance()
    elif mode == "cycles":
        # A new FMU2Slave each time: fmpy's freeInstance also unloads the binary, as its simulate_fmu does.
        done = 0
        try:
            for i in range(n):
                f = slave(d)
                start(f)
                step(f, 0)
                f.freeInstance()
                done += 1
                out["cycles"] = done
                if done % 500 == 0:
                    print("PROGRESS " + json.dumps(out), flush=True)
        except Exception as e:
            out["error"] = f"{type(e).__name__}: {e}"
        out["cycles"] = done
    elif mode == "two":
        got = []
        try:
            for round_ in range(2):
                a, b = slave(fmpy.extract(path), "a"), slave(fmpy.extract(path), "b")
                start(a)
                start(b)
                got.append([step(a, 1), step(b, 2)])
                for f in (a, b):
                    f.terminate()
                    f.freeInstance()
                    f.freeLibrary()
                print("PROGRESS " + json.dumps({"rounds": round_ + 1}), flush=True)
            c = slave(fmpy.extract(path), "c")
            start(c)
            got.append([step(c, 3)])
            c.freeInstance()
            out["ok"] = True
        except Exception as e:
            out["error"] = f"{type(e).__name__}: {e}"
        out["outputs"] = got
    elif mode == "error":
        f = slave(d)
        start(f)
        try:
            for k in range(4):
                step(f, k)
            out["raised"] = None
        except Exception as e:
            out["raised"] = f"{type(e).__name__}: {e}"
    out["log"] = logs[-3:]
    print("\nRESULT " + json.dumps(out), flush=True)
''')


def child(fmu, mode, n, env, timeout=1800, floor=None):
    extra = [str(floor)] if floor is not None else []
    p = subprocess.run([sys.executable, "-c", CHILD, str(fmu), mode, str(n), *extra], capture_output=True,
                       text=True, env=env, timeout=timeout)
    lines = [ln for ln in p.stdout.splitlines() if ln.startswith(("RESULT ", "PROGRESS "))]
    res = json.loads(lines[-1].split(" ", 1)[1]) if lines else {}
    res["returncode"] = p.returncode
    res["stderr"] = p.stderr.strip()
    if not lines or not lines[-1].startswith("RESULT "):
        res.setdefault("error", f"the process died (exit status {p.returncode})")
    return res


def c_host(exe, fmu, tmp, mode, n, env):
    from fmpy import extract, read_model_description
    md = read_model_description(str(fmu))
    d = Path(extract(str(fmu), unzipdir=str(tmp / f"c-{fmu.stem}-{mode}")))
    ins = ",".join(str(v.valueReference) for v in md.modelVariables if v.causality == "input")
    outs = ",".join(str(v.valueReference) for v in md.modelVariables if v.causality == "output")
    out = {}
    for _ in range(3 if mode == "bench" else 1):  # bench: best of 3
        p = subprocess.run([str(exe), str(d), md.coSimulation.modelIdentifier, md.guid, ins, outs, mode, str(n),
                            "60"], capture_output=True, text=True, env=env, timeout=1800)
        out.update(returncode=p.returncode, stdout=p.stdout.strip(), stderr=p.stderr.strip())
        for ln in p.stdout.splitlines():
            if ln.startswith("ns_per_step "):
                out["us_per_step"] = min(out.get("us_per_step", float("inf")), float(ln.split()[1]) / 1000.0)
            if ln.startswith("cycles "):
                out["cycles"] = int(ln.split()[1])
    return out


def direct_cost(ctrl, n):
    u = np.zeros(1)
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        for k in range(n):
            u[0] = 19.0 + (k % 40) * 0.06
            ctrl.exchange(60.0 * k, u)
        best = min(best, (time.perf_counter() - t0) / n)
    return best * 1e6


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=20000)
    ap.add_argument("--cycles", type=int, default=10000)
    ap.add_argument("--pythonfmu-path", default=None, metavar="DIR",
                    help="a folder holding the pythonfmu package (pip install --target DIR pythonfmu)")
    a = ap.parse_args(argv)
    if a.steps < 1 or a.cycles < 1:
        print("fmu_controller_vs_pythonfmu: --steps and --cycles must be >= 1", file=sys.stderr)
        return 2

    from pyctrl.controllers import Hysteresis
    from pyctrl.fmu import export_controller
    from pyctrl.fmu._build import fmi_include_dir

    env = dict(os.environ)
    if a.pythonfmu_path:
        sys.path.insert(0, a.pythonfmu_path)
        env["PYTHONPATH"] = os.pathsep.join(p for p in (a.pythonfmu_path, env.get("PYTHONPATH")) if p)
    try:
        import pythonfmu
        have_pythonfmu = True
        pythonfmu_version = getattr(pythonfmu, "__version__", "?")
    except ImportError:
        have_pythonfmu = False
        print("PythonFMU is not installed here (pip install pythonfmu): only pyctrl is measured")

    report = {}
    with tempfile.TemporaryDirectory(prefix="bench-ctrl-fmu-") as tmp:
        tmp = Path(tmp)
        (tmp / "bench_ctrls.py").write_text(CONTROLLERS)
        sys.path.insert(0, str(tmp))
        env["PYTHONPATH"] = os.pathsep.join(p for p in (str(tmp), env.get("PYTHONPATH")) if p)
        import bench_ctrls

        exe = tmp / "fmi2_host"
        subprocess.run([os.environ.get("CC", "cc"), "-std=c99", "-O2", f"-I{fmi_include_dir()}",
                        str(REPO / "tests" / "c" / "fmi2_host.c"), "-o", str(exe), "-ldl"], check=True)

        fmus = {}
        for key, target, settings in (("hysteresis", "hysteresis", '{"low": 20.0, "high": 21.0}'),
                                      ("numpy", "bench_ctrls:Affine", None),
                                      ("raises", "bench_ctrls:Raises", None)):
            fmus[("pyctrl", key)] = export_controller(target, tmp / f"pyctrl_{key}.fmu", nu=1, ny=1,
                                                      settings=settings, inputs="T_a", outputs="y").path
        # The floor: the same three FMI calls on a step that calls no Python (one sample at t=0, the
        # next in 30000 years): what the host and the FMI plumbing cost by themselves.
        fmus[("floor", "none")] = export_controller("hysteresis", tmp / "floor.fmu", nu=1, ny=1, inputs="T_a",
                                                    outputs="y", sample_period=1e12).path
        if have_pythonfmu:
            for key, imp, construct in (
                    ("hysteresis", "from pyctrl.controllers import Hysteresis", "Hysteresis(low=20.0, high=21.0)"),
                    ("numpy", "from bench_ctrls import Affine", "Affine()"),
                    ("raises", "from bench_ctrls import Raises", "Raises()")):
                name = f"pythonfmu_{key}"
                (tmp / f"{name}.py").write_text(PYTHONFMU_SLAVE.format(import_line=imp, name=name,
                                                                       construct=construct))
                # The shared module goes in as a project file: both FMUs carry it.
                subprocess.run([sys.executable, "-m", "pythonfmu", "build", "-f", str(tmp / f"{name}.py"), "-d",
                                str(tmp), str(tmp / "bench_ctrls.py")], check=True, env=env, capture_output=True)
                fmus[("pythonfmu", key)] = tmp / f"{name}.fmu"

        # Outside the repository and the temp folder: the FMU must bring or find what it needs.
        run_env = dict(env, PYTHONPATH=os.pathsep.join(p for p in env["PYTHONPATH"].split(os.pathsep)
                                                       if p != str(tmp)))
        tools = ["pyctrl"] + (["pythonfmu"] if have_pythonfmu else [])
        import sysconfig
        libpython = Path(sysconfig.get_config_var("LIBDIR") or "") / (sysconfig.get_config_var("LDLIBRARY") or "")
        preload_env = dict(run_env, LD_PRELOAD=str(libpython))
        direct = {"hysteresis": direct_cost(Hysteresis(low=20.0, high=21.0), a.steps),
                  "numpy": direct_cost(bench_ctrls.Affine(), a.steps)}
        floor = {"fmpy": child(fmus[("floor", "none")], "steps", a.steps, env).get("us_per_step"),
                 "c_host": c_host(exe, fmus[("floor", "none")], tmp, "bench", a.steps, run_env).get("us_per_step")}
        for tool in tools:
            for key in ("hysteresis", "numpy"):
                fmu = fmus[(tool, key)]
                r = report.setdefault(f"{tool}/{key}", {})
                r["fmpy"] = child(fmu, "steps", a.steps, env, floor=fmus[("floor", "none")])
                r["c_host"] = c_host(exe, fmu, tmp, "bench", a.steps, run_env)
                if "us_per_step" not in r["c_host"]:
                    # PythonFMU's binary does not link libpython (its issues #115, #192): the usual
                    # workaround is to preload it.
                    r["c_host_preload"] = c_host(exe, fmu, tmp, "bench", a.steps, preload_env)
            fmu = fmus[(tool, "hysteresis")]
            report[f"{tool}/cycles_fmpy"] = child(fmu, "cycles", a.cycles, env)
            report[f"{tool}/cycles_c"] = c_host(exe, fmu, tmp, "cycles", a.cycles, run_env)
            if report[f"{tool}/cycles_c"].get("cycles") is None:
                report[f"{tool}/cycles_c_preload"] = c_host(exe, fmu, tmp, "cycles", a.cycles, preload_env)
            report[f"{tool}/run_c"] = c_host(exe, fmu, tmp, "run", 100, run_env)
            if tool == "pythonfmu":
                report[f"{tool}/run_c_preload"] = c_host(exe, fmu, tmp, "run", 100, preload_env)
            report[f"{tool}/two"] = child(fmu, "two", 0, env)
            report[f"{tool}/error"] = child(fmus[(tool, "raises")], "error", 0, env)

    def us(x):
        return f"{x:.2f}" if isinstance(x, float) else "failed"

    print(f"\nper step (us): setReal + doStep + getReal, best of 5 runs of {a.steps} steps (C host: of 3)")
    print(f"  the controller alone (exchange called from Python): hysteresis {direct['hysteresis']:.2f}, "
          f"numpy {direct['numpy']:.2f}")
    print(f"  the floor (a step that calls no Python): fmpy {us(floor['fmpy'])} in a process of its own, "
          f"C host {us(floor['c_host'])}; each fmpy row times it again in its own process (column floor)")
    print("  overhead (fmpy) = per step - floor - the controller alone: what putting the controller behind FMI adds")
    print("  (the C host's per step includes the controller, run by the interpreter libpyctrl starts)")
    print(f"{'':24s}{'fmpy':>10s}{'floor':>10s}{'overhead':>10s}{'C host':>10s}")
    for tool in tools:
        for key in ("hysteresis", "numpy"):
            r = report[f"{tool}/{key}"]
            f, c = r["fmpy"].get("us_per_step"), r["c_host"].get("us_per_step")
            fl = r["fmpy"].get("floor_us_per_step")
            fo = f - fl - direct[key] if f and fl else None
            print(f"{tool + ' ' + key:24s}{us(f):>10s}{us(fl):>10s}{us(fo):>10s}{us(c):>10s}")
            if c is None:
                print(f"    C host: exit {r['c_host']['returncode']}: "
                      f"{(r['c_host']['stdout'] + ' ' + r['c_host']['stderr']).strip()[-300:]}")
            if "c_host_preload" in r:
                pre = r["c_host_preload"]
                print(f"    C host with LD_PRELOAD={libpython.name}: {us(pre.get('us_per_step'))} us per step, "
                      f"exit status {pre['returncode']}{': ' + pre['stderr'][-200:] if pre['stderr'] else ''}")
            if f is None:
                print(f"    fmpy: {r['fmpy'].get('error')}: {r['fmpy']['stderr'][-300:]}")
    for tool in tools:
        cf, cc = report[f"{tool}/cycles_fmpy"], report[f"{tool}/cycles_c"]
        print(f"\n{tool}: instantiate/free cycles: fmpy {cf.get('cycles', 0)} of {a.cycles}"
              f"{'' if cf.get('cycles') == a.cycles else ' (' + str(cf.get('error')) + ')'}; "
              f"C host {cc.get('cycles', 0)} of {a.cycles}"
              + ("" if cc.get("cycles") == a.cycles else f" (exit {cc['returncode']}: {cc['stderr'][-200:]})"))
        if f"{tool}/cycles_c_preload" in report:
            pre = report[f"{tool}/cycles_c_preload"]
            print(f"{tool}: C host cycles with LD_PRELOAD={libpython.name}: {pre.get('cycles', 0)} of {a.cycles}, "
                  f"exit status {pre['returncode']}{': ' + pre['stderr'][-200:] if pre['stderr'] else ''}")
        for key, what in (("run_c", "C host, 100 steps"), ("run_c_preload", f"C host with LD_PRELOAD={libpython.name}, "
                                                                          "100 steps")):
            if f"{tool}/{key}" in report:
                r = report[f"{tool}/{key}"]
                print(f"{tool}: {what}: exit status {r['returncode']}"
                      + (f", stderr: {r['stderr'][-200:]}" if r["stderr"] else "")
                      + ("" if r["returncode"] == 0 else f", stdout ends: {r['stdout'][-80:]!r}"))
        two = report[f"{tool}/two"]
        print(f"{tool}: two loads in one process: "
              + ("ok " + json.dumps(two.get("outputs")) if two.get("ok") else
                 f"FAILED: {two.get('error')}; stderr: {two['stderr'][-300:]}"))
        err = report[f"{tool}/error"]
        print(f"{tool}: a controller that raises: doStep -> {err.get('raised')}")
        for line in err.get("log", []):
            print("    log: " + line.replace("\n", "\n         "))
        if err["stderr"]:
            print("    stderr: " + err["stderr"][-800:].replace("\n", "\n            "))
    if have_pythonfmu:
        print(f"\n(PythonFMU {pythonfmu_version}, fmpy, Python {sys.version.split()[0]})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
