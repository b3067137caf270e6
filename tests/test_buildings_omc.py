# SPDX-License-Identifier: BSD-3-Clause
"""The Buildings drop-in in OpenModelica: Buildings' own models, unchanged, through pyctrl.

With omc, the Modelica Buildings library 14.0.0 and `pyctrl buildings install`
into a temporary HOME (omc links and runs a model with
~/.openmodelica/binaries/Buildings before Buildings' own folders), these tests

- simulate the four examples of Buildings.Utilities.IO.Python_3_12 and compare
  every variable of Buildings' reference results with the drop-in's;
- simulate them again with Buildings' own library, compiled from its
  Resources/src for a Python 3.12 built with --enable-shared (the pyenv one,
  or $PYCTRL_BUILDINGS_PYTHON) and put in another temporary HOME, and check
  that the two result files are bit-identical (skipped, saying why, where no
  such Python exists);
- stop a simulation whose Python function raises, with its traceback;
- run a model with a Buildings Python block and a PyCtrl block side by side;
- run an executable linked against libpython3.12 with the drop-in found first: it stops with a message;
- call a Buildings block 10^5 times and check that memory and sys.path stay flat.

Buildings is found through $PYCTRL_BUILDINGS_DIR (the folder that holds
Buildings/package.mo), else unpacked by ../shared/tools/buildings/install.sh
beside the clone.  Without omc or Buildings the tests skip, saying so;
PYCTRL_REQUIRE_OPENMODELICA=1 turns that into a failure.
"""
import glob
import os
import re
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from pyctrl import _omc

from conftest import pyctrl_child_env

pytestmark = pytest.mark.openmodelica

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = ROOT / "tests" / "fixtures"
BUILDINGS_DIR_ENV = "PYCTRL_BUILDINGS_DIR"
PYTHON312_ENV = "PYCTRL_BUILDINGS_PYTHON"
INSTALLER = ROOT.parent / "shared" / "tools" / "buildings" / "install.sh"
P = "Buildings.Utilities.IO.Python_3_12"
EXAMPLES = [f"{P}.Examples.SimpleRoom", f"{P}.Examples.KalmanFilter", f"{P}.Functions.Examples.Exchange",
            f"{P}.Functions.Examples.ExchangeWithPassPythonObject"]


def _unavailable(message):
    if _omc.required():
        pytest.fail(f"{message}; {_omc.REQUIRE_ENV}=1 demands OpenModelica and its test libraries")
    pytest.skip(message)


@pytest.fixture(scope="module")
def omc():
    found = _omc.find_omc()
    if found is None:
        _unavailable(_omc.not_found_message())
    return found


@pytest.fixture(scope="module")
def buildings(omc):
    """The folder that holds Buildings/package.mo."""
    given = os.environ.get(BUILDINGS_DIR_ENV, "").strip()
    if given:
        lib = Path(given).expanduser().resolve()
        if not (lib / "Buildings" / "package.mo").is_file():
            pytest.fail(f"${BUILDINGS_DIR_ENV}={given} holds no Buildings/package.mo")
        return lib
    if not INSTALLER.is_file():
        _unavailable(f"no Buildings library: set ${BUILDINGS_DIR_ENV}, or provide {INSTALLER}")
    p = subprocess.run(["bash", str(INSTALLER)], capture_output=True, text=True, timeout=600)
    if p.returncode != 0:
        pytest.fail(f"{INSTALLER} failed:\n{p.stderr[-2000:]}")
    return Path(p.stdout.strip().splitlines()[-1])


@pytest.fixture(scope="module")
def dropin_home(tmp_path_factory):
    """A HOME with the drop-in installed by the command users run."""
    home = tmp_path_factory.mktemp("home_dropin")
    p = subprocess.run([sys.executable, "-m", "pyctrl.cli", "buildings", "install"], capture_output=True,
                       text=True, env=pyctrl_child_env(HOME=str(home)), timeout=120)
    assert p.returncode == 0, p.stderr
    return home


def _python312():
    """(executable, LIBDIR, include) of a Python 3.12 with a shared libpython, or the reason there is none."""
    given = os.environ.get(PYTHON312_ENV, "").strip()
    candidates = [given] if given else sorted(glob.glob(os.path.expanduser("~/.pyenv/versions/3.12*/bin/python3.12")))
    candidates += [] if given else [c for c in (shutil.which("python3.12"),) if c]
    code = ("import sys, sysconfig; print(sysconfig.get_config_var('Py_ENABLE_SHARED')); "
            "print(sysconfig.get_config_var('LIBDIR')); print(sysconfig.get_paths()['include']); "
            "print('%d.%d' % sys.version_info[:2])")
    for exe in candidates:
        try:
            p = subprocess.run([exe, "-c", code], capture_output=True, text=True, timeout=60)
        except OSError:
            continue
        lines = p.stdout.split("\n")
        if p.returncode == 0 and len(lines) >= 4 and lines[0] == "1" and lines[3] == "3.12" \
                and (Path(lines[1]) / "libpython3.12.so").exists():
            return exe, Path(lines[1]), Path(lines[2])
    return (f"no Python 3.12 built with --enable-shared (looked at ${PYTHON312_ENV}, "
            f"~/.pyenv/versions/3.12*, python3.12 on PATH)")


@pytest.fixture(scope="module")
def own_home(buildings, tmp_path_factory):
    """A HOME whose ~/.openmodelica/binaries/Buildings holds Buildings' own library built for Python 3.12."""
    found = _python312()
    if isinstance(found, str):
        pytest.skip(found)  # not a fault of the machine's set-up: the comparison needs that Python
    _, libdir, include = found
    home = tmp_path_factory.mktemp("home_own")
    dest = home / ".openmodelica" / "binaries" / "Buildings"
    dest.mkdir(parents=True)
    src = buildings / "Buildings" / "Resources" / "src" / "Utilities" / "IO" / "Python_3_12" / "pythonInterpreter.c"
    out = dest / "libModelicaBuildingsPython_3_12.so"
    # Linked as Buildings' Makefile.linux links it (and as the binary it ships is): without libpython,
    # which the model's executable then links through the "python3.12" of the Library annotation.
    cmd = [os.environ.get("CC", "cc"), "-std=c99", "-O2", "-fPIC", "-shared", f"-I{include}", "-o", str(out),
           str(src), "-Wl,-soname," + out.name]
    p = subprocess.run(cmd, capture_output=True, text=True)
    assert p.returncode == 0, f"{' '.join(cmd)}\n{p.stderr[-2000:]}"
    # The model links -lpython3.12 and runs with this folder on its run path.
    for name in ("libpython3.12.so", "libpython3.12.so.1.0"):
        (dest / name).symlink_to(libdir / name)
    return home


def _env(home, python_path=()):
    env = pyctrl_child_env(HOME=str(home))
    # omc 1.26.9 resolves Buildings' own "modelica://Buildings/..." Python path to a folder that does not
    # exist (a relative URI), for its own library as for the drop-in: the examples need PYTHONPATH.
    env["PYTHONPATH"] = os.pathsep.join([str(p) for p in python_path] + [env.get("PYTHONPATH", "")])
    return env


def _mo(text):
    return '"' + text.replace("\\", "\\\\").replace('"', '\\"') + '"'


def _simulate(omc, buildings, home, folder, models, extra_files=(), python_path=(), options=""):
    """simulate() each model in one omc session in ``folder``; {model: (record, result file)}."""
    folder.mkdir(parents=True, exist_ok=True)
    lines = [f"loadFile({_mo(str(buildings / 'Buildings' / 'package.mo'))}); getErrorString();"]
    lines += [f"loadFile({_mo(str(f))}); getErrorString();" for f in extra_files]
    for i, m in enumerate(models):
        lines.append(f'simulate({m}, fileNamePrefix="m{i}"{options}); getErrorString();')
    src = buildings / "Buildings" / "Resources" / "Python-Sources"
    out = _omc.run_script(omc, "\n".join(lines) + "\n", folder, timeout=1800, check=False,
                          env=_env(home, (src,) + tuple(python_path)), name="run.mos")
    records = _omc.simulate_records(out)
    assert len(records) == len(models), f"omc in {folder}:\n{out[-4000:]}"
    return {m: (rec, folder / f"m{i}_res.mat") for i, (m, rec) in enumerate(zip(models, records))}, out


def _read_all(path):
    """{name: values} of every variable of an omc result file."""
    import scipy.io

    d = scipy.io.loadmat(str(path), chars_as_strings=False)
    chars = d["name"].T
    names = ["".join(row).rstrip("\x00 ") for row in chars]
    info = d["dataInfo"]
    n = d["data_2"].shape[1]
    out = {}
    for j, name in enumerate(names):
        which, col = int(info[0, j]), int(info[1, j])
        if which == 0:
            which, col = 2, 1
        src = d["data_1"] if which == 1 else d["data_2"]
        values = src[abs(col) - 1, :] * (1.0 if col > 0 else -1.0)
        out[name] = np.full(n, values[0]) if which == 1 else values
    return out


def _read_reference(path):
    """Buildings' reference result: {name: values at equidistant times}, and (t0, t1)."""
    values = {}
    for line in path.read_text().splitlines():
        m = re.match(r"^([A-Za-z_][\w.\[\],]*)=\[(.*)\]$", line.strip())
        if m:
            values[m.group(1)] = np.array([float(x) for x in m.group(2).split(",")])
    t = values.pop("time")
    return values, (t[0], t[-1])


def _ok(records, model):
    rec, res = records[model]
    assert res.is_file() and "The simulation finished successfully" in rec["messages"], \
        f"{model}:\n{rec['messages'][-3000:]}"
    return res


@pytest.fixture(scope="module")
def dropin_runs(omc, buildings, dropin_home, tmp_path_factory):
    records, _ = _simulate(omc, buildings, dropin_home, tmp_path_factory.mktemp("run_dropin"), EXAMPLES)
    return records


#: KalmanFilter seeds its random numbers with int(time * 1e5) at each sample: where the
#: floating-point sample time is a hair below an integer in one tool and not in the other, the
#: random draw differs (6 % of the reference points in omc 1.26.9, Buildings' own library alike:
#: the bit-identical test below shows the drop-in is not the cause).
REFERENCE_SLACK = {f"{P}.Examples.KalmanFilter": 0.10}


def _compare_reference(ours, ref, span, model):
    """Each reference point against the drop-in's trajectory at the same time.

    The reference is Dymola's, stored in single precision at equidistant
    times; at a sample instant either side of the jump is the value.  So a
    point matches when it is within the tolerance of the left or the right
    limit there.
    """
    t = ours["time"]
    bad = []
    for name, want in ref.items():
        assert name in ours, f"{model}: no variable {name} in the drop-in's result"
        y = ours[name]
        times = np.linspace(span[0], span[1], len(want)) if len(want) > 2 else np.array(span)
        scale = max(1.0, float(np.max(np.abs(want))))
        for tk, wk in zip(times, want):
            lo = np.searchsorted(t, tk - 1e-9 * max(1.0, span[1]), side="left")
            hi = np.searchsorted(t, tk + 1e-9 * max(1.0, span[1]), side="right")
            near = y[max(lo - 1, 0):min(hi + 1, len(y))]
            if not np.any(np.abs(near - wk) <= 2e-3 * scale):
                bad.append((name, tk, wk, near))
    return bad


@pytest.mark.parametrize("model", EXAMPLES)
def test_example_matches_reference(model, dropin_runs, buildings):
    res = _ok(dropin_runs, model)
    ref_file = buildings / "Buildings" / "Resources" / "ReferenceResults" / "Dymola" / (
        model.replace(".", "_") + ".txt")
    ref, span = _read_reference(ref_file)
    ours = _read_all(res)
    bad = _compare_reference(ours, ref, span, model)
    total = sum(len(v) for v in ref.values())
    allowed = int(REFERENCE_SLACK.get(model, 0.0) * total)
    assert len(bad) <= allowed, f"{model}: {len(bad)} of {total} reference points differ, first: {bad[:5]}"


@pytest.fixture(scope="module")
def own_runs(omc, buildings, own_home, tmp_path_factory):
    records, _ = _simulate(omc, buildings, own_home, tmp_path_factory.mktemp("run_own"), EXAMPLES)
    return records


@pytest.mark.parametrize("model", EXAMPLES)
def test_example_bit_identical_to_buildings_own(model, dropin_runs, own_runs):
    ours = _read_all(_ok(dropin_runs, model))
    theirs = _read_all(_ok(own_runs, model))
    assert sorted(ours) == sorted(theirs)
    differ = [n for n in ours if not np.array_equal(ours[n], theirs[n], equal_nan=True)]
    assert not differ, f"{model}: {len(differ)} variables differ from Buildings' own library: {differ[:10]}"


def test_old_executable_with_the_dropin_stops_cleanly(own_runs, own_home, dropin_home, buildings):
    """An executable linked against libpython3.12 that loads the drop-in: a message to rebuild, no crash."""
    rec, res = own_runs[f"{P}.Functions.Examples.Exchange"]
    exe = res.parent / "m2"
    assert exe.is_file()
    dropin_dir = dropin_home / ".openmodelica" / "binaries" / "Buildings"
    own_dir = own_home / ".openmodelica" / "binaries" / "Buildings"
    env = _env(dropin_home, (buildings / "Buildings" / "Resources" / "Python-Sources",))
    # LD_LIBRARY_PATH goes before the executable's run path: the drop-in is found first, the real
    # libpython3.12 (which it was linked against) through the symbolic link in own_dir.
    env["LD_LIBRARY_PATH"] = f"{dropin_dir}:{own_dir}"
    p = subprocess.run([str(exe)], cwd=res.parent, env=env, capture_output=True, text=True, timeout=300)
    out = p.stdout + p.stderr
    assert p.returncode != 0 and p.returncode > 0, f"exit {p.returncode} (a signal is negative):\n{out[-3000:]}"
    assert "Rebuild the model" in out and "libpython3.12.so.1.0" in out, out[-3000:]


TEST_PACKAGE = '''
package PyCtrlBuildingsTests "Models for tests/test_buildings_omc.py"
  model Raising "A Buildings block whose Python function raises at its third call"
    Buildings.Utilities.IO.Python_3_12.Real_Real pyt(moduleName="pyctrl_fixtures.buildings_funcs",
      functionName="raise_at_third", nDblWri=1, nDblRea=1, samplePeriod=1, passPythonObject=true);
    Modelica.Blocks.Sources.Constant c(k=1.5);
  equation
    connect(c.y, pyt.uR[1]);
    annotation(experiment(StopTime=10));
  end Raising;

  model Mixed "A Buildings Python block and a PyCtrl block in one model, one interpreter"
    Buildings.Utilities.IO.Python_3_12.Real_Real pyt(moduleName="pyctrl_fixtures.buildings_funcs",
      functionName="twice", nDblWri=1, nDblRea=1, samplePeriod=10);
    PyCtrl.Blocks.SampledController con(target="hysteresis", settings="{\\"low\\": 20, \\"high\\": 21}",
      nu=1, ny=1, samplePeriod=10, u={ramp.y});
    Modelica.Blocks.Sources.Ramp ramp(height=4, duration=100, offset=19);
  equation
    connect(ramp.y, pyt.uR[1]);
    annotation(experiment(StopTime=100));
  end Mixed;

  model Calls "A Buildings block called once a second: its function reports calls, RSS and len(sys.path)"
    Buildings.Utilities.IO.Python_3_12.Real_Real pyt(moduleName="pyctrl_fixtures.buildings_funcs",
      functionName="counter", nDblWri=1, nDblRea=3, samplePeriod=1, passPythonObject=true);
    Modelica.Blocks.Sources.Constant c(k=0);
  equation
    connect(c.y, pyt.uR[1]);
    annotation(experiment(StopTime=100000));
  end Calls;
end PyCtrlBuildingsTests;
'''


@pytest.fixture(scope="module")
def test_runs(omc, buildings, dropin_home, tmp_path_factory):
    folder = tmp_path_factory.mktemp("run_tests")
    pkg = folder / "PyCtrlBuildingsTests.mo"
    pkg.write_text(TEST_PACKAGE)
    pyctrl_pkg = ROOT / "modelica" / "PyCtrl" / "package.mo"
    if not (ROOT / "modelica" / "PyCtrl" / "Resources" / "Library" / "linux64" / "libpyctrl.so").is_file():
        pytest.fail("modelica/PyCtrl/Resources/Library/linux64/libpyctrl.so is missing: build first")
    models = ["PyCtrlBuildingsTests.Raising", "PyCtrlBuildingsTests.Mixed", "PyCtrlBuildingsTests.Calls"]
    records, out = _simulate(omc, buildings, dropin_home, folder, models, extra_files=(pyctrl_pkg, pkg),
                             python_path=(FIXTURES,))
    return records


def test_python_error_stops_with_traceback(test_runs):
    rec, res = test_runs["PyCtrlBuildingsTests.Raising"]
    msg = rec["messages"]
    assert "The simulation finished successfully" not in msg
    assert 'Python function \\"raise_at_third\\"' in msg or 'Python function "raise_at_third"' in msg, msg
    assert "Traceback (most recent call last):" in msg, msg
    assert "buildings_funcs.py" in msg and "in _deeper" in msg, msg
    assert "ValueError: failed on purpose at the third call (x=1.5)" in msg, msg
    assert "(null)" not in msg


def test_buildings_and_pyctrl_blocks_in_one_model(test_runs):
    res = _ok(test_runs, "PyCtrlBuildingsTests.Mixed")
    r = _read_all(res)
    t, u, y_b, y_p = r["time"], r["ramp.y"], r["pyt.yR[1]"], r["con.y[1]"]
    # At the end (sample t=100, ramp at 23): Buildings' block doubled its input, PyCtrl's hysteresis is off.
    assert y_b[-1] == pytest.approx(2 * 23.0)
    assert y_p[-1] == 0.0
    # Early on (t=10, ramp 19.4 < 20) the hysteresis was on.
    k = np.searchsorted(t, 15.0)
    assert y_p[k] == 1.0 and y_b[k] == pytest.approx(2 * u[np.searchsorted(t, 10.0, side="right") - 1], rel=1e-9)


def test_1e5_calls_flat_memory(test_runs):
    res = _ok(test_runs, "PyCtrlBuildingsTests.Calls")
    r = _read_all(res)
    t, n, rss, path_len = r["time"], r["pyt.yR[1]"], r["pyt.yR[2]"], r["pyt.yR[3]"]
    assert n[-1] == 100001.0, "one call per second from t=0 to 10^5 s, the object passed back every time"
    at = lambda s: int(np.searchsorted(t, s))  # noqa: E731
    grown_mib = (rss[-1] - rss[at(10000.0)]) / 1024.0
    assert grown_mib < 5.0, f"RSS grew {grown_mib:.1f} MiB between 10^4 and 10^5 calls"
    assert len(set(path_len[at(1.5):])) == 1, "sys.path grew with the calls"
