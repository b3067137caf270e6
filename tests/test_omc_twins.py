# SPDX-License-Identifier: BSD-3-Clause
"""The Modelica twins PyCtrl.Examples.Building and .Hydronic agree with their C models.

Each twin is compiled and simulated in OpenModelica (omc) and its C model is run by
pyctrl-sim, both with the Python hysteresis ``pyctrl.controllers:Hysteresis``
({"low": 20, "high": 21}) every 900 s, on the same weather file (the project's
synthetic year, written here, so /work/shared is not needed) over two days at a
relative tolerance of 1e-8.  Sample by sample:

- the heater (valve) commands y1..y3 are identical at every sample;
- the zone air temperatures T1..T3 differ by at most ``T_TOL`` K.  Both solvers
  integrate the same equations to their own tolerance (omc: DASSL, pyctrl-sim:
  CVODE BDF, atol 1e-8); the difference shrinks with the tolerance (measured on the
  building: 4.6e-6 K at 1e-8, 1.7e-7 K at 1e-10), so it is solver error, not a
  difference of model;
- the weather each side sees (T_out, GHI, I_south) agrees to rounding;
- the energy accounts E_heat, E_sun, E_out agree, and the twin's balance
  E_heat + E_sun - E_out = U(t) - U(0) closes.

Also, without simulating again: the twins have the C models' states (same names,
up to Hydronic's water states, see ``HYDRONIC_STATE_NAMES``) and the C parameters
with the same defaults and units.  The compiled Building is run again with only the
weather changed: the analytic default, and the Uccle TMYx file shipped with pyctrl.

omc is found by pyctrl._omc (PYCTRL_OMC, PATH, OPENMODELICAHOME); without it the
tests skip, unless PYCTRL_REQUIRE_OPENMODELICA=1 (CI), then they fail.  The compile
and simulate times omc reports are printed (pytest -s) and kept as user properties.
"""
import json
import os
import re
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from pyctrl import _omc
from pyctrl.weather import bundled as bundled_weather

# Compiled in OpenModelica: part of tools/test.sh's OpenModelica stage.
pytestmark = pytest.mark.openmodelica

ROOT = Path(__file__).resolve().parent.parent
PACKAGE = ROOT / "modelica" / "PyCtrl"
UCCLE = bundled_weather("uccle-mos")  # shipped with pyctrl

STOP = 2 * 86400.0
PERIOD = 900.0
RTOL = 1e-8
T_TOL = 5e-5       # K, zone air, both sides at RTOL (measured: <= 4.6e-6 K)
WEATHER_TOL = 1e-9  # relative, weather as seen by each side (measured: 0 to 1e-13)
SETTINGS = '{"low":20,"high":21}'
ZONES = (1, 2, 3)

# (Modelica class, C model, number of states)
TWINS = [("Building", "building", 153), ("Hydronic", "hydronic", 167)]


def hydronic_state_name(c_name):
    """The Modelica name of a C state of the hydronic model (``return`` is a keyword there)."""
    m = re.fullmatch(r"(supply|return)\.T\[(\d+)\]", c_name)
    if m:
        return f"{'T_sup' if m.group(1) == 'supply' else 'T_ret'}[{m.group(2)}]"
    m = re.fullmatch(r"rad(\d)\.T\[(\d+)\]", c_name)
    if m:
        return f"T_rad[{m.group(1)},{m.group(2)}]"
    return c_name


STATE_NAME = {"building": lambda n: n, "hydronic": hydronic_state_name}


@pytest.fixture(scope="module")
def omc(omc_msl):
    # The model reads its tables with the MSL (conftest.omc_msl skips or fails without it).
    return omc_msl


@pytest.fixture(scope="module")
def sim():
    path = os.environ.get("PYCTRL_SIM")
    if not path:
        try:
            import pyctrl
            path = os.path.join(os.path.dirname(pyctrl.__file__), "_lib", "pyctrl-sim")
        except ImportError:
            path = ""
    if not (path and os.access(path, os.X_OK)):
        pytest.skip("pyctrl-sim is not built: set PYCTRL_SIM to the binary (source tools/devenv.sh), "
                    "or pip install the package")
    return path


@pytest.fixture(scope="module")
def weather_file(tmp_path_factory):
    from pyctrl import weather

    try:
        table = weather.synthetic()
    except ImportError as e:
        pytest.skip(f"pyctrl.weather.synthetic needs pvlib and pandas: {e}")
    path = tmp_path_factory.mktemp("weather") / "weather_synthetic.mos"
    weather.write_mos(path, table, city="synthetic-Uccle")
    return path


def run_sim(sim, model, weather, out):
    from pyctrl.bench.methods import child_env

    cmd = [sim, model, "--controller", "pyctrl.controllers:Hysteresis", "--settings", SETTINGS,
           "--period", repr(PERIOD), "--stop-time", repr(STOP), "--rtol", repr(RTOL),
           "--param", f"weather={weather}", "--output", str(out)]
    p = subprocess.run(cmd, env=child_env(), capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, f"{' '.join(cmd)} exited with {p.returncode}:\n{p.stderr[-3000:]}"
    return out


def omc_times(stdout):
    """timeCompile, timeSimulation, ... of the last simulate() record, in s."""
    return {k: float(v) for k, v in re.findall(r"\b(time\w+) = ([0-9.eE+-]+)", stdout)}


def simulate_twin(omc, cls, weather, workdir):
    script = (f'loadModel(Modelica, {{"4.1.0"}}); getErrorString();\n'
              f'loadFile("{PACKAGE / "package.mo"}"); getErrorString();\n'
              f'simulate(PyCtrl.Examples.{cls}, stopTime={STOP!r}, tolerance={RTOL!r}, '
              f'numberOfIntervals={int(STOP / PERIOD)}, fileNamePrefix="{cls}", '
              f'simflags="-override=weatherFile={weather}"); getErrorString();\n')
    out = _omc.run_script(omc, script, workdir, name=f"{cls}.mos")
    assert _omc.result_file(out), f"omc could not simulate PyCtrl.Examples.{cls}:\n{out[-4000:]}"
    assert "The simulation finished successfully" in _omc.simulate_messages(out), out[-4000:]
    # Not the record's resultFile: omc 1.26.9 takes any "-r" inside simflags
    # (here in "pytest-of-root") for a result file option and reports a
    # wrong name, though the executable writes the usual one.
    result = Path(workdir) / f"{cls}_res.mat"
    assert result.is_file(), f"omc reported success but wrote no {result}:\n{out[-4000:]}"
    return result, omc_times(out)


@pytest.fixture(scope="module", params=TWINS, ids=[t[0] for t in TWINS])
def twin(request, omc, sim, weather_file, tmp_path_factory):
    cls, model, n_states = request.param
    work = tmp_path_factory.mktemp(cls)
    omc_mat, times = simulate_twin(omc, cls, weather_file, work)
    print(f"\n{cls}: omc frontend+backend+codegen+C compile "
          f"{sum(times.get(k, 0.0) for k in ('timeFrontend', 'timeBackend', 'timeSimCode', 'timeTemplates', 'timeCompile')):.1f} s, "
          f"simulate {times.get('timeSimulation', float('nan')):.1f} s (2 days, tolerance {RTOL:g})")
    c_mat = run_sim(sim, model, weather_file, work / f"{model}_c.mat")
    return {"cls": cls, "model": model, "n_states": n_states, "work": work, "omc_mat": omc_mat,
            "c_mat": c_mat, "times": times, "sim": sim}


NAMES = ["time"] + [f"T{z}" for z in ZONES] + [f"y{z}" for z in ZONES] + ["T_out", "GHI", "I_south"]


def at_samples(omc_mat, c_mat):
    """Both results at pyctrl-sim's sample times; omc's value after the event at each."""
    m = _omc.read_result(omc_mat, NAMES)
    c = _omc.read_result(c_mat, NAMES)
    t = c["time"]
    assert len(t) == int(STOP / PERIOD) + 1, f"pyctrl-sim wrote {len(t)} rows"
    # omc writes an event instant twice (before and after); the last row at t_k
    # is after the controller's call, as pyctrl-sim's row.
    last = np.searchsorted(m["time"], t, side="right") - 1
    assert np.all(last >= 0) and np.array_equal(m["time"][last], t), "omc's result lacks some sample times"
    return {k: m[k][last] for k in NAMES}, c


def test_heater_commands_identical_and_temperatures_close(twin, record_result):
    m, c = at_samples(twin["omc_mat"], twin["c_mat"])
    for z in ZONES:
        y_m, y_c = m[f"y{z}"], c[f"y{z}"]
        assert set(np.unique(y_c)) <= {0.0, 1.0}
        # A controller that does nothing would pass the comparison trivially.
        assert 0 < np.count_nonzero(np.diff(y_c)), f"y{z} never switches in {twin['model']}"
        differ = np.flatnonzero(y_m != y_c)
        assert differ.size == 0, (f"{twin['cls']}: y{z} differs at {differ.size} of {len(y_c)} samples, "
                                  f"first at t={c['time'][differ[0]]:g} s")
    dT = max(float(np.max(np.abs(m[f"T{z}"] - c[f"T{z}"]))) for z in ZONES)
    print(f"{twin['cls']}: {len(c['time'])} samples, y identical, max |dT| = {dT:.2e} K")
    record_result("max_dT_K", dT)
    for k, v in twin["times"].items():
        record_result(k, v)
    assert dT <= T_TOL, f"{twin['cls']}: zone air temperatures differ by up to {dT:.3g} K (> {T_TOL:g} K)"


def test_both_see_the_same_weather(twin):
    m, c = at_samples(twin["omc_mat"], twin["c_mat"])
    for name in ("T_out", "GHI", "I_south"):
        scale = max(1.0, float(np.max(np.abs(c[name]))))
        d = float(np.max(np.abs(m[name] - c[name])))
        assert d <= WEATHER_TOL * scale, f"{twin['cls']}: {name} differs by up to {d:.3g}"
    assert np.max(c["GHI"]) > 50, "the two days have no sun: the comparison would not test the irradiance"


def test_energy_accounts_agree_and_balance(twin):
    """E_heat, E_sun, E_out agree with the C model, and E_heat + E_sun - E_out = U(t) - U(0) in the twin."""
    names = ["time", "E_heat", "E_sun", "E_out", "U"]
    m = _omc.read_result(twin["omc_mat"], names)
    c = _omc.read_result(twin["c_mat"], names)
    for name in names[1:4]:
        scale = float(np.max(np.abs(c[name])))
        assert scale > 1.0, f"{name} stays below 1 kWh: the comparison would not test it"
        d = abs(float(m[name][-1]) - float(c[name][-1]))
        assert d <= 1e-5 * scale, f"{twin['cls']}: {name} at the end differs by {d:.3g} kWh"
    residual = m["E_heat"] + m["E_sun"] - m["E_out"] - (m["U"] - m["U"][0])
    assert float(np.max(np.abs(residual))) <= 1e-6 * float(np.max(np.abs(m["E_out"]))), \
        f"{twin['cls']}: the energy balance does not close (residual {np.max(np.abs(residual)):.3g} kWh)"


def describe(sim, model):
    p = subprocess.run([sim, model, "--describe"], capture_output=True, text=True, timeout=60)
    assert p.returncode == 0, p.stderr
    return json.loads(p.stdout)["variables"]


def test_same_states_as_the_c_model(twin):
    import scipy.io

    d = scipy.io.loadmat(str(twin["omc_mat"]), chars_as_strings=False)
    names = ["".join(r).rstrip("\x00 ") for r in d["name"].T]
    omc_states = {n[4:-1] for n in names if n.startswith("der(") and n.endswith(")")}
    rename = STATE_NAME[twin["model"]]
    c_states = {rename(v["name"]) for v in describe(twin["sim"], twin["model"]) if v["causality"] == "state"}
    assert len(c_states) == twin["n_states"]
    assert omc_states == c_states, (f"only in omc: {sorted(omc_states - c_states)[:8]}, "
                                    f"only in C: {sorted(c_states - omc_states)[:8]}")


def test_same_parameters_defaults_and_units(twin):
    init = twin["omc_mat"].with_name(twin["cls"] + "_init.xml")
    params = {}
    for sv in ET.parse(init).getroot().iter("ScalarVariable"):
        real = sv.find("Real")
        if sv.get("causality") == "parameter" and real is not None:
            params[sv.get("name")] = (float(real.get("start", "nan")), real.get("unit", ""))
    c_params = [v for v in describe(twin["sim"], twin["model"]) if v["causality"] == "parameter"]
    assert len(c_params) > 80
    for v in c_params:
        assert v["name"] in params, f"{twin['cls']} lacks the C parameter {v['name']}"
        value, unit = params[v["name"]]
        assert value == pytest.approx(float(v["start"]), rel=1e-15), v["name"]
        assert unit == v["unit"], f"{v['name']}: unit {unit!r} in Modelica, {v['unit']!r} in C"


@pytest.mark.parametrize("source", ["analytic", "uccle"])
def test_building_with_other_weather(twin, source, tmp_path):
    """The compiled Building rerun with only the weather changed: the analytic default
    (weatherFile = "", the C model's weather = "") and the shipped Uccle TMYx file."""
    if twin["cls"] != "Building":
        pytest.skip("run for Building only, to keep the test short")
    if source == "analytic":
        weather = ""
    else:
        weather = str(UCCLE)
    exe = twin["work"] / twin["cls"]
    out = tmp_path / f"{source}_omc.mat"
    # Only parameters can be overridden: the tolerance stays the compiled one.
    p = subprocess.run([str(exe), f"-override=weatherFile={weather}", f"-r={out}"], cwd=twin["work"],
                       env=_omc.environment(_omc.find_omc()), capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stdout[-3000:] + p.stderr[-2000:]
    c_mat = run_sim(twin["sim"], twin["model"], weather, tmp_path / f"{source}_c.mat")
    m, c = at_samples(out, c_mat)
    for z in ZONES:
        assert np.array_equal(m[f"y{z}"], c[f"y{z}"]), f"{source} weather: y{z} differs"
    dT = max(float(np.max(np.abs(m[f"T{z}"] - c[f"T{z}"]))) for z in ZONES)
    print(f"Building, {source} weather: max |dT| = {dT:.2e} K")
    assert dT <= T_TOL
    for name in ("T_out", "GHI", "I_south"):
        scale = max(1.0, float(np.max(np.abs(c[name]))))
        assert float(np.max(np.abs(m[name] - c[name]))) <= WEATHER_TOL * scale, f"{source} weather: {name} differs"


def test_bad_weather_file_stops_with_a_message_naming_it(twin, weather_file, tmp_path):
    """A missing file and a TMY3 file without its #LOCATION line stop the twin at
    initialisation with one line naming the file (the compiled Building, rerun)."""
    if twin["cls"] != "Building":
        pytest.skip("run for Building only, to keep the test short")
    no_location = tmp_path / "no_location.mos"
    no_location.write_text("".join(line for line in weather_file.read_text().splitlines(keepends=True)
                                   if not line.startswith("#LOCATION")))
    missing = tmp_path / "missing.mos"
    for path, expect in ((missing, "Not possible to open file"), (no_location, 'no "#LOCATION,..." header line')):
        p = subprocess.run([str(twin["work"] / twin["cls"]), f"-override=weatherFile={path}",
                            f"-r={tmp_path / 'bad.mat'}"], cwd=twin["work"], env=_omc.environment(_omc.find_omc()),
                           capture_output=True, text=True, timeout=600)
        assert p.returncode != 0, f"the twin ran with the weather file {path}"
        lines = [ln for ln in (p.stdout + p.stderr).splitlines() if str(path) in ln]
        assert any(expect in ln for ln in lines), f"{path}: no message {expect!r} naming the file:\n{p.stdout[-2000:]}"


def test_controller_can_be_replaced_by_the_modelica_hysteresis(omc, tmp_path):
    """The interface the coupling benchmark relies on: redeclaring ``con`` as
    PyCtrl.Blocks.SampledHysteresis gives a complete model (omc's checkModel: no compile)."""
    lines = [f'loadModel(Modelica, {{"4.1.0"}}); getErrorString();',
             f'loadFile("{PACKAGE / "package.mo"}"); getErrorString();']
    for cls, _, _ in TWINS:
        lines.append(f'loadString("model N{cls} extends PyCtrl.Examples.{cls}(redeclare PyCtrl.Blocks.SampledHysteresis '
                     f'con(nu=3, ny=3, samplePeriod=samplePeriod, low=20, high=21)); end N{cls};"); getErrorString();')
        lines.append(f"checkModel(N{cls}); getErrorString();")
    out = _omc.run_script(omc, "\n".join(lines) + "\n", tmp_path, name="redeclare.mos")
    for cls, _, _ in TWINS:
        assert f"Check of N{cls} completed successfully" in out, out[-3000:]
