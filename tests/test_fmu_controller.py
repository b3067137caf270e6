# SPDX-License-Identifier: BSD-3-Clause
"""Python controllers as FMUs (`pyctrl fmu export-controller`, issue 14).

Both FMI versions are validated by fmpy and simulated against answers known
without the FMU; the controller FMU steps the room plant FMU in one fmpy
master loop and reproduces pyctrl-sim with the same controller; a C host
(tests/c/fmi2_host.c and fmi3_host.c, no Python in them) loads the FMU, cycles it 10^4 times
and rolls it back; every fault fixture of the reliability suite goes
through the FMU in a child process; state get/set/serialise reproduces the
same outputs.
"""
import ctypes
import json
import os
import shutil
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np
import pytest

fmpy = pytest.importorskip("fmpy", reason="fmpy is needed to test FMUs (pip install fmpy)")
from fmpy import read_model_description  # noqa: E402
from fmpy.fmi1 import FMICallException  # noqa: E402
from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE  # noqa: E402
from fmpy.fmi3 import FMU3Slave  # noqa: E402
from fmpy.validation import validate_fmu  # noqa: E402

from pyctrl import _paths  # noqa: E402
from pyctrl.fmu import FMUExportError, export_controller, export_fmu  # noqa: E402
from pyctrl.fmu._build import fmi_include_dir  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
CC = os.environ.get("CC", "cc").split()[0]
PERIOD = 900.0
HYST = '{"low": 20.0, "high": 21.0}'

pytestmark = pytest.mark.skipif(shutil.which(CC) is None, reason="no C compiler ($CC or cc) to build FMUs with")

# A user's own controller module, not installed anywhere: the FMU must carry it.
USER_MODULE = textwrap.dedent('''
    import os
    import numpy as np

    class PidAndNumpy:
        """y = [pid of the process running Python, calls so far, u . w]."""

        def __init__(self, w=(1.0, 2.0)):
            self.w = np.asarray(w, dtype=float)
            self.calls = 0

        def exchange(self, t, u):
            self.calls += 1
            return [float(os.getpid()), float(self.calls), float(self.w @ u)]
''')


@pytest.fixture(scope="module")
def built(tmp_path_factory):
    """The FMUs the tests share (each export compiles two small C files)."""
    d = tmp_path_factory.mktemp("ctrl_fmus")
    user = d / "user"
    user.mkdir()
    (user / "pyctrl_fmu_user_ctrl.py").write_text(USER_MODULE)
    sys.path.insert(0, str(user))
    try:
        out = {
            "hyst2": export_controller("hysteresis", d / "hyst2.fmu", nu=1, ny=1, settings=HYST, inputs="T_a",
                                       outputs="y"),
            "hyst3": export_controller("hysteresis", d / "hyst3.fmu", nu=1, ny=1, settings=HYST, inputs="T_a",
                                       outputs="y", fmi_version=3),
            "counter2": export_controller("pyctrl_fixtures.core:Counter", d / "counter2.fmu", nu=1, ny=3,
                                          outputs="n,t,sum", sample_period=10.0),
            "counter3": export_controller("pyctrl_fixtures.core:Counter", d / "counter3.fmu", nu=1, ny=3,
                                          outputs="n,t,sum", sample_period=10.0, fmi_version=3),
            "echo": export_controller("pyctrl_fixtures.core:echo", d / "echo.fmu", nu=1, ny=1),
            "user": export_controller("pyctrl_fmu_user_ctrl:PidAndNumpy", d / "user.fmu", nu=2, ny=3),
            "faulty": export_controller("pyctrl_fixtures.faulty:KeyboardInterrupts", d / "faulty.fmu", nu=1,
                                        ny=1, settings='{"fail_at": 1e9}'),
        }
    finally:
        sys.path.remove(str(user))
    return out


class Log:
    """FMI 2 callbacks whose logger keeps every message."""

    def __init__(self):
        self.messages = []
        self._logger = fmi2CallbackLoggerTYPE(self._log)
        self.callbacks = fmi2CallbackFunctions()
        self.callbacks.logger = self._logger

    def _log(self, env, instance, status, category, message):
        self.messages.append((status, category.decode(), message.decode()))

    def text(self):
        return "\n".join(m for _, _, m in self.messages)


def _token(md):
    """An FMI 3 instantiationToken: fmpy 0.3.21 (the last release for Python 3.9) keeps it in md.guid."""
    return getattr(md, "instantiationToken", None) or md.guid


def _slave(made, tmp_path, name="c1"):
    md = read_model_description(str(made.path))
    unzipped = fmpy.extract(str(made.path), unzipdir=str(tmp_path / f"unzip-{name}"))
    cls = FMU3Slave if md.fmiVersion.startswith("3") else FMU2Slave
    token = md.guid if cls is FMU2Slave else _token(md)
    fmu = cls(guid=token, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
              instanceName=name)
    return md, fmu, {v.name: v.valueReference for v in md.modelVariables}


def _start(fmu, log=None, strings=None):
    if isinstance(fmu, FMU3Slave):
        logs = [] if log is None else log
        fmu.instantiate(logMessage=lambda env, status, cat, msg: logs.append((status, cat, msg.decode())))
        for vr, text in (strings or {}).items():
            fmu.setString([vr], [text])
        fmu.enterInitializationMode(startTime=0.0)
    else:
        fmu.instantiate(callbacks=log.callbacks if log else None)
        for vr, text in (strings or {}).items():
            fmu.setString([vr], [text])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
    fmu.exitInitializationMode()


def _get(fmu, vrs):
    return list(fmu.getFloat64(vrs) if isinstance(fmu, FMU3Slave) else fmu.getReal(vrs))


def _set(fmu, vrs, values):
    (fmu.setFloat64 if isinstance(fmu, FMU3Slave) else fmu.setReal)(vrs, values)


def _step(fmu, t, h):
    fmu.doStep(t, h)


# ------------------------------------------------------------------ the FMUs

@pytest.mark.parametrize("name", ["hyst2", "hyst3", "counter2", "counter3", "echo", "user", "faulty"])
def test_fmpy_validates(built, name):
    assert validate_fmu(str(built[name].path)) == []


def test_model_description(built):
    md = read_model_description(str(built["hyst2"].path), validate=True)
    assert md.fmiVersion == "2.0" and md.coSimulation is not None
    assert md.coSimulation.canGetAndSetFMUstate and md.coSimulation.canSerializeFMUstate
    v = {x.name: x for x in md.modelVariables}
    assert (v["T_a"].causality, v["T_a"].type, v["y"].causality, v["y"].type) == ("input", "Real", "output", "Real")
    assert v["pyctrl_target"].type == "String" and v["pyctrl_target"].start == "hysteresis"
    assert v["pyctrl_settings"].variability == "fixed" and json.loads(v["pyctrl_settings"].start)["high"] == 21.0
    md3 = read_model_description(str(built["hyst3"].path), validate=True)
    assert md3.fmiVersion == "3.0" and md3.coSimulation.canGetAndSetFMUstate
    v3 = {x.name: x for x in md3.modelVariables}
    assert v3["T_a"].type == "Float64" and v3["pyctrl_target"].type == "String"
    # A function target has no state pyctrl can save: the FMU says so.
    assert not read_model_description(str(built["echo"].path)).coSimulation.canGetAndSetFMUstate
    assert "function" in built["echo"].state_reason
    # The user's module travels with the FMU, installed packages do not.
    assert built["user"].carried == ["python/pyctrl_fmu_user_ctrl.py"]
    assert built["hyst2"].carried == []
    assert "python/pyctrl_fixtures/core.py" in built["counter2"].carried


@pytest.mark.parametrize("name", ["counter2", "counter3"])
def test_simulate_fmu_samples_inside_each_step(built, name):
    """Period 10 s inside 30 s steps: exchange at 0, 10, 20 | 30, 40, 50 | ...; outputs held between."""
    signal = np.array([(0.0, 2.5), (90.0, 2.5)], dtype=[("time", float), ("u1", float)])
    r = fmpy.simulate_fmu(str(built[name].path), stop_time=90.0, output_interval=30.0, input=signal)
    assert list(r["time"]) == [0.0, 30.0, 60.0, 90.0]
    assert list(r["n"]) == [0.0, 3.0, 6.0, 9.0]          # calls so far
    assert list(r["t"]) == [0.0, 20.0, 50.0, 80.0]        # time of the last sample inside the step
    assert list(r["sum"]) == [0.0, 2.5, 2.5, 2.5]


def test_short_steps_hold_the_outputs(built, tmp_path):
    md, fmu, vr = _slave(built["counter2"], tmp_path)
    _start(fmu)
    seen = []
    for k in range(6):  # 4 s steps, samples every 10 s: at 0 (step 0), 10 (step 2), 20 (step 5)
        _step(fmu, 4.0 * k, 4.0)
        seen.append(tuple(_get(fmu, [vr["n"], vr["t"]])))
    assert seen == [(1, 0), (1, 0), (2, 10), (2, 10), (2, 10), (3, 20)]
    fmu.terminate()
    fmu.freeInstance()


@pytest.mark.parametrize("version", [2, 3])
def test_with_the_room_plant_fmu_equals_pyctrl_sim(built, version, tmp_path_factory):
    """Room plant FMU and controller FMU in one fmpy master loop = pyctrl-sim with the Python Hysteresis."""
    import pyctrl
    try:
        _paths.libpyctrl_sim_path()
    except FileNotFoundError as e:
        pytest.skip(f"libpyctrl_sim not built: {e}")
    tmp = tmp_path_factory.mktemp(f"loop{version}")
    room = export_fmu("room", tmp / "room.fmu")
    rmd = read_model_description(str(room))
    plant = FMU2Slave(guid=rmd.guid, unzipDirectory=fmpy.extract(str(room), unzipdir=str(tmp / "room")),
                      modelIdentifier=rmd.coSimulation.modelIdentifier, instanceName="room")
    pv = {v.name: v.valueReference for v in rmd.modelVariables}
    plant.instantiate()
    plant.setupExperiment(tolerance=1e-6, startTime=0.0)
    plant.enterInitializationMode()
    plant.exitInitializationMode()
    _, ctrl, cv = _slave(built[f"hyst{version}"], tmp)
    _start(ctrl)
    stop = 2 * 86400.0
    n = int(stop / PERIOD)
    rows = []
    for k in range(n + 1):
        t = k * PERIOD
        t_a = plant.getReal([pv["T_a"]])[0]
        _set(ctrl, [cv["T_a"]], [t_a])
        _step(ctrl, t, PERIOD)  # exchange(t, T_a(t)); y held over [t, t + PERIOD)
        y = _get(ctrl, [cv["y"]])[0]
        plant.setReal([pv["y"]], [y])
        rows.append((t, t_a, y))
        if k < n:
            plant.doStep(t, PERIOD)
    for f in (plant, ctrl):
        f.terminate()
        f.freeInstance()
    rows = np.array(rows)
    ref = pyctrl.simulate("room", "hysteresis", HYST, period=PERIOD, stop_time=stop)
    assert np.array_equal(rows[:, 0], ref.time)
    assert len(np.flatnonzero(np.diff(ref["y"]))) > 5  # the controller really switches
    assert np.array_equal(rows[:, 2], ref["y"])
    np.testing.assert_allclose(rows[:, 1], ref["T_a"], rtol=0, atol=1e-6)


def test_python_host_runs_the_controller_in_its_own_interpreter(built):
    signal = np.array([(0.0, 1.0, 3.0), (3.0, 1.0, 3.0)], dtype=[("time", float), ("u1", float), ("u2", float)])
    r = fmpy.simulate_fmu(str(built["user"].path), stop_time=3.0, output_interval=1.0, input=signal)
    assert list(r["y1"][1:]) == [float(os.getpid())] * 3  # this process's Python, not a second one
    assert list(r["y2"]) == [0.0, 1.0, 2.0, 3.0] and list(r["y3"][1:]) == [7.0] * 3  # numpy: 1*1 + 2*3
    lib = ctypes.CDLL(str(_paths.libpyctrl_path()))
    assert lib.pyctrl_debug_interpreter_starts() == 0


def test_two_fmus_and_two_loads_in_one_process(built, tmp_path):
    """PythonFMU #228: a second load of the same FMU in one process.  Here: the same FMU unzipped and
    loaded twice, two instances of each, another FMU beside them, all interleaved, freed, loaded again."""
    for round_ in range(2):
        slaves = []
        for i in range(2):
            md, fmu, vr = _slave(built["counter2"], tmp_path, name=f"r{round_}copy{i}")
            slaves.append((fmu, vr))
        _, other, ov = _slave(built["hyst2"], tmp_path, name=f"r{round_}hyst")
        _start(other)
        for fmu, vr in slaves:
            _start(fmu)
        for k in range(3):
            for i, (fmu, vr) in enumerate(slaves):
                _set(fmu, [vr["u1"]], [float(i)])
                _step(fmu, 10.0 * k, 10.0)
            _set(other, [ov["T_a"]], [19.0])
            _step(other, 10.0 * k, 10.0)
        for i, (fmu, vr) in enumerate(slaves):
            assert _get(fmu, [vr["n"], vr["sum"]]) == [3.0, float(i)]
        assert _get(other, [ov["y"]]) == [1.0]
        for fmu, _ in slaves + [(other, None)]:
            fmu.terminate()
            fmu.freeInstance()
            fmu.freeLibrary()


# ------------------------------------------------------------------ a C host

@pytest.fixture(scope="module")
def c_host(tmp_path_factory):
    """The C hosts (tests/c/fmi2_host.c, fmi3_host.c), compiled here with the project's warnings."""
    d = tmp_path_factory.mktemp("host")
    for v in (2, 3):
        subprocess.run([CC, "-std=c99", "-O2", "-Wall", "-Wextra", "-Wpedantic", "-Werror", f"-I{fmi_include_dir()}",
                        str(REPO / "tests" / "c" / f"fmi{v}_host.c"), "-o", str(d / f"fmi{v}_host"), "-ldl"],
                       check=True, capture_output=True, timeout=120)
    return d


def _host(c_host, made, tmp_path, mode, n, h, u=19.0, env=None):
    md = read_model_description(str(made.path))
    d = tmp_path / f"host-{made.path.stem}"
    if not d.exists():
        fmpy.extract(str(made.path), unzipdir=str(d))
    three = md.fmiVersion.startswith("3")
    ins = ",".join(str(x.valueReference) for x in md.modelVariables if x.causality == "input") or "-"
    outs = ",".join(str(x.valueReference) for x in md.modelVariables if x.causality == "output") or "-"
    exe = c_host / ("fmi3_host" if three else "fmi2_host")
    token = _token(md) if three else md.guid
    return subprocess.run([str(exe), str(d), md.coSimulation.modelIdentifier, token, ins, outs, mode, str(n),
                           str(h), str(u)], capture_output=True, text=True, timeout=300, env=env, cwd=tmp_path)


@pytest.mark.parametrize("name", ["hyst2", "hyst3"])
def test_c_host_steps_the_controller(c_host, built, tmp_path, name):
    p = _host(c_host, built[name], tmp_path, "run", 3, 60.0, u=19.0)
    assert p.returncode == 0, p.stdout + p.stderr
    assert [ln.split() for ln in p.stdout.splitlines() if ln.startswith("y ")] == \
        [["y", "60", "1"], ["y", "120", "1"], ["y", "180", "1"]]


def test_c_host_with_only_pyctrl_on_the_path_finds_the_carried_module(c_host, built, tmp_path):
    """No tests/fixtures, no user folder on the path, another working folder: the module comes from the FMU."""
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    installed = _paths.PACKAGE_DIR.parent
    if (installed / "pyctrl").resolve() == _paths.PACKAGE_DIR and (installed / "pyctrl" / "__init__.py").is_file() \
            and "site-packages" not in str(installed):
        env["PYTHONPATH"] = str(installed)  # the source tree's python/, as tools/devenv.sh has it
    for made, n_out_expect in ((built["user"], ["2", "7"]), (built["counter2"], None)):
        p = _host(c_host, made, tmp_path, "run", 2, 10.0, u=1.0 if made is built["user"] else 19.0, env=env)
        assert p.returncode == 0, p.stdout + p.stderr
        last = [ln.split() for ln in p.stdout.splitlines() if ln.startswith("y ")][-1]
        if n_out_expect:
            assert last[3:] == ["2", "3"], last  # calls, w . u = 1 + 2
            assert last[2] != str(os.getpid())  # the host's own interpreter, started by libpyctrl
        else:
            assert last[2:] == ["2", "10", "19"]


@pytest.mark.parametrize("name", ["hyst2", "hyst3"])
def test_c_host_10000_instantiate_free_cycles(c_host, built, tmp_path, name):
    p = _host(c_host, built[name], tmp_path, "cycles", 10000, 60.0)
    assert p.returncode == 0 and "cycles 10000" in p.stdout, p.stdout[-2000:] + p.stderr[-2000:]


@pytest.mark.parametrize("name", ["hyst2", "counter2", "user", "hyst3", "counter3"])
def test_c_host_rollback_and_serialised_state_reproduce_the_outputs(c_host, built, tmp_path, name):
    p = _host(c_host, built[name], tmp_path, "state", 7, 10.0, u=19.5)
    assert p.returncode == 0, p.stdout + p.stderr
    assert "state same" in p.stdout, p.stdout


# ------------------------------------------------------------------ state through fmpy

@pytest.mark.parametrize("name", ["counter2", "counter3"])
def test_state_get_set_serialise_round_trip(built, tmp_path, name):
    md, fmu, vr = _slave(built[name], tmp_path)
    three = isinstance(fmu, FMU3Slave)
    get_state = fmu.getFMUState if three else fmu.getFMUstate
    set_state = fmu.setFMUState if three else fmu.setFMUstate
    serialize = fmu.serializeFMUState if three else fmu.serializeFMUstate
    deserialize = fmu.deserializeFMUState if three else fmu.deSerializeFMUstate
    out = [vr["n"], vr["t"], vr["sum"]]
    _start(fmu)

    def run(f, k0, n):
        rows = []
        for k in range(k0, k0 + n):
            _set(f, [vr["u1"]], [float(k)])
            _step(f, 15.0 * k, 15.0)
            rows.append(_get(f, out))
        return rows

    run(fmu, 0, 4)
    saved = get_state()
    first = run(fmu, 4, 4)
    assert first[-1][0] == 12.0  # samples at 0, 10, ..., 110: the counter moved on
    set_state(saved)
    again = run(fmu, 4, 4)
    assert again == first, "rolled back to the saved state, the same inputs give the same outputs"
    blob = serialize(saved)
    assert isinstance(blob, (bytes, bytearray)) and len(blob) > 8
    fmu.terminate()
    fmu.freeInstance()

    _, fresh, _ = _slave(built[name], tmp_path, name="fresh")
    log = [] if three else Log()
    _start(fresh, log)
    deserialize = fresh.deserializeFMUState if three else fresh.deSerializeFMUstate
    state = deserialize(blob)
    (fresh.setFMUState if three else fresh.setFMUstate)(state)
    assert run(fresh, 4, 4) == first, "a serialised state restored into a new instance"
    fresh.terminate()
    fresh.freeInstance()

    # FMI lets a state be set right after instantiation, with no initialisation (fmusim's
    # --initial-fmu-state-file does so): the controller is made then, from this instance's strings.
    _, bare, _ = _slave(built[name], tmp_path, name="bare")
    bare.instantiate()
    state = (bare.deserializeFMUState if three else bare.deSerializeFMUstate)(blob)
    (bare.setFMUState if three else bare.setFMUstate)(state)
    assert run(bare, 4, 4) == first, "a serialised state restored into an instance never initialised"
    bare.terminate()
    bare.freeInstance()


def test_a_function_target_says_it_cannot_save_state(built, tmp_path):
    log = Log()
    md, fmu, vr = _slave(built["echo"], tmp_path)
    _start(fmu, log)
    with pytest.raises(FMICallException):
        fmu.getFMUstate()
    assert "cannot save its state" in log.text() and "canGetAndSetFMUstate is false" in log.text()
    _set(fmu, [vr["u1"]], [4.0])
    _step(fmu, 0.0, 1.0)
    assert _get(fmu, [vr["y1"]]) == [8.0]  # and it still works
    fmu.freeInstance()


# ------------------------------------------------------------------ the protocol at the C ABI

PROTOCOL_MODULE = textwrap.dedent('''
    import numpy as np

    class Custom:
        """Saves only x; __setstate__ counts its calls."""

        def __init__(self):
            self.x = 0.0
            self.cache = lambda: None  # cannot be pickled, left out by __getstate__
            self.restored = 0

        def __getstate__(self):
            return {"x": self.x}

        def __setstate__(self, state):
            self.x = state["x"]
            self.restored += 1

        def exchange(self, t, u):
            self.x += u[0]
            return [self.x, float(self.restored)]

    class Refuses:
        pyctrl_checkpoint = False

        def exchange(self, t, u):
            return [0.0, 0.0]

    class Unpicklable:
        def __init__(self):
            self.f = lambda: None

        def exchange(self, t, u):
            return [0.0, 0.0]

    class Plain:
        """No protocol methods: __dict__ is saved and refilled in place."""

        def __init__(self):
            self.hist = np.zeros(3)

        def exchange(self, t, u):
            self.hist = np.roll(self.hist, 1)
            self.hist[0] = u[0]
            return [float(self.hist.sum()), float(self.hist[2])]
''')


def test_state_protocol_at_the_c_abi(tmp_path, monkeypatch):
    from pyctrl_fixtures.abi import load_libpyctrl

    (tmp_path / "pyctrl_fmu_protocol.py").write_text(PROTOCOL_MODULE)
    monkeypatch.syspath_prepend(str(tmp_path))
    lib = load_libpyctrl(_paths.libpyctrl_path())
    lib.pyctrl_get_state.argtypes = [ctypes.c_void_p, ctypes.POINTER(ctypes.c_void_p), ctypes.POINTER(ctypes.c_size_t)]
    lib.pyctrl_set_state.argtypes = [ctypes.c_void_p, ctypes.c_void_p, ctypes.c_size_t]
    lib.pyctrl_state_free.argtypes = [ctypes.c_void_p]
    err = lambda: lib.pyctrl_last_error().decode()  # noqa: E731
    u, y = (ctypes.c_double * 1)(), (ctypes.c_double * 2)()

    def new(name):
        h = lib.pyctrl_new(f"pyctrl_fmu_protocol:{name}".encode(), b"", 1, 2)
        assert h, err()
        return h

    def ex(h, value):
        u[0] = value
        assert lib.pyctrl_exchange(h, 0.0, u, 1, y, 2) == 0, err()
        return list(y)

    def save(h):
        data, size = ctypes.c_void_p(), ctypes.c_size_t()
        rc = lib.pyctrl_get_state(h, ctypes.byref(data), ctypes.byref(size))
        return rc, data, size

    for name in ("Custom", "Plain"):
        h, other = new(name), new(name)
        ex(h, 1.0)
        ex(h, 2.0)
        rc, data, size = save(h)
        assert rc == 0 and size.value > 0, err()
        after = [ex(h, 5.0), ex(h, 7.0)]
        assert lib.pyctrl_set_state(h, data, size) == 0, err()
        again = [ex(h, 5.0), ex(h, 7.0)]
        assert lib.pyctrl_set_state(other, data, size) == 0, err()  # another handle, same target
        there = [ex(other, 5.0), ex(other, 7.0)]
        if name == "Custom":  # __setstate__ was called (y[1] counts it), the values are the same
            assert [a[0] for a in after] == [a[0] for a in again] == [a[0] for a in there] == [8.0, 15.0]
            assert again[0][1] == 1.0 and there[0][1] == 1.0
        else:
            assert after == again == there
        assert lib.pyctrl_set_state(h, data, 3) != 0 and "not one pyctrl wrote" in err()
        lib.pyctrl_state_free(data)
        lib.pyctrl_free(h)
        lib.pyctrl_free(other)

    # A state of one class is refused by another, with both names.
    a, b = new("Custom"), new("Plain")
    rc, data, size = save(a)
    assert lib.pyctrl_set_state(b, data, size) != 0
    assert "of a pyctrl_fmu_protocol.Custom, not of this pyctrl_fmu_protocol.Plain" in err()
    lib.pyctrl_state_free(data)
    for name, text in (("Refuses", "sets pyctrl_checkpoint = False"), ("Unpicklable", "cannot be pickled")):
        h = new(name)
        rc, data, size = save(h)
        assert rc != 0 and not data.value and text in err(), err()
        assert f"controller 'pyctrl_fmu_protocol:{name}': cannot save its state" in err()
        assert "Traceback" not in err()  # the protocol's own errors are one line
        lib.pyctrl_free(h)
    lib.pyctrl_free(a)
    lib.pyctrl_free(b)
    rc, data, size = save(None)
    assert rc != 0 and "not a live controller" in err()


# ------------------------------------------------------------------ errors

def test_an_exception_is_logged_with_target_time_and_traceback(built, tmp_path):
    log = Log()
    md, fmu, vr = _slave(built["faulty"], tmp_path)
    _start(fmu, log, strings={vr["pyctrl_target"]: "pyctrl_fixtures.core:RaisesInExchange",
                              vr["pyctrl_settings"]: '{"fail_at": 20.0}'})
    _step(fmu, 0.0, 10.0)
    _step(fmu, 10.0, 10.0)
    assert _get(fmu, [vr["y1"]]) == [1.0]
    with pytest.raises(FMICallException):
        _step(fmu, 20.0, 10.0)
    status, category, text = log.messages[-1]
    assert status == 3 and category == "logStatusError"  # fmi2Error
    assert "controller 'pyctrl_fixtures.core:RaisesInExchange' at t=20 s" in text
    assert "Traceback" in text and "core.py" in text and "in _deep" in text
    assert "ValueError: controller failed on purpose at 20.0" in text
    assert _get(fmu, [vr["y1"]]) == [1.0]  # outputs untouched
    fmu.freeInstance()


def test_bad_calls_and_settings_are_errors_with_a_message(built, tmp_path):
    log = Log()
    md, fmu, vr = _slave(built["faulty"], tmp_path)
    fmu.instantiate(callbacks=log.callbacks)
    with pytest.raises(FMICallException):
        fmu.getReal([999])
    assert "value reference 999 is not a Real variable" in log.text()
    with pytest.raises(FMICallException):
        fmu.setReal([vr["y1"]], [1.0])
    assert "is not a Real input variable" in log.text()
    with pytest.raises(FMICallException):
        fmu.doStep(0.0, 1.0)
    assert "fmi2DoStep: only allowed after initialisation" in log.text()
    fmu.setString([vr["pyctrl_settings"]], ['{"fail_at": '])
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    with pytest.raises(FMICallException):
        fmu.exitInitializationMode()
    assert "cannot create controller 'pyctrl_fixtures.faulty:KeyboardInterrupts'" in log.text()
    assert "settings are not valid JSON" in log.text()
    fmu.reset()  # and the instance can be set up again
    fmu.setupExperiment(startTime=0.0)
    fmu.enterInitializationMode()
    fmu.exitInitializationMode()
    with pytest.raises(FMICallException):
        fmu.setString([vr["pyctrl_target"]], ["hysteresis"])
    assert "only be set before the end of initialisation" in log.text()
    fmu.freeInstance()
    md2 = read_model_description(str(built["hyst2"].path))
    other = FMU2Slave(guid="{not-this-one}", unzipDirectory=fmpy.extract(str(built["hyst2"].path)),
                      modelIdentifier=md2.coSimulation.modelIdentifier, instanceName="wrong")
    log2 = Log()
    with pytest.raises(Exception):
        other.instantiate(callbacks=log2.callbacks)
    assert "the GUID differs" in log2.text()


FAULT_HOST = textwrap.dedent(r'''
    import json, sys
    import fmpy
    from fmpy import read_model_description
    from fmpy.fmi2 import FMU2Slave, fmi2CallbackFunctions, fmi2CallbackLoggerTYPE
    path, cases = sys.argv[1], json.loads(sys.argv[2])
    md = read_model_description(path)
    vr = {v.name: v.valueReference for v in md.modelVariables}
    unzipped = fmpy.extract(path)
    out = {}
    for name, settings in cases:
        msgs = []
        cb = fmi2CallbackFunctions()
        cb.logger = fmi2CallbackLoggerTYPE(lambda env, inst, status, cat, msg: msgs.append(msg.decode()))
        fmu = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                        instanceName=name)
        fmu.instantiate(callbacks=cb)
        fmu.setString([vr["pyctrl_target"], vr["pyctrl_settings"]],
                      ["pyctrl_fixtures.faulty:" + name, settings])
        fmu.setupExperiment(startTime=0.0)
        fmu.enterInitializationMode()
        steps = []
        try:
            fmu.exitInitializationMode()
            init = "ok"
        except Exception:
            init = "error"
        for k in range(3 if init == "ok" else 0):
            fmu.setReal([vr["u1"]], [19.0])
            try:
                fmu.doStep(60.0 * k, 60.0)
                steps.append(["ok", fmu.getReal([vr["y1"]])[0]])
            except Exception:
                steps.append(["error", None])
        fmu.freeInstance()
        out[name] = {"init": init, "steps": steps, "log": "\n".join(m[:4000] for m in msgs),
                     "longest": max([len(m) for m in msgs] or [0])}
    # The process is alive and a good controller still runs after all of it.
    good = FMU2Slave(guid=md.guid, unzipDirectory=unzipped, modelIdentifier=md.coSimulation.modelIdentifier,
                     instanceName="good")
    good.instantiate()
    good.setString([vr["pyctrl_settings"]], ['{"fail_at": 1e9}'])
    good.setupExperiment(startTime=0.0)
    good.enterInitializationMode()
    good.exitInitializationMode()
    good.setReal([vr["u1"]], [19.0])
    good.doStep(0.0, 60.0)
    out["good"] = good.getReal([vr["y1"]])[0]
    good.freeInstance()
    # A controller may have left a line unfinished on stdout: start a new one.
    print("\nRESULT " + json.dumps(out), flush=True)
''')

FAULTS = [  # (fixture, settings, what every failing step's message holds; None: the steps work)
    ("KeyboardInterrupts", "", "KeyboardInterrupt: faulty: KeyboardInterrupt at t="),
    ("SystemExits", "", "SystemExit: 7"),
    ("CallsSysExit", "", "SystemExit: faulty: sys.exit called at t="),
    ("Recurses", "", "RecursionError: maximum recursion depth exceeded"),
    ("RaisesUnprintable", "", "_Unprintable"),
    ("RaisesHugeMessage", "", "ValueError: faulty: huge xxxx"),
    ("Prints", "", None),
    ("HoldsGIL", '{"seconds": 0.05}', None),
    ("Slow", '{"seconds": 0.001}', None),
    ("CloseRaises", '{"kind": "SystemExit"}', None),
    ("InitRaises", '{"kind": "KeyboardInterrupt"}', "cannot create controller 'pyctrl_fixtures.faulty:InitRaises'"),
]


def test_every_fault_fixture_through_the_fmu(built):
    """In a child Python (an FMU that ended its host would show as a bad exit status, not a dead pytest)."""
    cases = [[name, settings] for name, settings, _ in FAULTS]
    p = subprocess.run([sys.executable, "-c", FAULT_HOST, str(built["faulty"].path), json.dumps(cases)],
                       capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr[-3000:]
    res = json.loads([ln for ln in p.stdout.splitlines() if ln.startswith("RESULT ")][-1][len("RESULT "):])
    assert res["good"] == 1.0
    for name, _, text in FAULTS:
        r = res[name]
        if name == "InitRaises":
            assert r["init"] == "error" and text in r["log"] and "KeyboardInterrupt" in r["log"], r
        elif text is None:
            assert r["init"] == "ok" and [s[0] for s in r["steps"]] == ["ok"] * 3, r
            assert all(s[1] == 1.0 for s in r["steps"]), r  # 19 degC < 20: heating
        else:
            assert r["init"] == "ok" and [s[0] for s in r["steps"]] == ["error"] * 3, r
            assert text in r["log"] and f"controller 'pyctrl_fixtures.faulty:{name}' at t=120 s" in r["log"], r
            assert r["longest"] < 20000  # a 1 MB message is cut, not passed on whole
    # pyctrl_free cannot fail, so libpyctrl says it on stderr; the host lives on.
    assert "CloseRaises': close() raised" in p.stderr and "SystemExit: faulty: sys.exit in close" in p.stderr


# ------------------------------------------------------------------ the command

def test_cli_export_controller_and_its_errors(tmp_path):
    env = dict(os.environ)
    cmd = [sys.executable, "-m", "pyctrl.cli", "fmu", "export-controller"]
    ok = subprocess.run(cmd + ["hysteresis", "--nu", "1", "--ny", "1", "--fmi", "3", "-o", str(tmp_path / "h.fmu")],
                        capture_output=True, text=True, timeout=300, env=env)
    assert ok.returncode == 0, ok.stderr
    assert ok.stdout.strip() == str(tmp_path / "h.fmu") and validate_fmu(str(tmp_path / "h.fmu")) == []
    # A controller that cannot be made is 1 (as in pyctrl-sim); bad input, settings included, is 2.
    for args, text, status in (
            (["nosuch.module:X", "--nu", "1", "--ny", "1"], "cannot create controller 'nosuch.module:X'", 1),
            (["hysteresis", "--nu", "1", "--ny", "1", "--settings", "[1]"], "settings must be a JSON object", 2),
            (["hysteresis", "--nu", "1", "--ny", "1", "--settings", '{"lo": 1}'], "unknown setting(s) 'lo'", 2),
            (["hysteresis", "--nu", "1", "--ny", "1", "--inputs", "a,b"], "--inputs names 2 variables", 2),
            (["hysteresis", "--nu", "1", "--ny", "1", "--outputs", "time"], "'time' is used twice", 2),
            (["hysteresis", "--nu", "-1", "--ny", "1"], "--nu must be a whole number", 2),
            (["hysteresis", "--nu", "1", "--ny", "1", "--sample-period", "0"], "--sample-period must be", 2),
    ):
        p = subprocess.run(cmd + args + ["-o", str(tmp_path / "bad.fmu")], capture_output=True, text=True,
                           timeout=300, env=env)
        assert p.returncode == status and text in p.stderr, (args, p.stderr)
        assert "Traceback" not in p.stderr and len(p.stderr.strip().splitlines()) == 1, p.stderr
        assert not (tmp_path / "bad.fmu").exists()
    with pytest.raises(FMUExportError, match="must end in .fmu"):
        export_controller("hysteresis", tmp_path / "x.zip", nu=1, ny=1)


@pytest.mark.parametrize("kind", ["KeyboardInterrupt", "SystemExit"])
def test_a_constructor_raising_an_exit_or_interrupt_is_an_export_error(tmp_path, kind):
    """Found running the export by hand: these two escaped as a traceback and exit status 130."""
    from pyctrl.fmu import FMUExportError, export_controller

    with pytest.raises(FMUExportError, match=f"cannot create controller 'pyctrl_fixtures.faulty:InitRaises'.*{kind}"):
        export_controller("pyctrl_fixtures.faulty:InitRaises", tmp_path / "x.fmu", nu=1, ny=1,
                          settings=f'{{"kind": "{kind}"}}')
    assert not (tmp_path / "x.fmu").exists()


def test_a_controller_holding_the_gil_through_the_fmu_reports_its_hold(tmp_path):
    """The one fault fixture with two outputs (HoldsGILReport): the steps go on, y2 says how long the hold was."""
    made = export_controller("pyctrl_fixtures.faulty:HoldsGILReport", tmp_path / "gil.fmu", nu=1, ny=2,
                             settings='{"seconds": 0.05, "fail_at": 120}', inputs="T", outputs="on,held")
    assert validate_fmu(str(made.path)) == []
    md, fmu, vr = _slave(made, tmp_path, name="gil")
    _start(fmu)
    rows = []
    for k in range(4):
        _set(fmu, [vr["T"]], [19.0])
        _step(fmu, 60.0 * k, 60.0)
        rows.append(_get(fmu, [vr["on"], vr["held"]]))
    fmu.terminate()
    fmu.freeInstance()
    assert [r[0] for r in rows] == [1.0] * 4  # 19 degC < 20: heating at every step
    assert rows[0][1] == rows[1][1] == 0.0  # before fail_at
    # Held once, at t = 120 s. The fixture spins for a count calibrated to 0.05 s when it is made, so
    # on a busy machine the hold can come out shorter (0.041 s in one CI run): only its report is tested.
    assert rows[2][1] > 0.0 and rows[3][1] == rows[2][1]
