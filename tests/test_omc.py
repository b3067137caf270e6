# SPDX-License-Identifier: BSD-3-Clause
"""PyCtrl in a real OpenModelica: the OpenModelica stage of tools/test.sh.

With omc (found by pyctrl._omc.find_omc: $PYCTRL_OMC, PATH, $OPENMODELICAHOME)
these tests

- run the shipped .mos script of every example listed in
  modelica/PyCtrl/Examples/package.order, and check that it simulates to its
  stop time;
- compare PyCtrl.Examples.HysteresisRoom with pyctrl-sim's C model "room"
  sample by sample (heater decisions identical, T_a within 2e-6 K, both at
  tolerance 1e-10);
- check that a subclass of pyctrl's Hysteresis is called once per sample;
- stop a simulation with the Python text for unknown settings, a missing
  module, invalid JSON and a raising exchange;
- run two controllers in one model, and construct, destroy and construct
  controllers again in one process (tests/modelica/PyCtrlTests.mo, compiled
  without the Modelica Standard Library, which the core does not need);
- simulate HysteresisRoom from the pip-installed copy of the package, in place.

omc writes the generated code and executables into the folder it runs in,
so the tests work on a copy of the source tree's package in a temporary
folder.  To keep the number of compilations small, each model is compiled
once and its executable is run again with -overrideFile (new string
parameters), -tolerance or -r where a test needs another run.

Without omc the tests skip, saying so; PYCTRL_REQUIRE_OPENMODELICA=1 (set by
.ci/run) turns that skip into a failure.
"""
import os
import re
import shutil
from pathlib import Path

import numpy as np
import pytest

import pyctrl
from pyctrl import _omc

pytestmark = pytest.mark.openmodelica

ROOT = Path(__file__).resolve().parent.parent
SOURCE_PACKAGE = ROOT / "modelica" / "PyCtrl"
TEST_MODELS = ROOT / "tests" / "modelica" / "PyCtrlTests.mo"
SCRIPTS = Path("Resources") / "Scripts" / "OpenModelica"
LIBRARY = Path("Resources") / "Library" / "linux64" / "libpyctrl.so"


def examples():
    """The example models, in the order of Examples/package.order.

    An entry is an example when it is a (non-partial) model in its own file;
    sub-packages such as Examples.BaseClasses are not.
    """
    folder = SOURCE_PACKAGE / "Examples"
    names = [line.strip() for line in (folder / "package.order").read_text().splitlines() if line.strip()]
    model = re.compile(r"^\s*(?:encapsulated\s+)?model\s+(\w+)", re.M)
    return [n for n in names if (folder / f"{n}.mo").is_file()
            and n in model.findall((folder / f"{n}.mo").read_text())]


def _unavailable(message):
    if _omc.required():
        pytest.fail(f"{message}; {_omc.REQUIRE_ENV}=1 demands OpenModelica")
    pytest.skip(message)


@pytest.fixture(scope="module")
def omc():
    found = _omc.find_omc()
    if found is None:
        _unavailable(_omc.not_found_message())
    return found


@pytest.fixture(scope="module")
def package(omc, tmp_path_factory):
    """A copy of modelica/PyCtrl, with the libpyctrl.so that the CMake build put into it."""
    if not (SOURCE_PACKAGE / LIBRARY).is_file():
        _unavailable(f"{SOURCE_PACKAGE / LIBRARY} is missing: build first (cmake --build build, or tools/setup.sh)")
    copy = tmp_path_factory.mktemp("omc") / "PyCtrl"
    # Only what a user's copy holds: earlier runs in the source tree may have
    # left generated code and results in the scripts folder.
    shutil.copytree(SOURCE_PACKAGE, copy, ignore=shutil.ignore_patterns("*_res.mat", "*.c", "*.o", "*.log"))
    return copy


@pytest.fixture(scope="module")
def run_example(omc, package):
    """run_example(name) -> (completed omc process, its folder); each script runs once per module."""
    done = {}

    def run(name):
        if name not in done:
            script = package / SCRIPTS / f"{name}.mos"
            if not script.is_file():
                pytest.fail(f"example {name} has no script {SCRIPTS / (name + '.mos')} in {SOURCE_PACKAGE}")
            done[name] = (_omc.run_mos(omc, script), script.parent)
        return done[name]

    return run


def _omc_errors(out):
    """omc's own error lines ("Error: ..." or "[file:line] Error: ..."), not a Python ValueError: in a message."""
    return [line for line in out.splitlines() if re.search(r'(?:^|[\]"]\s?)Error:', line)]


def _check_simulated(p, what):
    """The omc output of a script whose last simulate() must have succeeded; returns that record."""
    out = p.stdout
    assert p.returncode == 0, f"{what}: omc exited with {p.returncode}:\n{out[-3000:]}\n{p.stderr[-2000:]}"
    errors = _omc_errors(out)
    assert not errors, f"{what}: omc reported errors:\n" + "\n".join(errors)
    records = _omc.simulate_records(out)
    assert records, f"{what}: no simulate() record in omc's output:\n{out[-3000:]}"
    rec = records[-1]
    assert rec["resultFile"], f"{what}: the simulation failed:\n{rec['messages']}"
    assert "The simulation finished successfully" in rec["messages"], rec["messages"]
    return rec


def _stop_time(rec):
    return float(re.search(r"stopTime = ([^,]+)", rec["simulationOptions"]).group(1))


def _after_events(time, instants):
    """Row index of the last row at each instant: the values after that instant's event."""
    idx = []
    for s in instants:
        rows = np.nonzero(time == s)[0]
        assert rows.size, f"no result row at the sample instant t={s}"
        idx.append(rows[-1])
    return np.array(idx)


def _model_text_string(text, name):
    """The value of a string modification name="..." in Modelica text, unescaped."""
    m = re.search(name + r'\s*=\s*"((?:[^"\\]|\\.)*)"', text)
    assert m, f"no {name}=\"...\" in the model"
    return m.group(1).replace('\\"', '"')


def _lines(log):
    return log.read_text().splitlines() if log.exists() else []


# --------------------------------------------------------------------- the examples


def test_every_example_has_an_openmodelica_script():
    names = examples()
    assert names, "Examples/package.order lists no example"
    missing = [n for n in names if not (SOURCE_PACKAGE / SCRIPTS / f"{n}.mos").is_file()]
    assert not missing, f"examples without a script in {SOURCE_PACKAGE / SCRIPTS}: {missing}"


@pytest.mark.parametrize("name", examples())
def test_example_script_simulates(run_example, name):
    """omc <Name>.mos, run in the script's folder as the User's Guide says, simulates to the stop time."""
    p, folder = run_example(name)
    rec = _check_simulated(p, f"{name}.mos")
    result = Path(rec["resultFile"])
    assert result.is_file() and result.parent == folder, rec["resultFile"]
    t = _omc.read_result(result, ["time"])["time"]
    assert t[-1] == pytest.approx(_stop_time(rec)), f"{name} stopped at t={t[-1]}"


# ------------------------------------------------------------ HysteresisRoom in detail

ROOM_TOLERANCE = 1e-10
ROOM_MAX_DT = 2e-6  # K; DASSL against CVODE at tolerance 1e-10 (measured 2.1e-7 K)


@pytest.fixture(scope="module")
def room(run_example):
    """The HysteresisRoom script's run, its executable, and the model's controller and sampling."""
    p, folder = run_example("HysteresisRoom")
    rec = _check_simulated(p, "HysteresisRoom.mos")
    text = (SOURCE_PACKAGE / "Examples" / "HysteresisRoom.mo").read_text()
    period = float(re.search(r"samplePeriod\s*=\s*([0-9.eE+-]+)", text).group(1))
    return {
        "exe": folder / "HysteresisRoom",
        "folder": folder,
        "target": _model_text_string(text, "target"),
        "settings": _model_text_string(text, "settings"),
        "period": period,
        "stop": _stop_time(rec),
    }


def _room_run(room, cwd, *args):
    p = _omc.run_executable(room["exe"], ["-r=room_res.mat", *args], cwd=cwd)
    assert p.returncode == 0 and "The simulation finished successfully" in p.stdout, p.stdout[-3000:]
    return _omc.read_result(cwd / "room_res.mat", ["time", "T_a", "y"])


def test_hysteresis_room_agrees_with_pyctrl_sim(room, tmp_path):
    """Every heater decision identical to pyctrl-sim's, T_a within ROOM_MAX_DT at tolerance 1e-10."""
    om = _room_run(room, tmp_path, f"-tolerance={ROOM_TOLERANCE:g}")
    sim = pyctrl.simulate("room", room["target"], room["settings"], period=room["period"],
                          stop_time=room["stop"], rtol=ROOM_TOLERANCE)
    instants = sim["time"]
    assert instants.size == int(room["stop"] // room["period"]) + 1
    at = _after_events(om["time"], instants)
    decisions = om["y"][at]
    differ = np.nonzero(decisions != sim["y"])[0]
    assert differ.size == 0, f"{differ.size} of {instants.size} decisions differ, first at t={instants[differ[0]]}"
    assert 0 < np.sum(np.diff(decisions) != 0), "the heater never switched: the comparison proves nothing"
    dT = np.max(np.abs(om["T_a"][at] - sim["T_a"]))
    assert dT < ROOM_MAX_DT, f"T_a differs by up to {dT:.3g} K"


def test_hysteresis_subclass_is_called_once_per_sample(room, tmp_path):
    """A counting subclass of pyctrl.controllers.Hysteresis, in place of the example's controller."""
    overrides = tmp_path / "counting.txt"
    overrides.write_text("con.target=pyctrl_fixtures.omc:CountingHysteresis\n"
                         'con.settings={"log": "count.log"}\n')
    counted = _room_run(room, tmp_path, f"-overrideFile={overrides}")
    samples = int(room["stop"] // room["period"]) + 1
    log = _lines(tmp_path / "count.log")
    assert log, "the subclass's close() wrote nothing: was it built?"
    assert log[-1].split()[2:] == [f"calls={samples}", "repeated_times=0"], log
    plain = _room_run(room, tmp_path)
    instants = np.arange(samples) * room["period"]
    assert np.array_equal(counted["y"][_after_events(counted["time"], instants)],
                          plain["y"][_after_events(plain["time"], instants)]), "the subclass changed the decisions"


# ------------------------------------------- the test models: errors, two controllers, rebuilds


@pytest.fixture(scope="module")
def models(omc, package):
    """Compile and simulate tests/modelica/PyCtrlTests.mo's models in one omc run.

    TwoControllers is simulated with controller a raising in exchange (through
    simulate(simflags=...), so the error is read where a user reads it); its
    executable then serves every other TwoControllers case.  omc gets an empty
    library folder: the core of PyCtrl needs no Modelica Standard Library,
    although the package's uses annotation names it for the building examples.
    """
    work = package.parent / "tests"
    work.mkdir()
    no_msl = package.parent / "empty-omlibrary"
    no_msl.mkdir()
    (work / "raise.txt").write_text("targetA=pyctrl_fixtures.core:RaisesInExchange\n"
                                    'settingsA={"fail_at": 30}\n')
    script = (f'loadFile("{package / "package.mo"}"); getErrorString();\n'
              f'loadFile("{TEST_MODELS}"); getErrorString();\n'
              'simulate(PyCtrlTests.TwoControllers, fileNamePrefix="TwoControllers",'
              ' simflags="-overrideFile=raise.txt"); getErrorString();\n'
              'simulate(PyCtrlTests.Rebuilt, fileNamePrefix="Rebuilt"); getErrorString();\n')
    out = _omc.run_script(omc, script, work, name="models.mos", env=dict(os.environ, OPENMODELICALIBRARY=str(no_msl)))
    records = _omc.simulate_records(out)
    assert len(records) == 2, out[-3000:]
    assert not _omc_errors(out), out[-3000:]
    assert "loaded package Modelica" not in out, "omc found an MSL anyway: the models did not run without it"
    return {"work": work, "two": records[0], "rebuilt": records[1]}


def test_exchange_error_reaches_simulate_messages(models):
    """A raising exchange stops the simulation; simulate()'s messages carry the Python traceback."""
    rec = models["two"]
    messages = rec["messages"]
    assert rec["resultFile"] == "", "the simulation should have failed"
    for text in ("PyCtrl.exchange:", "'pyctrl_fixtures.core:RaisesInExchange' at t=30 s", "Traceback",
                 "pyctrl_fixtures/core.py", "ValueError: controller failed on purpose at 30.0"):
        assert text in messages, f"{text!r} not in simulate()'s messages:\n{messages}"
    # Controller b was built as well: its destructor ran after the failure.
    lines = _lines(models["work"] / "lifecycle.log")
    assert [ln.split()[1:3] for ln in lines] == [["construct", "b"], ["close", "b"]], lines


ERROR_CASES = {
    "unknown setting": ("hysteresis", '{"nope": 1}',
                        ["PyCtrl.Controller:", "SettingsError", "unknown setting(s) 'nope'"]),
    "missing module": ("pyctrl_no_such_module:Thing", "{}",
                       ["PyCtrl.Controller:", "'pyctrl_no_such_module:Thing'", "pyctrl_no_such_module"]),
    "invalid JSON": ("hysteresis", '{"low": ',
                     ["PyCtrl.Controller:", "SettingsError", "not valid JSON"]),
    "raising exchange": ("pyctrl_fixtures.core:RaisesInExchange", '{"fail_at": 50}',
                         ["PyCtrl.exchange:", "at t=50 s", "ValueError: controller failed on purpose at 50.0"]),
}


@pytest.mark.parametrize("case", list(ERROR_CASES))
def test_python_error_stops_the_simulation(models, tmp_path, case):
    target, settings, expected = ERROR_CASES[case]
    overrides = tmp_path / "overrides.txt"
    overrides.write_text(f"targetA={target}\nsettingsA={settings}\n")
    p = _omc.run_executable(models["work"] / "TwoControllers", [f"-overrideFile={overrides}"], cwd=tmp_path)
    assert p.returncode != 0, f"{case}: the simulation did not stop:\n{p.stdout[-3000:]}"
    assert "The simulation finished successfully" not in p.stdout
    for text in expected:
        assert text in p.stdout, f"{case}: {text!r} not in the simulation's output:\n{p.stdout[-3000:]}"
    assert "(null)" not in p.stdout


def test_two_controllers_in_one_model(models, tmp_path):
    """Each controller has its own handle, state, period and start time, in one process."""
    p = _omc.run_executable(models["work"] / "TwoControllers", cwd=tmp_path)
    assert p.returncode == 0 and "The simulation finished successfully" in p.stdout, p.stdout[-3000:]
    r = _omc.read_result(tmp_path / "TwoControllers_res.mat", ["time", "a.y[1]", "b.y[1]"])
    ta = np.arange(0.0, 100.0 + 1e-9, 10.0)
    tb = np.arange(5.0, 100.0 + 1e-9, 25.0)
    # Lifecycle returns its call count; b starts counting from 1000.
    assert np.array_equal(r["a.y[1]"][_after_events(r["time"], ta)], np.arange(1, ta.size + 1))
    assert np.array_equal(r["b.y[1]"][_after_events(r["time"], tb)], 1000 + np.arange(1, tb.size + 1))
    lines = [ln.split() for ln in _lines(tmp_path / "lifecycle.log")]
    assert len({ln[0] for ln in lines}) == 1, "one process"
    assert sorted(ln[1:4] for ln in lines if ln[1] == "close") == [
        ["close", "a", f"calls={ta.size}"], ["close", "b", f"calls={1000 + tb.size}"]]
    assert sorted(ln[1:3] for ln in lines if ln[1] == "construct") == [["construct", "a"], ["construct", "b"]]


def test_construct_destroy_construct_in_one_process(models):
    """PyCtrlTests.Rebuilt: a controller built and freed at every sample, beside one kept for the run.

    The log shows, for one process id, construction and destruction
    alternating, and the construction count of the module growing: the same
    interpreter, with the module imported once, serves every construction.
    """
    rec = models["rebuilt"]
    assert "The simulation finished successfully" in rec["messages"], rec["messages"]
    r = _omc.read_result(Path(rec["resultFile"]), ["time", "y", "n", "kept.y[1]"])
    instants = np.arange(0.0, _stop_time(rec) + 1e-9, 10.0)
    at = _after_events(r["time"], instants)
    assert np.array_equal(r["y"][at], np.ones(instants.size)), "each rebuilt controller made its first call"
    assert np.array_equal(r["kept.y[1]"][at], np.arange(1, instants.size + 1)), "the kept one kept counting"
    lines = [ln.split() for ln in _lines(models["work"] / "rebuilt.log")]
    mine = [ln for ln in lines if ln[2] in ("local", "kept")]
    assert len({ln[0] for ln in mine}) == 1, f"more than one process: {mine}"
    local = [ln[1] for ln in mine if ln[2] == "local"]
    assert local == ["construct", "close"] * instants.size, local
    built = [int(ln[3].split("=")[1]) for ln in mine if ln[1] == "construct"]
    assert built == list(range(1, instants.size + 2)), built
    kept = [ln for ln in mine if ln[2] == "kept"]
    assert [ln[1] for ln in kept] == ["construct", "close"] and kept[1][3] == f"calls={instants.size}"


# ------------------------------------------------------------ the installed package, in place


def test_installed_package_simulates_in_place(omc, tmp_path):
    """The copy that pip installed, loaded by its own path as `pyctrl info` prints it."""
    from pyctrl import _paths

    try:
        installed = _paths.modelica_package()
    except FileNotFoundError as e:
        pytest.skip(str(e))
    if installed.parent.resolve() == SOURCE_PACKAGE.resolve():
        pytest.skip("pyctrl's Modelica package is the source tree's (PYCTRL_MODELICA_DIR): no installed copy to try")
    script = (f'loadFile("{installed}"); getErrorString();\n'
              'simulate(PyCtrl.Examples.HysteresisRoom, stopTime=86400); getErrorString();\n')
    out = _omc.run_script(omc, script, tmp_path, name="installed.mos")
    rec = _omc.simulate_records(out)[-1]
    assert rec["resultFile"] and "The simulation finished successfully" in rec["messages"], out[-3000:]
