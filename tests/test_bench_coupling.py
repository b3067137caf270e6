# SPDX-License-Identifier: BSD-3-Clause
"""The coupling benchmark (issue #4): every method simulates the same thing, and a short
``pyctrl bench coupling`` (one day, steps 900 and 3600 s, every method, both models, one run)
writes its CSV, JSON and plots.  Also the pieces of method 3 (the spawn controller and
onecall) and of the extrapolation of slow runs.

The short benchmark runs once per session (module fixture) and the agreement checks read
the trajectories it wrote, so the whole file stays well under two minutes.

The OpenModelica methods (omc_native, omc_pyctrl and, where the Buildings library is set up,
omc_buildings) run on HysteresisRoom over six hours at a 300 s step: two small compilations.
Without omc they skip, unless PYCTRL_REQUIRE_OPENMODELICA=1 (CI), then they fail.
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
               "--methods", ",".join(METHODS), "--output", str(out)])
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


def test_plots_can_be_redrawn_from_the_csv(short_bench, tmp_path):
    """``python -m pyctrl.bench.plots``: the figures from a coupling.csv alone (how docs/img is drawn)."""
    p = subprocess.run([sys.executable, "-m", "pyctrl.bench.plots", str(short_bench / "coupling.csv"), "--days", "1",
                        "-o", str(tmp_path)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr
    for model in MODELS:
        assert (tmp_path / f"coupling_{model}.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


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


# ---------------------------------------------------------------- OpenModelica methods

OMC_HORIZON_DAYS = 0.25
OMC_STEP = 300.0


def _omc_or_skip():
    from pyctrl import _omc

    if _omc.find_omc() is None:
        if _omc.required():
            pytest.fail(f"{_omc.not_found_message()}; {_omc.REQUIRE_ENV}=1 demands OpenModelica")
        pytest.skip(_omc.not_found_message())


def _buildings_reason():
    from pyctrl.bench import omc

    try:
        omc.buildings_ready()
    except omc.Unavailable as e:
        return str(e)
    return None


@pytest.fixture(scope="module")
def omc_bench(tmp_path_factory):
    """``pyctrl bench coupling --models room`` with native and the omc methods, six hours at 300 s."""
    _omc_or_skip()
    from pyctrl.cli import main

    methods = ["native", "omc_native", "omc_pyctrl"] + ([] if _buildings_reason() else ["omc_buildings"])
    out = tmp_path_factory.mktemp("coupling_omc")
    # A child process, so that a failure shows the benchmark's own message.
    p = subprocess.run([sys.executable, "-c", "import sys; from pyctrl.cli import main; sys.exit(main(sys.argv[1:]))",
                        "bench", "coupling", "--models", "room", "--methods", ",".join(methods), "--days",
                        repr(OMC_HORIZON_DAYS), "--steps", repr(OMC_STEP), "--repeat", "1", "--quiet",
                        "--output", str(out)], capture_output=True, text=True)
    assert p.returncode == 0, p.stderr[-4000:]
    return out, methods


pytestmark_omc = pytest.mark.openmodelica


@pytestmark_omc
def test_omc_methods_report_omc_timers(omc_bench):
    out, methods = omc_bench
    with open(out / "coupling.csv", newline="") as f:
        rows = {r["method"]: r for r in csv.DictReader(f)}
    assert set(rows) == set(methods)
    calls = int(OMC_HORIZON_DAYS * DAY / OMC_STEP) + 1
    for name in methods:
        r = rows[name]
        assert int(r["calls"]) == calls
        if name.startswith("omc_"):
            init, loop, event, run = (float(r[k]) for k in ("init_s", "loop_s", "event_s", "run_s"))
            assert 0 <= event <= loop <= run and init >= 0, name
            # The timers are omc's, inside the process: together below its wall time.
            assert init + run <= float(r["wall_s"]), name
        else:
            assert r["loop_s"] == "" and r["init_s"] == ""
    # libpyctrl starts its interpreter when the controller is constructed, in omc's initialisation.
    assert float(rows["omc_pyctrl"]["init_s"]) > float(rows["omc_native"]["init_s"])
    report = json.loads((out / "coupling.json").read_text())
    stats = next(r for r in report["runs"] if r["method"] == "omc_pyctrl")["omc_stats"][0]
    assert stats["time events"] >= calls


@pytestmark_omc
def test_omc_pyctrl_decides_exactly_as_the_modelica_hysteresis(omc_bench):
    from pyctrl.bench.coupling import read_trajectory

    out, methods = omc_bench
    ref = read_trajectory(out / "trajectories" / f"room_omc_native_{OMC_STEP:g}.csv")
    assert len(ref.time) == int(OMC_HORIZON_DAYS * DAY / OMC_STEP) + 1
    switches = ref.switching_times()[0]
    # The room starts at 18 degC: on at t = 0, and it must switch back and forth within six hours.
    assert ref.y[0, 0] == 1.0 and len(switches) >= 2
    for name in methods:
        if name in ("omc_native", "native"):
            continue
        traj = read_trajectory(out / "trajectories" / f"room_{name}_{OMC_STEP:g}.csv")
        np.testing.assert_array_equal(traj.y, ref.y, err_msg=f"{name}: decisions differ from omc_native")
        # Same equations, solver and decisions: the same numbers.
        assert np.max(np.abs(traj.T - ref.T)) < 1e-9, name
    agreement = {r["method"]: r for r in json.loads((out / "coupling.json").read_text())["agreement_with_native"]}
    assert agreement["omc_pyctrl"]["reference"] == "omc_native"
    assert agreement["omc_pyctrl"]["command_mismatches"] == 0


@pytestmark_omc
def test_omc_native_agrees_with_pyctrl_sim(omc_bench):
    """OpenModelica (DASSL) and pyctrl-sim (CVODE) on the same room: same switching, close temperatures."""
    from pyctrl.bench.coupling import read_trajectory

    out, _ = omc_bench
    c = read_trajectory(out / "trajectories" / f"room_native_{OMC_STEP:g}.csv")
    o = read_trajectory(out / "trajectories" / f"room_omc_native_{OMC_STEP:g}.csv")
    np.testing.assert_array_equal(o.switching_times()[0], c.switching_times()[0])
    assert np.max(np.abs(o.T - c.T)) < 0.01


@pytestmark_omc
def test_omc_buildings_runs_where_the_library_is_set_up(omc_bench):
    why = _buildings_reason()
    if why:
        pytest.skip(f"omc_buildings not set up: {why}")
    out, methods = omc_bench
    assert "omc_buildings" in methods
    agreement = {r["method"]: r for r in json.loads((out / "coupling.json").read_text())["agreement_with_native"]}
    assert agreement["omc_buildings"]["command_mismatches"] == 0


@pytestmark_omc
def test_bench_calls_measures_each_omc_method(tmp_path, capsys):
    """``pyctrl bench calls`` on two short lengths: omc's timers, max RSS, the same temperatures."""
    _omc_or_skip()
    from pyctrl.cli import main

    rc = main(["bench", "calls", "--calls", "50,200", "--methods", "omc_native,omc_pyctrl", "--quiet",
               "--output", str(tmp_path)])
    assert rc == 0, capsys.readouterr().err
    report = json.loads((tmp_path / "calls.json").read_text())
    rows = {(r["calls"], r["method"]): r for r in report["results"]}
    assert set(rows) == {(n, m) for n in (50, 200) for m in ("omc_native", "omc_pyctrl")}
    for (n, m), r in rows.items():
        assert r["loop_s"] > 0 and r["init_s"] >= 0
        assert r["max_dT_K_vs_native"] == 0.0, (n, m)
        if Path("/usr/bin/time").is_file():
            # The embedded interpreter alone is several MB.
            assert r["max_rss_mb"] > 1
        if m == "omc_native":
            assert r["us_per_call_over_native"] == 0.0
    assert "us/call over native" in capsys.readouterr().out


def test_omc_method_without_a_modelica_twin_is_skipped_with_a_message(tmp_path, capsys):
    """The neighbourhood has no Modelica twin: omc_native on it is skipped, said on stderr and kept in the JSON."""
    _omc_or_skip()
    from pyctrl.cli import main

    rc = main(["bench", "coupling", "--models", "neighborhood", "--methods", "omc_native", "--days", "0.01",
               "--steps", "36", "--repeat", "1", "--quiet", "--output", str(tmp_path)])
    err = capsys.readouterr().err
    assert rc == 0
    assert "omc_native on neighborhood skipped: no Modelica twin" in err
    report = json.loads((tmp_path / "coupling.json").read_text())
    assert report["results"] == []
    assert [(s["model"], s["method"]) for s in report["skipped"]] == [("neighborhood", "omc_native")]


def test_buildings_function_is_the_same_law_as_the_python_hysteresis():
    from pyctrl.bench import buildings_hysteresis as B
    from pyctrl.bench.methods import SETTINGS
    from pyctrl.controllers import Hysteresis

    assert (B.LOW, B.HIGH) == (SETTINGS["low"], SETTINGS["high"])
    seq = [19.0, 20.5, 21.5, 20.5, float("nan"), 19.9, 21.0, 20.0, 22.0]
    # One input: floats in and out, the state coming back as the last element.
    h, state = Hysteresis(**SETTINGS), None
    for k, x in enumerate(seq):
        y, state = B.hysteresis(x, state)
        assert y == h.exchange(60.0 * k, np.array([x]))[0], (k, x)
    # Three inputs: lists in and out.
    h, state = Hysteresis(**SETTINGS), None
    for k, x in enumerate(seq):
        u = [x, 41.0 - x, 20.5]
        y, state = B.hysteresis(u, state)
        assert y == list(h.exchange(60.0 * k, np.array(u))), (k, u)


# ---------------------------------------------------------------- argument errors (issue 12)

def _cli(capsys, *argv):
    from pyctrl.cli import main

    rc = main(list(argv))
    err = capsys.readouterr().err.strip()
    return rc, err


def test_coupling_with_an_unknown_model_says_so_before_any_work(tmp_path, capsys):
    out = tmp_path / "out"
    rc, err = _cli(capsys, "bench", "coupling", "--models", "nosuch", "--output", str(out))
    assert rc == 2
    assert len(err.splitlines()) == 1 and "nosuch" in err and "--models" in err
    assert not out.exists(), "work started: the output folder was created"


@pytest.mark.parametrize("what", ["file", "unwritable"])
def test_coupling_output_that_is_a_file_or_not_writable_is_refused(tmp_path, capsys, what):
    if what == "file":
        out = tmp_path / "taken"
        out.write_text("x")
    else:
        if os.geteuid() == 0:
            pytest.skip("root can write into any folder")
        parent = tmp_path / "ro"
        parent.mkdir()
        parent.chmod(0o500)
        out = parent / "out"
    rc, err = _cli(capsys, "bench", "coupling", "--models", "room", "--methods", "native", "--output", str(out))
    assert rc == 2
    assert len(err.splitlines()) == 1 and str(out) in err


def test_micro_output_that_is_a_folder_is_refused_before_any_work(tmp_path, capsys):
    work = tmp_path / "work"
    rc, err = _cli(capsys, "bench", "micro", "--output", str(tmp_path) + os.sep, "--workdir", str(work))
    assert rc == 2
    assert len(err.splitlines()) == 1 and "is a folder" in err
    assert not work.exists(), "work started: the work folder was created"
    rc, err = _cli(capsys, "bench", "micro", "--output", str(tmp_path / "missing" / "m.json"), "--workdir", str(work))
    assert rc == 2 and len(err.splitlines()) == 1 and "does not exist" in err
    taken = tmp_path / "taken"
    taken.write_text("x")
    rc, err = _cli(capsys, "bench", "micro", "--output", str(tmp_path / "m.json"), "--workdir", str(taken))
    assert rc == 2 and len(err.splitlines()) == 1 and "not a folder" in err
    assert not (tmp_path / "m.json").exists()
