# SPDX-License-Identifier: BSD-3-Clause
"""Neighbourhood metrics on constructed results with known answers."""
import numpy as np
import pytest

from pyctrl.neighborhood import metrics
from pyctrl.neighborhood.interface import measurement_names
from pyctrl.neighborhood.scenario import Scenario, column_names
from pyctrl.simulate import Result

N = 3
STEPS = 120  # two hours of 60 s rows


def build(**columns):
    t = np.arange(STEPS + 1) * 60.0
    names = measurement_names(N) + [k for k in columns if k not in measurement_names(N)]
    data = np.zeros((len(t), len(names)))
    data[:, 0] = t
    for k, v in columns.items():
        data[:, names.index(k)] = v
    return Result(names, data)


def scenario(pv_avail=0.0, dhw=None, t_set=20.0):
    t = np.arange(STEPS) * 60.0
    names = column_names(N)
    data = np.zeros((STEPS, len(names)))
    data[:, 0] = t
    for k in range(1, N + 1):
        data[:, names.index(f"P_pv_avail[{k}]")] = pv_avail
        data[:, names.index(f"T_set[{k}]")] = t_set
    if dhw is not None:
        for k, flow in dhw.items():
            data[:, names.index(f"dhw[{k}]")] = flow
    return Scenario({"n_dwellings": N}, names, data)


def test_energies_of_constant_powers():
    cols = {f"P_hp[{k}]": 1200.0 for k in range(1, N + 1)}
    cols.update({f"P_load[{k}]": 300.0 for k in range(1, N + 1)})
    cols.update({f"P_pv[{k}]": 1000.0 for k in range(1, N + 1)})
    cols.update({f"pv_on[{k}]": 1.0 for k in range(1, N + 1)})
    cols.update({f"V[{k}]": 230.0 + k for k in range(1, N + 1)})
    cols.update({f"T_top[{k}]": 55.0 for k in range(1, N + 1)})
    cols["P_loss"] = 50.0
    m = metrics.compute(build(**cols), scenario(pv_avail=1500.0), wall_s=1.5)
    hours = STEPS * 60 / 3600
    assert m["hp_kwh"] == pytest.approx(N * 1.2 * hours)
    assert m["household_kwh"] == pytest.approx(N * 0.3 * hours)
    assert m["consumption_kwh"] == pytest.approx(N * 1.5 * hours)
    assert m["pv_produced_kwh"] == pytest.approx(N * 1.0 * hours)
    assert m["pv_curtailed_kwh"] == pytest.approx(N * 0.5 * hours)
    assert m["ohmic_loss_kwh"] == pytest.approx(0.05 * hours)
    assert m["self_consumption"] == pytest.approx(1.0)  # use 1.5 kW > production 1 kW
    assert m["max_voltage_v"] == 233.0 and m["min_voltage_v"] == 231.0
    assert m["inverter_trips"] == 0 and m["dhw_cold_draws"] == 0 and m["wall_s"] == 1.5
    assert m["zone_deficit_kh"] is None  # no zone temperature in this result


def test_self_consumption_when_production_exceeds_use():
    cols = {f"P_pv[{k}]": 3000.0 for k in range(1, N + 1)}
    cols.update({f"P_load[{k}]": 500.0 for k in range(1, N + 1)})
    cols.update({f"T_top[{k}]": 55.0 for k in range(1, N + 1)})
    m = metrics.compute(build(**cols), scenario(pv_avail=3000.0))
    assert m["self_consumption"] == pytest.approx(500.0 / 3000.0)
    assert m["pv_curtailed_kwh"] == pytest.approx(0.0)


def test_no_pv_no_curtailment_and_no_self_consumption():
    cols = {f"T_top[{k}]": 55.0 for k in range(1, N + 1)}
    cols.update({f"P_load[{k}]": 400.0 for k in range(1, N + 1)})
    m = metrics.compute(build(**cols), scenario(pv_avail=0.0))
    assert m["pv_produced_kwh"] == 0 and m["pv_curtailed_kwh"] == 0
    assert m["self_consumption"] is None


def test_trips_counted_on_disconnections():
    on = np.ones(STEPS + 1)
    on[10:15] = 0      # one trip of 300 s
    on[50:55] = 0      # a second
    off_at_start = np.ones(STEPS + 1)
    off_at_start[:5] = 0  # a reconnection is not a trip
    cols = {"pv_on[1]": on, "pv_on[2]": off_at_start, "pv_on[3]": 1.0}
    cols.update({f"T_top[{k}]": 55.0 for k in range(1, N + 1)})
    assert metrics.compute(build(**cols))["inverter_trips"] == 2


def test_cold_draws_and_zone_deficit():
    top = np.full(STEPS + 1, 55.0)
    top[60:] = 40.0   # the tank of dwelling 1 is cold in the second hour
    flow1 = np.zeros(STEPS)
    flow1[[5, 6, 7]] = 8.0      # a shower while hot
    flow1[[70, 71]] = 6.0       # a cold draw
    flow1[[90]] = 1.0           # another cold draw
    flow2 = np.zeros(STEPS)
    flow2[[80]] = 1.0           # dwelling 2 hot all along
    cols = {"T_top[1]": top, "T_top[2]": 55.0, "T_top[3]": 55.0}
    zone = np.full(STEPS + 1, 20.0)
    zone[:30] = 19.0            # 1 K below 20 for 30 min in dwelling 1
    cols.update({"T_zone[1]": zone, "T_zone[2]": 21.0, "T_zone[3]": 20.0})
    m = metrics.compute(build(**cols), scenario(dhw={1: flow1, 2: flow2}))
    assert m["dhw_cold_draws"] == 2
    assert m["zone_deficit_kh"] == pytest.approx(0.5)


def test_cumulative_plant_outputs_are_preferred():
    cols = {f"T_top[{k}]": 55.0 for k in range(1, N + 1)}
    cols.update({f"P_hp[{k}]": 1000.0 for k in range(1, N + 1)})
    cols["E_hp"] = np.linspace(0.0, 7.2e6, STEPS + 1)  # 2 kWh in the plant's exact integral
    assert metrics.compute(build(**cols))["hp_kwh"] == pytest.approx(2.0)


def _window_result():
    """Two hours of rows; the second hour is the window.  Running totals grow at known rates,
    the voltage peaks in the first hour (the warm-up), stored heat is known at each row."""
    t = np.arange(STEPS + 1) * 60.0
    hour = t / 3600.0
    cols = {f"V[{k}]": np.where(t < 1800, 250.0, 235.0) + k for k in range(1, N + 1)}
    cols.update({f"T_top[{k}]": 55.0 for k in range(1, N + 1)})
    cols["hp_kwh"] = 2.0 * hour              # 2 kW of heat-pump electricity
    cols["household_kwh"] = 1.0 * hour
    cols["consumption_kwh"] = 3.0 * hour
    cols["max_voltage_v"] = np.maximum.accumulate(cols["V[3]"])  # the plant's running maximum
    cols["V_max"] = cols["V[3]"]
    cols["tank_heat_kwh"] = 4.0 * hour       # heat pump: 4 kW into the tanks, 2 kW into floors
    cols["fh_heat_kwh"] = 2.0 * hour
    cols["zone_gain_kwh"] = 1.0 * hour
    cols["draw_kwh"] = 5.0 * hour
    cols["zone_loss_kwh"] = 3.0 * hour
    # in 7 kW, out 8 kW: the stored heat falls by 1 kWh per hour, shared by tanks and zones
    cols["tank_energy_kwh"] = 100.0 - 0.25 * hour
    cols["zone_energy_kwh"] = 500.0 - 0.75 * hour
    return build(**cols)


def test_window_counts_only_its_rows_and_closes_the_energy_account():
    r = _window_result()
    m = metrics.compute(r, None, window_start=3600.0, c_slab=None)
    assert m["window_start_s"] == 3600.0 and m["simulated_s"] == 3600.0
    assert m["hp_kwh"] == pytest.approx(2.0) and m["consumption_kwh"] == pytest.approx(3.0)
    # the running maximum was set in the warm-up: the window's own peak is from its rows
    assert m["max_voltage_v"] == pytest.approx(238.0)
    assert m["stored_heat_start_kwh"]["total"] == pytest.approx(600.0 - 1.0)
    assert m["stored_heat_end_kwh"]["tanks"] == pytest.approx(100.0 - 0.5)
    assert m["stored_heat_change_kwh"] == pytest.approx(-1.0)
    assert m["heat_in_kwh"] == pytest.approx(7.0) and m["heat_out_kwh"] == pytest.approx(8.0)
    assert abs(m["energy_account_residual_kwh"]) < 1e-9
    assert m["cop_mean"] == pytest.approx(6.0 / 2.0)
    whole = metrics.compute(r, None)
    assert whole["max_voltage_v"] == pytest.approx(253.0) and whole["hp_kwh"] == pytest.approx(4.0)
    assert whole["stored_heat_change_kwh"] == pytest.approx(-2.0)


def test_window_after_the_last_row_is_an_error():
    with pytest.raises(ValueError, match="after the result's last row"):
        metrics.compute(_window_result(), None, window_start=1e9)


def test_no_account_outputs_leave_the_keys_empty():
    m = metrics.compute(build(), None)
    assert m["stored_heat_change_kwh"] is None and m["cop_mean"] is None


def test_corrected_use_pays_borrowed_heat_back_at_the_runs_cop():
    from pyctrl.neighborhood.sweep import add_coordinates, corrected_consumption

    ref = {"reference": True, "status": "ok", "period": "p", "consumption_kwh": 100.0, "pv_curtailed_kwh": 2.0,
           "ohmic_loss_kwh": 1.0, "stored_heat_change_kwh": -10.0, "cop_mean": 3.0}
    run = dict(ref, reference=False, consumption_kwh=99.0, stored_heat_change_kwh=-16.0, cop_mean=2.0)
    # it ends 6 kWh_th lower than the reference did: 6 / 2 = 3 kWh_el more
    assert corrected_consumption(run, ref) == pytest.approx(102.0)
    assert corrected_consumption(ref, ref) == pytest.approx(100.0)
    rows = add_coordinates([ref, run, dict(run, cop_mean=None)])
    # without cop_dhw and cop_floor x is corrected at the single mean COP (issue 19: x_basis
    # names which correction, "corrected per mode" where the run has both)
    assert rows[0]["x"] == pytest.approx(0.0) and rows[0]["x_basis"] == "corrected at the mean COP"
    assert rows[1]["x"] == pytest.approx(0.02) and rows[1]["x_uncorrected"] == pytest.approx(-0.01)
    assert rows[2]["x_basis"] == "uncorrected" and rows[2]["x"] == pytest.approx(-0.01)
