# SPDX-License-Identifier: BSD-3-Clause
"""The benchmark plants "building" and "hydronic" (csrc/models/building, csrc/models/hydronic):
their size as pyctrl-sim describes it, a week with native:hysteresis (nu = ny = 3) on the
default weather and on the real Uccle file, plausible zone temperatures, and the energy
balance E_heat + E_sun - E_out = U(end) - U(start) from the models' own accumulators.
"""
import json
import subprocess
from pathlib import Path

import numpy as np
import pytest

import pyctrl
from pyctrl import _paths
from pyctrl import weather as weather_files
from pyctrl.errors import SimulationError

WEEK = 7 * 86400.0
JAN_10 = 9 * 86400.0
MOS = weather_files.bundled("uccle-mos")  # shipped with pyctrl: every clone has it
WEATHERS = [pytest.param(None, id="default"),
            pytest.param(MOS, id="uccle")]


def _states(model):
    out = subprocess.run([str(_paths.sim_executable()), model, "--describe"], capture_output=True, text=True,
                         check=True).stdout
    d = json.loads(out)
    return d, [v["name"] for v in d["variables"] if v["causality"] == "state"]


def test_describe_reports_the_paper_sizes():
    d, states = _states("building")
    assert len(states) == 153  # 150 thermal (3 zones x (air, furniture) + 16 constructions x 9 cells) + 3 energies
    assert d["measurements"] == ["T1", "T2", "T3"] and d["commands"] == ["y1", "y2", "y3"]
    assert [s["name"] for s in d["string_parameters"]] == ["weather"]
    h, hstates = _states("hydronic")
    assert len(hstates) == 167  # the building + generator, 2 x 2 pipe volumes, 3 x 3 radiator segments, E_heat
    assert set(states) <= set(hstates)  # the same building, not a variant
    assert h["measurements"] == ["T1", "T2", "T3"] and h["commands"] == ["y1", "y2", "y3"]


@pytest.mark.parametrize("model", ["building", "hydronic"])
@pytest.mark.parametrize("wfile", WEATHERS)
def test_week_with_native_hysteresis(model, wfile):
    params = {"weather": str(wfile)} if wfile else None
    r = pyctrl.simulate(model, "native:hysteresis", {"low": 20.0, "high": 21.0}, period=900.0, start_time=JAN_10,
                        stop_time=JAN_10 + WEEK, params=params)
    assert len(r.time) == 673
    assert r["T_out"].mean() < 10  # January
    settled = r.time >= JAN_10 + 86400.0
    for z in "123":
        T, y = r["T" + z][settled], r["y" + z][settled]
        # Hysteresis 20-21: sampled every 15 min, a zone over- and undershoots a little.
        assert 19.0 < T.min() and T.max() < 23.5, (z, T.min(), T.max())
        assert 20.0 < T.mean() < 21.8
        switches = np.count_nonzero(np.diff(y) != 0)
        assert switches >= 14, (z, switches)  # it really cycles, at least once a day
        assert 0.05 < y.mean() < 0.95
    # Heat was needed and delivered: the heater (building) or the radiators (hydronic).
    assert r["Q1"].max() > 500


@pytest.mark.parametrize("model", ["building", "hydronic"])
def test_energy_balance_within_one_percent(model):
    r = pyctrl.simulate(model, "native:hysteresis", period=900.0, start_time=JAN_10, stop_time=JAN_10 + 3 * 86400.0)
    e_heat, e_sun, e_out = r["E_heat"][-1], r["E_sun"][-1], r["E_out"][-1]
    stored = r["U"][-1] - r["U"][0]
    assert e_heat > 10 and e_sun > 1 and e_out > 10
    residual = e_heat + e_sun - e_out - stored
    assert abs(residual) < 0.01 * e_heat, (e_heat, e_sun, e_out, stored, residual)
    # The heater's accumulator matches its power, sampled (y is held between samples).
    q = r["Q1"] + r["Q2"] + r["Q3"]
    if model == "building":
        held = np.sum(q[:-1] * np.diff(r.time)) / 3.6e6
        assert e_heat == pytest.approx(held, rel=1e-6)


def test_models_refuse_bad_parameters_by_name():
    with pytest.raises(SimulationError, match="A_win1"):
        pyctrl.simulate("building", "native:hysteresis", period=900.0, stop_time=900.0, params={"A_win1": 50.0})
    with pytest.raises(SimulationError, match="ext.insulation.lambda"):
        pyctrl.simulate("building", "native:hysteresis", period=900.0, stop_time=900.0,
                        params={"ext.insulation.lambda": 0.0})
    with pytest.raises(SimulationError, match="m_nom"):
        pyctrl.simulate("hydronic", "native:hysteresis", period=900.0, stop_time=900.0, params={"m_nom": -1.0})


def test_python_hysteresis_gives_the_same_week_as_native():
    kw = dict(period=900.0, start_time=JAN_10, stop_time=JAN_10 + 2 * 86400.0)
    a = pyctrl.simulate("building", "native:hysteresis", **kw)
    b = pyctrl.simulate("building", "pyctrl.controllers:Hysteresis", {"low": 20.0, "high": 21.0}, **kw)
    for z in "123":
        np.testing.assert_array_equal(a["y" + z], b["y" + z])
        np.testing.assert_allclose(a["T" + z], b["T" + z], rtol=0, atol=1e-9)
