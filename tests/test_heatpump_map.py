# SPDX-License-Identifier: BSD-3-Clause
"""The neighbourhood heat pump (csrc/models/neighborhood/heatpump.c), called through
tests/c/nbh_hp_probe (the same C functions the plant calls at each 60 s instant):

* the COP map against the reference's six figures (../shared/reference/neighborhood.md,
  within 10 %), its monotonicity (falls with the condenser's water temperature, rises with
  the outdoor temperature), its bounds, and the extrapolation the header documents,
  re-derived here from the figures alone;
* the operating point: the water leaving the condenser is warmer than every tank layer
  the coil heats by the coil's approach, never below T_cond_min, and no charging above
  T_cond_max; in floor-heating mode the effectiveness of the pipes sets the approach.
"""
import math
import os
import subprocess
from pathlib import Path

import numpy as np
import pytest

ROOT = Path(__file__).resolve().parents[1]
FIGURES = [(35, 2, 3.17), (35, 7, 3.82), (50, -10, 1.77), (50, 2, 2.18), (50, 7, 2.59), (50, 18, 3.28)]
CP = 4180.0
LAYERS = 10


def probe_path():
    p = Path(os.environ.get("PYCTRL_NBH_HP_PROBE", ROOT / "build" / "tests" / "c" / "nbh_hp_probe"))
    if not p.is_file():
        pytest.skip(f"{p} is not built: build the C tree (cmake --build build) or set PYCTRL_NBH_HP_PROBE")
    return p


def probe(lines, **params):
    args = [str(probe_path())] + [f"{k}={float(v)!r}" for k, v in params.items()]
    out = subprocess.run(args, input="\n".join(lines) + "\n", capture_output=True, text=True, timeout=60)
    assert out.returncode == 0, out.stderr
    return np.array([[float(x) for x in row.split()] for row in out.stdout.splitlines()])


def cop(t_cond, t_out):
    t_cond, t_out = np.broadcast_arrays(np.asarray(t_cond, float), np.asarray(t_out, float))
    return probe([f"cop {float(a)!r} {float(b)!r}" for a, b in zip(t_cond.ravel(), t_out.ravel())])[:, 0].reshape(t_cond.shape)


def operating_point(t_out, fh, t_slab, layers, **params):
    row = probe([f"op {float(t_out)!r} {float(fh)!r} {float(t_slab)!r} " + " ".join(repr(float(t)) for t in layers)], **params)[0]
    keys = ("t_cond_dhw", "q_dhw", "p_dhw", "cop_dhw", "t_cond_fh", "q_fh", "p_fh", "cop_fh")
    return dict(zip(keys, row))


def defaults():
    exe = Path(os.environ.get("PYCTRL_SIM", ROOT / "build" / "csrc" / "sim" / "pyctrl-sim"))
    import json
    desc = json.loads(subprocess.run([str(exe), "neighborhood", "--describe"], capture_output=True, text=True,
                                     check=True).stdout)
    return {v["name"]: v["start"] for v in desc["variables"] if v["causality"] == "parameter"}


# ------------------------------------------------------------------ the map

def test_the_map_reproduces_the_six_reference_figures_within_10_percent():
    got = cop([f[0] for f in FIGURES], [f[1] for f in FIGURES])
    for (tw, to, ref), c in zip(FIGURES, got):
        assert abs(c / ref - 1) <= 0.10, f"COP({tw} degC water, {to} degC outdoor) = {c:.3f}, reference {ref}"
    # the map is built through the figures, so it meets them much closer than 10 %
    np.testing.assert_allclose(got, [f[2] for f in FIGURES], rtol=1e-9)


def test_cop_falls_with_water_and_rises_with_outdoor_temperature():
    tw = np.arange(20.0, 80.01, 0.5)
    to = np.arange(-25.0, 35.01, 0.5)
    grid = cop(tw[:, None], to[None, :])
    assert np.all(np.diff(grid, axis=0) <= 1e-12), "COP rises with the water temperature somewhere"
    assert np.all(np.diff(grid, axis=1) >= -1e-12), "COP falls with the outdoor temperature somewhere"
    # and strictly inside the figures' range, where the data say it changes
    inside = grid[(tw >= 35) & (tw <= 75)][:, (to >= -10) & (to <= 18)]
    assert np.all(np.diff(inside, axis=0) < 0) and np.all(np.diff(inside, axis=1) > 0)


def test_bounds_no_credit_outside_the_figures():
    # no figure below 35 degC water or above 18 degC outdoor: the map holds there
    np.testing.assert_allclose(cop([20, 25, 30, 35], 7), cop(35, 7), rtol=1e-12)
    np.testing.assert_allclose(cop(50, [18, 22, 30, 40]), cop(50, 18), rtol=1e-12)
    grid = cop(np.arange(20, 81, 5.0)[:, None], np.arange(-25, 36, 5.0)[None, :])
    assert grid.max() == pytest.approx(cop(35, 18)) and grid.max() < 5.0   # no need of a COP cap
    assert grid.min() >= 1.0


def test_extrapolation_is_conservative():
    k = 273.15
    # above 50 degC: below a constant Carnot fraction from the 50 degC figures (the previous map)
    for to, ref in [(-10, 1.77), (2, 2.18), (7, 2.59), (18, 3.28)]:
        eta = ref * (50 - to) / (50 + k)
        for tw in (55.0, 60.0, 65.0, 70.0, 75.0):
            assert cop(tw, to) <= eta * (tw + k) / (tw - to) + 1e-12
            assert cop(tw, to) >= 1.2                  # ... but still a heat pump, not a heater
    # below -10 degC: below both the figure held and a constant Carnot fraction
    assert cop(50, -20) < 1.77 and cop(50, -20) <= 1.77 * 60 / 70 + 1e-12
    # the 35 degC line has two figures; beyond them it stays below a constant Carnot fraction
    for to, eta_pt in [(-10, 3.17 * 33), (-5, 3.17 * 33), (12, 3.82 * 28), (18, 3.82 * 28)]:
        assert cop(35, to) <= eta_pt / (35 - to) + 1e-12


def independent_map(tw, to):
    """The documented map (heatpump.c's header), re-derived from the six figures."""
    k = 273.15
    to = min(to, 18.0)
    xs, ys = [-10.0, 2.0, 7.0, 18.0], [1.77, 2.18, 2.59, 3.28]
    c50 = float(np.interp(to, xs, ys)) if to >= -10 else 1.77 + (to + 10) * (2.18 - 1.77) / 12
    r = float(np.interp(to, [2, 7], [3.17 / 2.18, 3.82 / 2.59]))
    e = float(np.interp(to, [2, 7], [3.17 * 33 / (35 + k), 3.82 * 28 / (35 + k)]))
    c35 = min(r * c50, e * (35 + k) / (35 - to))
    if tw <= 50:
        w = min(max((tw - 35) / 15, 0.0), 1.0)
        c = 1 / (1 / c35 + w * (1 / c50 - 1 / c35))
    else:
        fall = (1 - (2.18 * 48 / (50 + k)) / (3.17 * 33 / (35 + k))) / 15
        c = c50 * ((tw + k) / (tw - to)) / ((50 + k) / (50 - to)) * max(1 - fall * (tw - 50), 0.0)
    return max(c, 1.0)


def test_the_c_map_is_the_documented_one():
    tw = np.array([25.0, 35.0, 40.0, 45.0, 50.0, 52.5, 57.0, 63.0, 70.0, 75.0])
    to = np.array([-20.0, -10.0, -3.0, 2.0, 4.5, 7.0, 12.0, 18.0, 25.0])
    got = cop(tw[:, None], to[None, :])
    want = np.array([[independent_map(a, b) for b in to] for a in tw])
    np.testing.assert_allclose(got, want, rtol=1e-12)


# ------------------------------------------------------------------ the operating point

def test_dhw_condenser_is_above_every_layer_the_coil_heats():
    p = defaults()
    mc = p["m_hp"] * CP
    approach = p["Q_nom"] / mc + p["Q_nom"] / p["UA_hx"]
    assert 4.0 < approach < 10.0                  # a few kelvin for a 2.4 kW/K coil at 7.5 l/min
    first = int(p["hx_first"])
    rng = np.random.default_rng(3)
    for _ in range(20):
        layers = np.sort(rng.uniform(10, 68, LAYERS))[::-1]      # stratified, warm on top
        if rng.random() < 0.3:
            layers[first + 1] = layers[first - 1] + 3.0          # a warm layer inside the coil
        op = operating_point(7.0, 0.0, 25.0, layers)
        warmest = layers[first - 1:].max()
        assert op["t_cond_dhw"] == pytest.approx(max(warmest + approach, p["T_cond_min"]), abs=1e-9)
        assert op["t_cond_dhw"] > layers[first - 1:].max()      # warmer than every coil layer
        if op["t_cond_dhw"] < p["T_cond_max"]:
            assert op["q_dhw"] == p["Q_nom"]
            assert op["p_dhw"] == pytest.approx(op["q_dhw"] / cop(op["t_cond_dhw"], 7.0), rel=1e-12)
        else:
            assert op["q_dhw"] == 0.0


def test_layers_above_the_coil_do_not_set_the_condenser():
    p = defaults()
    first = int(p["hx_first"])
    cold = np.full(LAYERS, 20.0)
    hot_top = cold.copy()
    hot_top[:first - 1] = 60.0
    assert operating_point(7.0, 0.0, 25.0, hot_top)["t_cond_dhw"] == operating_point(7.0, 0.0, 25.0, cold)[
        "t_cond_dhw"]


def test_a_cold_tank_charges_at_the_minimum_condensing_temperature():
    p = defaults()
    op = operating_point(7.0, 0.0, 25.0, np.full(LAYERS, 12.0))
    assert op["t_cond_dhw"] == p["T_cond_min"] == 35.0
    assert op["cop_dhw"] == pytest.approx(3.82, rel=1e-9)        # the 35 degC figure, nothing better
    op = operating_point(7.0, 0.0, 25.0, np.full(LAYERS, 12.0), T_cond_min=45.0)
    assert op["t_cond_dhw"] == 45.0


def test_no_charging_above_the_condensers_limit():
    p = defaults()
    approach = p["Q_nom"] / (p["m_hp"] * CP) + p["Q_nom"] / p["UA_hx"]
    below = operating_point(7.0, 0.0, 25.0, np.full(LAYERS, p["T_cond_max"] - approach - 0.5))
    above = operating_point(7.0, 0.0, 25.0, np.full(LAYERS, p["T_cond_max"] - approach + 0.5))
    assert below["q_dhw"] == p["Q_nom"] and above["q_dhw"] == 0.0 and above["p_dhw"] == 0.0


def test_floor_heating_condenser_follows_the_pipes_effectiveness():
    p = defaults()
    mc = p["m_hp"] * CP
    eps = 1 - math.exp(-p["UA_fh"] / mc)
    for fh, slab, to in [(1.0, 33.0, 2.0), (0.5, 36.0, 7.0), (0.3, 25.0, -5.0), (0.0, 30.0, 7.0)]:
        op = operating_point(to, fh, slab, np.full(LAYERS, 50.0))
        q = fh * p["Q_nom"]
        assert op["q_fh"] == pytest.approx(q)
        assert op["t_cond_fh"] == pytest.approx(max(slab + q / (eps * mc), p["T_cond_min"]), abs=1e-9)
        assert op["cop_fh"] == pytest.approx(cop(op["t_cond_fh"], to), rel=1e-12)
    # a January day: the floor heating gets the 35 degC figures, not more
    assert operating_point(2.0, 0.6, 26.0, np.full(LAYERS, 50.0))["cop_fh"] == pytest.approx(3.17, rel=1e-9)


def test_bad_requests_are_named(tmp_path):
    exe = str(probe_path())
    out = subprocess.run([exe], input="cop 50\n", capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "line 1" in out.stderr
    out = subprocess.run([exe, "UA_coil=3"], input="", capture_output=True, text=True, timeout=60)
    assert out.returncode == 2 and "UA_coil" in out.stderr
