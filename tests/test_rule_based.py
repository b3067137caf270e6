# SPDX-License-Identifier: BSD-3-Clause
"""The rule-based DHW strategies (Reference, ClockDHW, VGridVar) switch exactly
when their rule says, on constructed input sequences; and all four
neighbourhood controllers run as pyctrl targets through libpyctrl."""
import ctypes
import json

import numpy as np
import pytest

from pyctrl import _paths
from pyctrl.controllers.clock_dhw import ClockDHW
from pyctrl.controllers.reference import Reference
from pyctrl.controllers.vgrid import VGridVar
from pyctrl.errors import SettingsError
from pyctrl.mpc import write_scenario
from pyctrl_fixtures.abi import load_libpyctrl
from pyctrl.neighborhood import interface
from pyctrl.neighborhood.interface import pack_measurements
from pyctrl.targets import BUILTINS, load

DAY0 = 76 * 86400.0   # 18 March 00:00


def run(ctrl, seq, n=1):
    """Outputs for a sequence of (t, {measurement: value}) on n dwellings."""
    return [list(ctrl.exchange(t, pack_measurements(n, time=t, **m))) for t, m in seq]


def test_reference_switches_at_53_and_55():
    T = [54.0, 53.0, 52.99, 54.0, 55.0, 55.01, 54.0, float("nan"), 52.0, float("nan")]
    out = run(Reference(n_dwellings=1), [(60.0 * i, {"T_top": x}) for i, x in enumerate(T)])
    assert [o[0] for o in out] == [0, 0, 1, 1, 1, 0, 0, 0, 1, 1]


def test_reference_is_per_tank():
    out = run(Reference(n_dwellings=3), [(0.0, {"T_top": [52.0, 54.0, 56.0]}),
                                          (60.0, {"T_top": [54.0, 52.0, 56.0]}),
                                          (120.0, {"T_top": [55.5, 54.0, 52.5]})], n=3)
    assert out == [[1, 0, 0], [1, 1, 0], [0, 1, 1]]


def test_clock_dhw_raises_the_band_from_12_to_16():
    c = ClockDHW(delta_T=5.0, n_dwellings=1)
    h = 3600.0
    seq = [(DAY0 + 11 * h + 59 * 60, 56.0),  # before 12:00, band 53-55: off
           (DAY0 + 12 * h, 57.9),            # 12:00, band 58-60: on
           (DAY0 + 13 * h, 60.0),            # not above 60: kept on
           (DAY0 + 14 * h, 60.01),           # above 60: off
           (DAY0 + 15 * h + 59 * 60, 58.5),  # in band: kept off
           (DAY0 + 15 * h + 59 * 60 + 30, 57.99),  # 15:59:30, below 58: on
           (DAY0 + 16 * h, 57.0),            # 16:00, band back to 53-55, above 55: off
           (DAY0 + 86400 + 12 * h - 1, 54.0),  # next day, 11:59:59: in band, kept off
           (DAY0 + 86400 + 12 * h, 54.0)]    # next day 12:00: below 58: on
    out = run(c, [(t, {"T_top": x}) for t, x in seq])
    assert [o[0] for o in out] == [0, 1, 1, 0, 0, 1, 0, 0, 1]
    assert c.active(DAY0 + 12 * h) and not c.active(DAY0 + 16 * h)


def test_vgrid_var_raises_the_band_above_v_lim_per_dwelling():
    c = VGridVar(delta_T=4.0, n_dwellings=2)
    seq = [(0.0, {"T_top": [56.0, 56.0], "V": [251.0, 251.2]}),   # 251 is not above: off / band 57-59: on
           (60.0, {"T_top": [56.5, 58.0], "V": [252.0, 250.0]}),  # d1 raised: on / d2 back to 53-55: off
           (120.0, {"T_top": [59.0, 56.0], "V": [252.0, 250.0]}),  # kept (not above 59) / kept off
           (180.0, {"T_top": [59.1, 56.0], "V": [253.0, 251.5]}),  # above 59: off / raised, 56 < 57: on
           (240.0, {"T_top": [54.0, 56.0], "V": [230.0, 240.0]})]  # in band: kept off / 56 > 55: off
    assert run(c, seq, n=2) == [[0, 1], [1, 0], [1, 0], [0, 1], [0, 0]]


@pytest.mark.parametrize("cls, kw, match", [
    (ClockDHW, {}, "'delta_T' is required"), (VGridVar, {}, "'delta_T' is required"),
    (ClockDHW, {"delta_T": 5, "start_hour": 17}, "start_hour < end_hour"),
    (VGridVar, {"delta_T": "5"}, "must be a number"), (Reference, {"low": 56}, "low must be < high"),
    (Reference, {"lo": 50}, "unknown setting"), (VGridVar, {"delta_T": 1, "n_dwellings": 0}, "positive integer")])
def test_settings_are_checked(cls, kw, match):
    with pytest.raises(SettingsError, match=match):
        cls(**kw)


def test_wrong_measurement_count_names_the_controller():
    with pytest.raises(ValueError, match=r"Reference at t=60 s: got 10 measurements, expected 266"):
        Reference().exchange(60.0, np.zeros(10))


# --- through libpyctrl ------------------------------------------------------------

N = interface.N_DWELLINGS
NU, NY = interface.n_measurements(N), interface.n_commands(N)


@pytest.fixture(scope="module")
def lib():
    try:
        path = _paths.libpyctrl_path()
    except FileNotFoundError as e:
        pytest.skip(f"libpyctrl not built: {e}")
    return load_libpyctrl(path)


@pytest.fixture(scope="module")
def scenario_dir(tmp_path_factory):
    rows = 2 * 1440
    t = DAY0 + 60.0 * np.arange(rows)
    tod = (t % 86400) / 3600
    pv = np.maximum(0.0, np.sin(np.pi * (tod - 7) / 12))[:, None] * np.full((1, N), 3500.0)
    load = np.full((rows, N), 450.0)
    return write_scenario(tmp_path_factory.mktemp("scen"), DAY0, 6 + 0 * tod, load, pv)


def synthetic_day(rng, steps):
    """A 60 s sequence of neighbourhood measurements with tanks drifting through the band."""
    T = rng.uniform(51.0, 61.0, N)
    for k in range(steps):
        t = DAY0 + 10 * 3600 + 60.0 * k
        V = 240.0 + 15.0 * rng.random(N)
        yield t, pack_measurements(N, time=t, T_out=6.0, T_top=T - 0.03 * k, V=V,
                                   T_bottom=T - 10.0)


@pytest.mark.parametrize("name, settings", [("reference", {}), ("clock_dhw", {"delta_T": 5}),
                                            ("vgrid_var", {"delta_T": 5, "V_lim": 251}),
                                            ("market_mpc", {"N": 48, "W": 500})])
def test_controllers_run_through_libpyctrl(lib, scenario_dir, name, settings):
    if name == "market_mpc":
        settings = dict(settings, scenario=str(scenario_dir))
    assert name in BUILTINS
    c = lib.pyctrl_new(name.encode(), json.dumps(settings).encode(), NU, NY)
    assert c, lib.pyctrl_last_error().decode()
    twin = load(name, settings, NU, NY).instance     # the same target, called directly
    y = (ctypes.c_double * NY)()
    switched = 0
    prev = None
    try:
        for t, u in synthetic_day(np.random.default_rng(7), 200):
            assert lib.pyctrl_exchange(c, t, u.ctypes.data_as(ctypes.POINTER(ctypes.c_double)), NU, y, NY) == 0, \
                lib.pyctrl_last_error().decode()
            got = list(y)
            assert got == list(twin.exchange(t, u))
            assert set(got) <= {0.0, 1.0}
            switched += prev is not None and got != prev
            prev = got
    finally:
        lib.pyctrl_free(c)
    assert switched > 0   # the sequence really exercises the rule


def test_libpyctrl_checks_the_declared_sizes(lib):
    c = lib.pyctrl_new(b"reference", b"{}", NU - 1, NY)
    assert not c
    msg = lib.pyctrl_last_error().decode()
    assert "266 inputs" in msg and f"nu={NU - 1}" in msg
