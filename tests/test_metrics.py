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
