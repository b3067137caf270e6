# SPDX-License-Identifier: BSD-3-Clause
"""Metrics of a neighbourhood run, from the plant's outputs (the keys scripts rely on).

All energies are in kWh over the simulated interval, summed over the dwellings.  Time
integrals of sampled quantities use the rows of the result as a zero-order hold: the value
of row i holds until row i + 1 (the harness writes a row at every controller sample, i.e.
every 60 s, where the scenario's profiles are constant too).  Where the plant provides a
cumulative output (an exact CVODE integral, see :data:`CUMULATIVE`), it is preferred.

Keys
----
hp_kwh            sum_k int P_hp[k] dt, heat-pump electricity.
household_kwh     sum_k int P_load[k] dt, appliances and lighting.
consumption_kwh   hp_kwh + household_kwh.
pv_available_kwh  sum_k int P_pv_avail[k] dt, what the inverters would inject if never tripped
                  (the plant's P_pv_avail[k] column, else the scenario's profiles).
pv_produced_kwh   sum_k int P_pv[k] dt, what the inverters injected.
pv_curtailed_kwh  pv_available_kwh - pv_produced_kwh: PV energy lost while inverters were off.
ohmic_loss_kwh    int P_loss dt, the feeder's branch losses sum |I|^2 R_loop (column P_loss, W);
                  None when the result has no such column.
self_consumption  int min(sum_k P_pv[k], sum_k (P_hp[k] + P_load[k])) dt / pv_produced_kwh:
                  the share of the PV energy used inside the neighbourhood at the instant it was
                  produced (feeder losses not counted); None without PV production.
dhw_cold_draws    number of draws delivered below 45 degC.  A draw is a run of consecutive
                  60 s steps of the scenario with a tap flow dhw[k] > 0 in one dwelling; it is
                  cold when the delivered temperature (T_tap[k] if the plant reports it, else
                  the tank top T_top[k], which feeds the mixing valve) is below 45 degC at any
                  of its steps.
zone_deficit_kh   sum_k int max(T_set[k] - T_zone[k], 0) dt / 3600 s, in K*h, with T_set the
                  scenario's set-point; None when the result has no zone temperature.
max_voltage_v     largest V[k] over all dwellings and rows (min_voltage_v: the smallest).
inverter_trips    number of disconnections: 1 -> 0 transitions of pv_on[k] between rows,
                  summed over dwellings (with rows every 60 s each 300 s trip is seen).
wall_s            wall-clock time of the simulation (given by the caller).

The neighbourhood plant reports most of these itself as running totals
(:data:`PLANT_TOTALS`): energies integrated by the solver, cold draws and trips counted
and the maximum voltage tracked at every operating point, not only at the rows.  Those
replace the estimates above when present; the estimates remain for results without them.
"""
import numpy as np

#: Cumulative plant outputs (J, from the start) preferred over integrating samples.
CUMULATIVE = {"hp_kwh": "E_hp", "household_kwh": "E_load", "pv_produced_kwh": "E_pv",
              "pv_available_kwh": "E_pv_avail", "ohmic_loss_kwh": "E_loss"}
#: Metric keys the neighbourhood plant reports itself as running totals (outputs of the
#: same name); when present they replace the estimates from the sampled rows.
PLANT_TOTALS = ("hp_kwh", "household_kwh", "consumption_kwh", "pv_produced_kwh", "pv_curtailed_kwh",
                "ohmic_loss_kwh", "dhw_cold_draws", "zone_deficit_kh", "max_voltage_v", "inverter_trips")
T_DELIVERY = 45.0
ZONE_COLUMNS = ("T_zone", "T_air", "T_a")


def _n_dwellings(result):
    k = 0
    while f"T_top[{k + 1}]" in result:
        k += 1
    if k == 0:
        raise KeyError("the result has no T_top[1] column: not a neighbourhood run")
    return k


def _block(result, name, n):
    return np.column_stack([result[f"{name}[{k}]"] for k in range(1, n + 1)])


def _dt(t):
    dt = np.diff(t)
    return np.append(dt, 0.0)  # the last row holds for no time


def _cumulative(result, key):
    col = CUMULATIVE.get(key)
    if col and col in result:
        c = result[col]
        return float((c[-1] - c[0]) / 3.6e6)
    return None


def _scenario_on_rows(scenario, quantity, t):
    """The scenario's per-dwelling profile (ZOH) at the result's row times: (rows, n)."""
    times = scenario["time"]
    idx = np.clip(np.searchsorted(times, t + 1e-6, side="right") - 1, 0, len(times) - 1)
    return scenario.block(quantity)[idx]


def _cold_draws(flow, t_steps, deliver_t, rows_t):
    """Count runs of flow > 0 per column where the delivered temperature dips below 45 degC."""
    idx = np.clip(np.searchsorted(rows_t, t_steps + 1e-6, side="right") - 1, 0, len(rows_t) - 1)
    temp = deliver_t[idx]                        # (steps, n), ZOH of the plant's samples
    drawing = flow > 0
    cold = drawing & (temp < T_DELIVERY)
    count = 0
    for k in range(flow.shape[1]):
        d = drawing[:, k]
        if not d.any():
            continue
        starts = np.flatnonzero(d & ~np.concatenate(([False], d[:-1])))
        run_id = np.cumsum(d & ~np.concatenate(([False], d[:-1]))) - 1
        hit = np.zeros(len(starts), bool)
        np.logical_or.at(hit, run_id[cold[:, k]], True)
        count += int(hit.sum())
    return count


def compute(result, scenario=None, wall_s=None):
    """Metrics dict of a neighbourhood result (a pyctrl.simulate Result or anything with
    ``names``, ``in`` and ``[name]``); ``scenario``: the :class:`~.scenario.Scenario` it ran,
    needed for PV availability, draws and set-points when the plant does not report them."""
    n = _n_dwellings(result)
    t = np.asarray(result["time"], float)
    dt = _dt(t)

    def integral_kwh(name):
        return float(np.sum(_block(result, name, n) * dt[:, None]) / 3.6e6)

    def energy(key, name):
        c = _cumulative(result, key)
        return c if c is not None else integral_kwh(name)

    out = {}
    out["hp_kwh"] = energy("hp_kwh", "P_hp")
    out["household_kwh"] = energy("household_kwh", "P_load")
    out["consumption_kwh"] = out["hp_kwh"] + out["household_kwh"]
    out["pv_produced_kwh"] = energy("pv_produced_kwh", "P_pv")
    avail = _cumulative(result, "pv_available_kwh")
    if avail is None:
        if "P_pv_avail[1]" in result:
            avail = integral_kwh("P_pv_avail")
        elif scenario is not None:
            avail = float(np.sum(_scenario_on_rows(scenario, "P_pv_avail", t) * dt[:, None]) / 3.6e6)
    out["pv_available_kwh"] = avail
    out["pv_curtailed_kwh"] = None if avail is None else avail - out["pv_produced_kwh"]
    loss = _cumulative(result, "ohmic_loss_kwh")
    if loss is None and "P_loss" in result:
        loss = float(np.sum(result["P_loss"] * dt) / 3.6e6)
    out["ohmic_loss_kwh"] = loss

    pv = _block(result, "P_pv", n).sum(axis=1)
    use = _block(result, "P_hp", n).sum(axis=1) + _block(result, "P_load", n).sum(axis=1)
    produced = float(np.sum(pv * dt))
    out["self_consumption"] = float(np.sum(np.minimum(pv, use) * dt) / produced) if produced > 0 else None

    if scenario is not None:
        deliver = _block(result, "T_tap" if "T_tap[1]" in result else "T_top", n)
        out["dhw_cold_draws"] = _cold_draws(scenario.block("dhw"), scenario["time"], deliver, t)
    else:
        out["dhw_cold_draws"] = None
    zone = next((z for z in ZONE_COLUMNS if f"{z}[1]" in result), None)
    if zone is not None and scenario is not None:
        deficit = np.maximum(_scenario_on_rows(scenario, "T_set", t) - _block(result, zone, n), 0.0)
        out["zone_deficit_kh"] = float(np.sum(deficit * dt[:, None]) / 3600.0)
    else:
        out["zone_deficit_kh"] = None
    v = _block(result, "V", n)
    out["max_voltage_v"] = float(np.max(v))
    out["min_voltage_v"] = float(np.min(v))
    on = _block(result, "pv_on", n) > 0.5
    out["inverter_trips"] = int(np.sum(on[:-1] & ~on[1:]))
    # The plant's own running totals are exact (integrated by CVODE or summed
    # at every discrete instant, not only at the rows): use them where it
    # reports them.  Each is a total "since the start", so last - first.
    for key in PLANT_TOTALS:
        if key in result:
            c = np.asarray(result[key], float)
            if key == "max_voltage_v":
                out[key] = float(np.max(c))
            elif key in ("dhw_cold_draws", "inverter_trips"):
                out[key] = int(round(c[-1] - c[0]))
            else:
                out[key] = float(c[-1] - c[0])
    if "pv_curtailed_kwh" in result and "pv_produced_kwh" in result:
        out["pv_available_kwh"] = out["pv_produced_kwh"] + out["pv_curtailed_kwh"]
    out["wall_s"] = None if wall_s is None else float(wall_s)
    out["n_dwellings"] = n
    out["simulated_s"] = float(t[-1] - t[0]) if len(t) else 0.0
    return out


__all__ = ["compute", "CUMULATIVE"]
