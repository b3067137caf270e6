# SPDX-License-Identifier: BSD-3-Clause
"""The FMI 2.0 Co-Simulation export (pyctrl fmu export, pyctrl.fmu.export_fmu) with real fmpy.

The FMU is compiled here from the sources with the system compiler, so these
tests need a C compiler, the SUNDIALS development files and fmpy.  The
comparisons against pyctrl-sim need libpyctrl_sim ($PYCTRL_LIB_DIR or an
installed pyctrl); they are skipped with the reason when it is absent.
"""
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy")
from fmpy import read_model_description  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from pyctrl import _paths  # noqa: E402
from pyctrl.controllers.hysteresis import Hysteresis  # noqa: E402
from pyctrl.fmu import FMUExportError, export_fmu  # noqa: E402

from conftest import pyctrl_child_env  # noqa: E402

WEEK = 604800.0
PERIOD = 900.0

pytestmark = pytest.mark.skipif(shutil.which(os.environ.get("CC", "cc").split()[0]) is None,
                                reason="no C compiler ($CC or cc) to build FMUs with")


def _have_sim():
    try:
        _paths.libpyctrl_sim_path()
        return True
    except FileNotFoundError:
        return False


needs_sim = pytest.mark.skipif(not _have_sim(), reason="libpyctrl_sim not found: set PYCTRL_LIB_DIR to a build "
                                                       "tree or pip install .")


def _registered_models():
    """Every model of the registry, as pyctrl-sim lists them (room if pyctrl-sim is not built)."""
    try:
        exe = _paths.sim_executable()
    except FileNotFoundError:
        return ["room"]
    out = subprocess.run([str(exe), "--list-models"], capture_output=True, text=True, timeout=60, check=True)
    return out.stdout.split()


@pytest.fixture(scope="module")
def room_fmu(tmp_path_factory):
    return export_fmu("room", tmp_path_factory.mktemp("fmu") / "room.fmu")


class Log:
    """An fmi2CallbackFunctions whose logger keeps every message."""

    def __init__(self):
        self.messages = []
        self._logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._logger

    def _log(self, env, instance, status, category, message):
        self.messages.append((status, category.decode(), message.decode()))

    def text(self):
        return "\n".join(m for _, _, m in self.messages)


def _slave(path, tmp_path, log=None, name="room1"):
    md = read_model_description(str(path))
    unzipped = fmpy.extract(str(path), unzipdir=str(tmp_path / f"unzip-{name}"))
    fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                    instanceName=name)
    vrs = {v.name: v.valueReference for v in md.modelVariables}
    return md, fmu, vrs


def _start(fmu, log=None, start=0.0, tolerance=1e-6):
    fmu.instantiate(callbacks=log.callbacks if log else None)
    fmu.setupExperiment(tolerance=tolerance, startTime=start)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()


def _run_hysteresis(fmu, vrs, period, stop):
    """Step the FMU against the Python Hysteresis; rows (t, T_a, y) after each exchange, like pyctrl-sim's."""
    ctrl = Hysteresis(low=20.0, high=21.0)
    rows = []
    n = int(round(stop / period))
    for k in range(n + 1):
        t = k * period
        t_a = fmu.getReal([vrs["T_a"]])[0]
        y = ctrl.exchange(t, np.array([t_a]))[0]
        fmu.setReal([vrs["y"]], [y])
        rows.append((t, t_a, y))
        if k < n:
            fmu.doStep(currentCommunicationPoint=t, communicationStepSize=period)
    return np.array(rows)


# ------------------------------------------------------------------ export

def test_room_fmu_validates(room_fmu):
    assert room_fmu.is_file() and room_fmu.suffix == ".fmu"
    assert validate_fmu(str(room_fmu)) == []


def test_model_description_follows_the_variable_table(room_fmu):
    md = read_model_description(str(room_fmu), validate=True)
    assert md.fmiVersion == "2.0" and md.coSimulation is not None and md.modelExchange is None
    by_name = {v.name: v for v in md.modelVariables}
    # The states are also outputs in the room, so each appears once, as the output.
    assert [v.name for v in md.modelVariables if v.causality == "output"] == ["T_a", "T_w", "T_out", "Q"]
    assert by_name["y"].causality == "input" and float(by_name["y"].start) == 0.0
    assert by_name["C_a"].causality == "parameter" and float(by_name["C_a"].start) == 2.0e6
    assert by_name["C_a"].variability == "tunable" and by_name["T_a_start"].variability == "fixed"
    assert by_name["T_a"].unit == "degC" and by_name["Q"].unit == "W"
    assert {u.name for u in md.unitDefinitions} >= {"degC", "J/K", "K/W", "W"}
    assert md.defaultExperiment.stopTime == str(WEEK) or float(md.defaultExperiment.stopTime) == WEEK
    assert {u.variable.name for u in md.outputs} == {"T_a", "T_w", "T_out", "Q"}
    # Value references are rows of the table: distinct, and the same as pyctrl describe's order.
    vrs = [v.valueReference for v in md.modelVariables]
    assert len(set(vrs)) == len(vrs)
    if _have_sim():
        import pyctrl

        table = pyctrl.describe("room")["variables"]
        for v in md.modelVariables:
            row = table[v.valueReference]
            assert row["name"] == v.name
            assert row["causality"] == {"local": "state"}.get(v.causality, v.causality)


def test_same_sources_give_the_same_guid(room_fmu, tmp_path):
    again = export_fmu("room", tmp_path / "again.fmu")
    guid = read_model_description(str(room_fmu)).guid
    assert read_model_description(str(again)).guid == guid
    other = export_fmu("room", tmp_path / "other.fmu", stop_time=86400.0)  # another description
    assert read_model_description(str(other)).guid != guid


def test_fmu_carries_its_sources_and_static_solver(room_fmu, tmp_path):
    import zipfile

    with zipfile.ZipFile(room_fmu) as z:
        names = set(z.namelist())
    md = read_model_description(str(room_fmu))
    listed = md.buildConfigurations[0].sourceFileSets[0].sourceFiles
    assert "fmi2_cs.c" in listed and "models/room/model.c" in listed
    for f in listed:
        assert "sources/" + f in names
    assert {"sources/fmu_config.h", "sources/pyctrl_model.h", "binaries/linux64/room.so"} <= names
    # SUNDIALS is linked in (when static archives exist) and kept private: only fmi2* is exported.
    unzipped = Path(fmpy.extract(str(room_fmu), unzipdir=str(tmp_path / "u")))
    nm = subprocess.run(["nm", "-D", "--defined-only", str(unzipped / "binaries/linux64/room.so")],
                        capture_output=True, text=True)
    if nm.returncode == 0:
        exported = [line.split()[-1] for line in nm.stdout.splitlines() if line.split()[1] in "TDB"]
        assert exported and all(name.startswith("fmi2") for name in exported), exported


def test_export_errors_name_the_problem(tmp_path):
    with pytest.raises(FMUExportError, match="unknown model \"nosuch\""):
        export_fmu("nosuch", tmp_path / "x.fmu")
    with pytest.raises(FMUExportError, match="must end in .fmu"):
        export_fmu("room", tmp_path / "x.zip")
    assert not any(tmp_path.iterdir())


def test_cli_export(tmp_path):
    env = pyctrl_child_env()
    out = tmp_path / "cli.fmu"
    proc = subprocess.run([sys.executable, "-m", "pyctrl.cli", "fmu", "export", "room", "--output", str(out)],
                          capture_output=True, text=True, env=env, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert Path(proc.stdout.strip()) == out.resolve() and validate_fmu(str(out)) == []
    bad = subprocess.run([sys.executable, "-m", "pyctrl.cli", "fmu", "export", "nosuch", "--output",
                          str(tmp_path / "n.fmu")], capture_output=True, text=True, env=env, timeout=300)
    assert bad.returncode == 2 and "unknown model" in bad.stderr  # bad input: 2, as everywhere


def _writable_by_us(folder):
    try:
        (folder / "probe").write_text("")
    except OSError:
        return False
    (folder / "probe").unlink()
    return True


def test_cli_refuses_a_bad_model_or_output_before_compiling(tmp_path):
    # CC names no compiler: had the export got as far as compiling, it would say so instead.
    env = pyctrl_child_env(CC=str(tmp_path / "no-such-cc"))
    a_file = tmp_path / "a_file"
    a_file.write_text("")
    (tmp_path / "a_folder.fmu").mkdir()
    locked = tmp_path / "locked"
    locked.mkdir()
    locked.chmod(0o500)
    if _writable_by_us(locked):  # root ignores the mode bits; sysfs refuses even root
        locked = Path("/sys")
    cases = [
        (["nosuch", "-o", str(tmp_path / "n.fmu")], 'unknown model "nosuch" (known: room'),
        (["room", "-o", str(a_file / "x.fmu")], f"{a_file} is a file, not a folder"),
        (["room", "-o", str(tmp_path / "missing" / "x.fmu")], "does not exist; create it first"),
        (["room", "-o", str(tmp_path / "a_folder.fmu")], "is a folder; give a file name ending in .fmu"),
        (["room", "-o", str(tmp_path / "x.zip")], "must end in .fmu"),
        (["room", "-o", str(tmp_path / "k.fmu"), "--keep-build", str(tmp_path)], "exists; give a folder that"),
        (["room", "-o", str(tmp_path / "s.fmu"), "--stop-time", "-1"], "need stop_time > start_time"),
    ]
    if not _writable_by_us(locked):
        cases.append((["room", "-o", str(locked / "x.fmu")], "is not writable"))
    try:
        for args, says in cases:
            proc = subprocess.run([sys.executable, "-m", "pyctrl.cli", "fmu", "export", *args], capture_output=True,
                                  text=True, env=env, timeout=120)
            lines = proc.stderr.strip().splitlines()
            assert proc.returncode == 2 and len(lines) == 1 and says in lines[0], (args, proc.stderr)
            assert "compiler" not in proc.stderr
    finally:
        (tmp_path / "locked").chmod(0o700)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a_file", "a_folder.fmu", "locked"]


@pytest.mark.parametrize("model", _registered_models())
def test_every_registered_model_exports_validates_and_simulates(model, tmp_path):
    path = export_fmu(model, tmp_path / f"{model}.fmu", stop_time=6 * 3600.0, step_size=900.0)
    assert validate_fmu(str(path)) == []
    # A model that cannot run on its defaults (a required file parameter)
    # must fail in the FMU the way it fails in pyctrl-sim, with its message.
    refusal = None
    try:
        exe = _paths.sim_executable()
    except FileNotFoundError:
        exe = None
    if exe is not None:
        plain = subprocess.run([str(exe), model, "--controller", "none", "--period", "900", "--stop-time", "0",
                                "--output", str(tmp_path / "defaults.csv")], capture_output=True, text=True,
                               timeout=120)
        refusal = plain.stderr.splitlines()[0].split(": ", 1)[-1] if plain.returncode != 0 else None
    if refusal is not None:
        log = Log()
        md, fmu, vrs = _slave(path, tmp_path, name=model)
        with pytest.raises(FMICallException):
            _start(fmu, log)
        assert refusal.split(": ", 1)[-1] in log.text()
        fmu.freeInstance()
        return
    result = fmpy.simulate_fmu(str(path))
    assert len(result) == 6 * 4 + 1
    outputs = [n for n in result.dtype.names if n != "time"]
    assert outputs and all(np.all(np.isfinite(result[n])) for n in outputs)


# ------------------------------------------------------------------ running

def test_simulate_fmu_matches_pyctrl_sim_with_inputs_held(room_fmu):
    result = fmpy.simulate_fmu(str(room_fmu), stop_time=86400.0, output_interval=PERIOD)
    assert np.allclose(result["time"], PERIOD * np.arange(97))
    t_a = result["T_a"]
    assert t_a[0] == 18.0 and np.all(np.diff(t_a) < 0)  # heater off (y starts at 0): the room cools
    if _have_sim():
        import pyctrl

        ref = pyctrl.simulate("room", "none", period=PERIOD, stop_time=86400.0)
        for name in ("T_a", "T_w", "T_out", "Q"):
            np.testing.assert_allclose(result[name], ref[name], rtol=0, atol=1e-6)


@needs_sim
def test_week_against_python_hysteresis_equals_pyctrl_sim_native(room_fmu, tmp_path):
    import pyctrl

    md, fmu, vrs = _slave(room_fmu, tmp_path)
    _start(fmu)
    rows = _run_hysteresis(fmu, vrs, PERIOD, WEEK)
    fmu.terminate()
    fmu.freeInstance()

    ref = pyctrl.simulate("room", "native:hysteresis", period=PERIOD, stop_time=WEEK)
    assert np.array_equal(rows[:, 0], ref.time)
    switches = np.flatnonzero(np.diff(ref["y"]))
    assert len(switches) > 20  # the week really exercises the controller
    # Same controller decisions at every sample, so the same switching times...
    assert np.array_equal(rows[:, 2], ref["y"])
    # ...and the same temperatures: same CVODE, same rtol, same restarts.
    np.testing.assert_allclose(rows[:, 1], ref["T_a"], rtol=0, atol=1e-6)


def test_instantiate_and_free_100_times_and_reset(room_fmu, tmp_path):
    md, fmu, vrs = _slave(room_fmu, tmp_path)
    fmu.instantiate()
    first = fmu.component
    for i in range(100):
        fmu.setupExperiment(tolerance=1e-6)
        fmu.enterInitializationMode()
        fmu.exitInitializationMode()
        fmu.doStep(0.0, PERIOD)
        assert fmu.getReal([vrs["T_a"]])[0] < 18.0
        fmu.terminate()
        fmu.fmi2FreeInstance(fmu.component)
        fmu.instantiate()
    assert fmu.component is not None and first is not None

    # fmi2Reset: back to the defaults, and the same trajectory again.
    def day():
        _rows = _run_hysteresis(fmu, vrs, 3600.0, 86400.0)
        return _rows
    fmu.setupExperiment(tolerance=1e-6)
    fmu.setReal([vrs["T_a_start"]], [15.0])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    assert fmu.getReal([vrs["T_a"]])[0] == 15.0
    changed = day()
    fmu.reset()
    assert fmu.getReal([vrs["T_a_start"]])[0] == 18.0
    fmu.setupExperiment(tolerance=1e-6)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    default = day()
    fmu.reset()
    fmu.setupExperiment(tolerance=1e-6)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    assert np.array_equal(day(), default)
    assert not np.array_equal(changed[:, 1], default[:, 1])
    fmu.terminate()
    fmu.freeInstance()

    # Loading and unloading the library (static SUNDIALS inside) repeatedly.
    for i in range(5):
        _, f, _ = _slave(room_fmu, tmp_path, name=f"again{i}")
        _start(f)
        f.doStep(0.0, PERIOD)
        f.terminate()
        f.freeInstance()


def test_bad_calls_return_error_with_a_logged_message(room_fmu, tmp_path):
    log = Log()
    md, fmu, vrs = _slave(room_fmu, tmp_path)
    fmu.instantiate(callbacks=log.callbacks)

    with pytest.raises(FMICallException):
        fmu.getReal([999])
    assert "fmi2GetReal: unknown value reference 999" in log.text()
    assert log.messages[-1][0] == 3 and log.messages[-1][1] == "logStatusError"  # fmi2Error

    with pytest.raises(FMICallException):
        fmu.setReal([vrs["T_out"]], [1.0])
    assert "T_out (value reference" in log.text() and "an output and cannot be set" in log.text()
    with pytest.raises(FMICallException):
        fmu.getString([0])
    assert "fmi2GetString: unknown value reference 0" in log.text()
    with pytest.raises(FMICallException):
        fmu.getInteger([1])
    assert "no Integer variables" in log.text()
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, PERIOD)  # before initialisation
    assert "fmi2DoStep: not allowed in instantiated mode" in log.text()

    fmu.setupExperiment(tolerance=1e-6)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    with pytest.raises(FMICallException):
        fmu.setReal([vrs["T_a_start"]], [10.0])
    assert "parameter T_a_start (value reference" in log.text() and "is fixed" in log.text()
    with pytest.raises(FMICallException):
        fmu.doStep(100.0, PERIOD)
    assert "currentCommunicationPoint 100 is not the FMU's time 0" in log.text()
    with pytest.raises(FMICallException):
        fmu.getFMUstate()
    assert "fmi2GetFMUstate is not supported" in log.text()
    with pytest.raises(FMICallException):
        fmu.setReal([vrs["y"]], [float("nan")])
    assert "must be finite" in log.text()
    # None of this broke the instance: it still steps.
    fmu.doStep(0.0, PERIOD)
    assert fmu.getReal([vrs["T_a"]])[0] < 18.0
    fmu.terminate()
    fmu.freeInstance()


def test_wrong_guid_is_refused_with_a_message(room_fmu, tmp_path):
    log = Log()
    md, fmu, vrs = _slave(room_fmu, tmp_path)
    fmu.guid = "{00000000-0000-0000-0000-000000000000}"
    with pytest.raises(Exception, match="Failed to instantiate"):
        fmu.instantiate(callbacks=log.callbacks)
    assert "does not match this binary's" in log.text()
    fmu.freeLibrary()


def test_tunable_parameter_changes_the_plant_between_steps(room_fmu, tmp_path):
    md, fmu, vrs = _slave(room_fmu, tmp_path)
    _start(fmu)
    fmu.setReal([vrs["y"]], [1.0])
    fmu.doStep(0.0, 3600.0)
    base = fmu.getReal([vrs["T_a"]])[0]
    fmu.setReal([vrs["Q_h"]], [0.0])  # tunable: heater power gone from now on
    assert fmu.getReal([vrs["Q"]])[0] == 0.0
    fmu.doStep(3600.0, 3600.0)
    assert fmu.getReal([vrs["T_a"]])[0] < base
    fmu.terminate()
    fmu.freeInstance()


def test_a_parameter_outside_its_range_is_refused_by_the_fmu_as_by_pyctrl_sim(room_fmu, tmp_path):
    """C_a = -1 went in and ended in a CVODE failure at the first step (issue 12); now fmi2SetReal refuses it."""
    log = Log()
    md, fmu, vrs = _slave(room_fmu, tmp_path)
    fmu.instantiate(callbacks=log.callbacks)
    fmu.setupExperiment(tolerance=1e-6)
    with pytest.raises(FMICallException):
        fmu.setReal([vrs["C_a"]], [-1.0])
    assert "fmi2SetReal: parameter C_a (value reference" in log.text()
    assert "= -1 is outside its range (0, inf) J/K (model room" in log.text()
    with pytest.raises(FMICallException):
        fmu.setReal([vrs["T_a_start"]], [1e6])
    assert "T_a_start" in log.text() and "outside its range [-100, 200] degC" in log.text()
    # A refused call changes nothing: the defaults stand, and the instance runs.
    fmu.setReal([vrs["C_a"]], [2.0e6])
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    fmu.doStep(0.0, PERIOD)
    assert 0.0 < fmu.getReal([vrs["T_a"]])[0] < 30.0
    fmu.terminate()
    fmu.freeInstance()
