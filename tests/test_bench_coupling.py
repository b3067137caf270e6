# SPDX-License-Identifier: BSD-3-Clause
"""The coupling benchmark (issue #4): every method simulates the same thing, and a short
``pyctrl bench coupling`` (one day, steps 900 and 3600 s, every method, both models, one run)
writes its CSV, JSON and plots.  Also the pieces of method 3 (the spawn controller and
onecall) and of the extrapolation of slow runs.

The short benchmark runs once per session (module fixture) and the agreement checks read
the trajectories it wrote, so the whole file stays well under two minutes.
"""
import csv
import json
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pyctrl import _paths


def _have(fn):
    try:
        fn()
        return True
    except FileNotFoundError:
        return False


pytestmark = [
    pytest.mark.skipif(not (_have(_paths.sim_executable) and _have(_paths.libpyctrl_sim_path)),
                       reason="pyctrl-sim / libpyctrl_sim not built (set PYCTRL_LIB_DIR)"),
]

MODELS = ("building", "hydronic")
METHODS = ("native", "pyctrl", "pyctrl_inprocess", "spawn", "fmu", "restart")
STEPS = (900.0, 3600.0)
DAY = 86400.0


def _need_fmu_tools():
    pytest.importorskip("fmpy")
    pytest.importorskip("matplotlib")
    pytest.importorskip("pvlib")
    if shutil.which(os.environ.get("CC", "cc")) is None:
        pytest.skip("no C compiler to export the FMUs")


@pytest.fixture(scope="module")
def short_bench(tmp_path_factory):
    """``pyctrl bench coupling --days 1 --steps 900,3600 --repeat 1`` with every method and model."""
    _need_fmu_tools()
    from pyctrl.cli import main

    out = tmp_path_factory.mktemp("coupling")
    rc = main(["bench", "coupling", "--days", "1", "--steps", "900,3600", "--repeat", "1", "--quiet",
               "--output", str(out)])
    assert rc == 0
    return out


def _states(model):
    import pyctrl

    return sum(1 for v in pyctrl.describe(model)["variables"] if v["causality"] == "state")


def test_short_benchmark_writes_csv_json_and_plots(short_bench):
    with open(short_bench / "coupling.csv", newline="") as f:
        reader = csv.DictReader(f)
        assert reader.fieldnames[:6] == ["model", "method", "step_s", "wall_s", "runs", "states"]
        rows = list(reader)
    assert {(r["model"], r["method"], float(r["step_s"])) for r in rows} == {
        (m, k, s) for m in MODELS for k in METHODS for s in STEPS}
    assert len(rows) == len(MODELS) * len(METHODS) * len(STEPS)
    for r in rows:
        assert float(r["wall_s"]) > 0
        assert int(r["runs"]) == 1
        assert int(r["states"]) == _states(r["model"])
        assert int(r["calls"]) == int(DAY / float(r["step_s"])) + 1
        # One day is far below --max-calls: nothing is extrapolated.
        assert r["extrapolated"] == "false" and float(r["measured_horizon_s"]) == DAY
    report = json.loads((short_bench / "coupling.json").read_text())
    assert len(report["runs"]) == len(rows)
    assert all(len(r["wall_s"]) == 1 for r in report["runs"])
    for name in ["coupling_building.png", "coupling_hydronic.png", "figure1.png"]:
        data = (short_bench / name).read_bytes()
        assert data[:8] == b"\x89PNG\r\n\x1a\n" and len(data) > 10000, name
    # The default weather is the synthetic year, written once for every method.
    assert Path(report["config"]["weather"]) == (short_bench / "weather_synthetic.mos").resolve()


@pytest.mark.parametrize("model", MODELS)
def test_every_method_gives_the_same_switching_and_temperatures(short_bench, model):
    from pyctrl.bench.coupling import read_trajectory

    ref = read_trajectory(short_bench / "trajectories" / f"{model}_native_900.csv")
    assert len(ref.time) == int(DAY / 900) + 1
    ref_switch = ref.switching_times()
    # The check means something only if the hysteresis actually switched in every zone.
    assert all(len(s) >= 2 for s in ref_switch)
    assert np.all((ref.T > 15.0) & (ref.T < 26.0))
    for method in METHODS[1:]:
        traj = read_trajectory(short_bench / "trajectories" / f"{model}_{method}_900.csv")
        np.testing.assert_allclose(traj.time, ref.time, rtol=0, atol=1e-9, err_msg=method)
        for zone, (a, b) in enumerate(zip(ref_switch, traj.switching_times()), start=1):
            np.testing.assert_array_equal(b, a, err_msg=f"{model} {method}: switching times of zone {zone}")
        # Same C loop (native, pyctrl, spawn) or an equal restart of CVODE at each step
        # (fmu, restart): agreement to the solver's tolerance, far below the 1 K band.
        assert np.max(np.abs(traj.T - ref.T)) < 0.01, f"{model} {method}"


def test_agreement_is_reported_in_the_json(short_bench):
    report = json.loads((short_bench / "coupling.json").read_text())
    rows = report["agreement_with_native"]
    assert {(r["model"], r["method"], r["step_s"]) for r in rows} == {
        (m, k, s) for m in MODELS for k in METHODS[1:] for s in STEPS}
    assert all(r["command_mismatches"] == 0 and r["max_dT_K"] < 0.01 for r in rows)


def test_slow_runs_are_limited_and_extrapolated(tmp_path):
    from pyctrl.bench import methods as M

    case = M.Case("building", 3600.0, DAY, None, tmp_path, max_calls=4)
    for run in (M.run_restart, M.run_spawn):
        r = run(case, keep=True)
        assert r.extrapolated and r.calls == 4
        assert r.measured_horizon_s == 3 * 3600.0 and r.full_horizon_s == DAY
        assert r.wall_s == pytest.approx(r.measured_wall_s * DAY / (3 * 3600.0))
        traj = M.trajectory(r)
        assert len(traj.time) == 4 and traj.time[-1] == 3 * 3600.0
    # Methods without a cap run the full horizon.
    r = M.run_native(case)
    assert not r.extrapolated and r.calls == 25


def test_spawn_controller_reports_the_python_error_and_cleans_up(tmp_path):
    env = dict(os.environ, TMPDIR=str(tmp_path), PYCTRL_PYTHON=sys.executable)
    from pyctrl.bench.methods import child_env

    env["PYTHONPATH"] = child_env()["PYTHONPATH"]
    p = subprocess.run([str(_paths.sim_executable()), "building", "--controller", "spawn:pyctrl.controllers:Nope",
                        "--period", "900", "--stop-time", "1800", "--output", str(tmp_path / "r.csv")],
                       env=env, capture_output=True, text=True)
    assert p.returncode == 1
    assert "spawn:pyctrl.controllers:Nope" in p.stderr and "has no attribute 'Nope'" in p.stderr
    assert not list(tmp_path.glob("pyctrl-spawn-*")), "the spawn controller left its temporary folder"


def test_onecall_keeps_the_controller_state_in_its_file(tmp_path):
    from pyctrl.bench.methods import child_env

    env = child_env()

    def call(state, t, u):
        p = subprocess.run([sys.executable, "-m", "pyctrl.bench.onecall", str(state), "pyctrl.controllers:Hysteresis",
                            '{"low": 20, "high": 21}', "3", str(t), *map(str, u)], env=env,
                           capture_output=True, text=True)
        assert p.returncode == 0, p.stderr
        return [float(v) for v in p.stdout.split()]

    state = tmp_path / "h.pickle"
    assert call(state, 0, [19.0, 22.0, 20.5]) == [1.0, 0.0, 0.0]
    assert state.is_file()
    # Inside the band the outputs hold: only the pickled state can know them.
    assert call(state, 60, [20.5, 20.5, 20.5]) == [1.0, 0.0, 0.0]
    assert call(tmp_path / "fresh.pickle", 60, [20.5, 20.5, 20.5]) == [0.0, 0.0, 0.0]


def test_micro_benchmark_measures_every_mechanism(tmp_path):
    _need_fmu_tools()
    from pyctrl.bench import micro

    out = tmp_path / "micro.json"
    report = micro.run(calls=2000, slow_calls=2, pingpong_calls=20, repeat=1, workdir=tmp_path / "w", output=out)
    names = [r["mechanism"] for r in report["results"]]
    assert names[0] == "pyctrl (C loop)"
    assert {"FMU step (fmpy)", "file ping-pong", "new interpreter per call (onecall)"} <= set(names)
    assert all(r["us"] > 0 for r in report["results"])
    assert json.loads(out.read_text())["results"] == report["results"]
    assert "us/exchange" in micro.format_table(report)
