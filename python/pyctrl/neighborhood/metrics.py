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
dhw_unmet_kwh     the DHW energy the taps asked for and did not get at 45 degC, in kWh: for every
                  60 s step of the scenario with a tap flow dhw[k] > 0 (l/min, asked at 45 degC
                  from the mixing valve), rho c_p dhw[k] / 60000 x max(0, 45 degC - T_del) x the
                  step, summed over steps and dwellings; T_del is the delivered temperature of
                  dhw_cold_draws (T_tap[k], else the tank top T_top[k], the plant's row at or
                  before the step, held), rho and c_p the plant's (:data:`RHO_WATER`,
                  :data:`CP_WATER`).  A draw's count says only that it was cold; this says by
                  how much and for how long, so two strategies with the same count compare.
                  None without the scenario's draws or a delivered temperature (a long run).
zone_deficit_kh   sum_k int max(T_set[k] - T_zone[k], 0) dt / 3600 s, in K*h, with T_set the
                  scenario's set-point; None when the result has no zone temperature.
max_voltage_v     largest V[k] over all dwellings and rows (min_voltage_v: the smallest).
inverter_trips    number of disconnections: 1 -> 0 transitions of pv_on[k] between rows,
                  summed over dwellings (with rows every 60 s each 300 s trip is seen).
wall_s            wall-clock time of the simulation (given by the caller).

hp_heat_kwh       heat the heat pumps delivered to the tanks and the floor heating
                  (hp_heat_dhw_kwh + hp_heat_floor_kwh: the plant's tank_heat_kwh and fh_heat_kwh).
cop_mean          hp_heat_kwh / hp_kwh: the heat the heat pumps delivered per kWh of
                  their electricity over the window (the run's mean COP); None without both.
hp_dhw_kwh / hp_floor_kwh
                  the heat-pump electricity per mode: sum_k int P_hp[k] dt over the rows whose
                  dhw_cmd[k] >= 0.5 (the heat pump charges the tank) / the others (it serves the
                  floor heating).  The plant holds its operating point and the command over each
                  60 s sample, so the rows' zero-order hold is its own integral; None without the
                  per-dwelling P_hp and dhw_cmd columns, or when the two do not add up to hp_kwh
                  within :data:`MODE_SPLIT_TOLERANCE` (rows coarser than the samples).
cop_dhw / cop_floor
                  heat per kWh of electricity in each mode over the window: the plant's
                  tank_heat_kwh / hp_dhw_kwh and fh_heat_kwh / hp_floor_kwh; None when that mode's
                  electricity is not known or 0.  The DHW mode condenses at 50-60 degC and the
                  floor heating at 35 degC, so the two differ by about 1.5 (2.4 against 3.8 in
                  winter): the mean COP prices heat stored in a tank too cheaply and heat in a
                  slab too dearly.
stored_heat_change_tanks_kwh / stored_heat_change_zones_kwh
                  the parts of stored_heat_change_kwh in the tanks and in the zones with their
                  slabs (end - start); the stored-heat correction prices each at its mode's COP.
n_dwellings, simulated_s, window_start_s

**The window.**  ``compute(..., window_start=T)`` covers only the rows from T on (a run's
evaluation window after its warm-up): running totals count from T, rates are integrated from
T.  The highest voltage is exact when it was reached inside the window (the plant's running
maximum rose there); otherwise it is the largest sampled voltage of the window's rows.

**Energy account** (from the plant's outputs; all kWh_th, summed over the dwellings):

stored_heat_start_kwh / stored_heat_end_kwh
                  {"tanks", "zones", "slabs", "total"} at the window's first and last row:
                  tanks above the cold water (tank_energy_kwh), zones air and building mass
                  above 0 degC (zone_energy_kwh minus the slabs), slabs C_slab x T_slab[k].
stored_heat_change_kwh   total end - start (dU; > 0: the window ends with more heat stored).
heat_in_kwh       heat into the stored heat over the window: heat pump to tanks and to floor
                  heating, plus the zones' solar and internal gains.
heat_out_kwh      heat leaving it: drawn at the taps (above cold water) and lost to outdoors.
                  The tanks' losses stay inside (they warm the zones).
energy_account_residual_kwh   heat_in - heat_out - stored_heat_change: what the account does
                  not explain (the integration error; :data:`ACCOUNT_TOLERANCE` bounds it).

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
#: Plant outputs of the energy account (running totals and stored heat, kWh).
ACCOUNT_OUTPUTS = ("tank_heat_kwh", "fh_heat_kwh", "zone_gain_kwh", "draw_kwh", "zone_loss_kwh",
                   "tank_energy_kwh", "zone_energy_kwh")
#: What a long run keeps of the plant's result (pyctrl.simulate(columns=...)): every metric
#: above comes from these, at the same values as from the full table, but for
#: :data:`FULL_TABLE_ONLY`; the rows' per-dwelling detail (T_top[k], V[k], P_hp[k]...) is not
#: there for plots.
LONG_RUN_COLUMNS = ("time", "T_out") + PLANT_TOTALS + ACCOUNT_OUTPUTS + (
    "slab_energy_kwh", "V_max", "V_min", "P_pv_sum", "P_use_sum", "P_loss", "P_head", "import_kwh", "export_kwh",
    "self_consumption_head", "dhw_unmet_kwh")
#: The metrics a long run cannot give (None there): the electricity per heat-pump mode needs the
#: rows' P_hp[k] and dhw_cmd[k], which the plant has no running total of, and the per-mode COPs
#: follow from it.  x then uses the mean COP (x_basis "corrected at the mean COP").
FULL_TABLE_ONLY = ("hp_dhw_kwh", "hp_floor_kwh", "cop_dhw", "cop_floor")
#: |residual| of the energy account allowed, as a share of heat_in (plus 0.01 kWh): CVODE's
#: relative tolerance (1e-6 per step) accumulates over the steps of a window.
ACCOUNT_TOLERANCE = 1e-3
#: Heat capacity of a floor-heating slab (J/K) when the caller does not give the plant's
#: parameter (C_slab of ``pyctrl-sim neighborhood --describe``).
_C_SLAB_PARAM = "C_slab"
#: Plant totals that make the scenario unnecessary: with them in a result, every metric that
#: would be estimated from the scenario's profiles is the plant's own.  No plant reports
#: dhw_unmet_kwh (yet), so a run reads its scenario's draws for it (a result that has it as a
#: running total, as the draws' count is, would make them unnecessary again).
SCENARIO_FREE = ("pv_curtailed_kwh", "pv_produced_kwh", "dhw_cold_draws", "zone_deficit_kh", "dhw_unmet_kwh")
T_DELIVERY = 45.0
#: Water's density (kg/m3) and heat capacity (J/(kg K)): the plant's (NBH_RHO_WATER, NBH_CP_WATER).
RHO_WATER = 1000.0
CP_WATER = 4180.0
#: |hp_dhw_kwh + hp_floor_kwh - hp_kwh| allowed, as a share of hp_kwh (plus 1e-6 kWh): the
#: rows' hold integrates the plant's held power exactly (1e-11 measured), so a larger gap
#: means the rows do not carry every sample and the split is not trusted.
MODE_SPLIT_TOLERANCE = 1e-6
ZONE_COLUMNS = ("T_zone", "T_air", "T_a")


def _n_dwellings(result):
    k = 0
    while f"T_top[{k + 1}]" in result:
        k += 1
    if k == 0:
        raise KeyError("the result has no T_top[1] column (a long run that kept only the sums needs "
                       "n_dwellings=...): not a neighbourhood run")
    return k


def _has_block(result, name, n):
    return f"{name}[1]" in result and f"{name}[{n}]" in result


def _summed(result, name, n, total):
    """Per row, the sum over the dwellings of ``name`` (its per-dwelling columns), else the
    plant's own sum ``total`` (what a long run keeps); None with neither."""
    if _has_block(result, name, n):
        return _block(result, name, n).sum(axis=1)
    return np.asarray(result[total], float) if total in result else None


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


def _unmet_dhw_kwh(flow, t_steps, deliver_t, rows_t, t_end):
    """Energy (kWh) the draws lacked at 45 degC (module docstring, dhw_unmet_kwh): the same
    draws (scenario steps with flow > 0, l/min) and the same held delivered temperature as
    :func:`_cold_draws`, each step weighted by its length up to the result's last row."""
    t_steps = np.asarray(t_steps, float)
    if len(t_steps) == 0:
        return 0.0
    idx = np.clip(np.searchsorted(rows_t, t_steps + 1e-6, side="right") - 1, 0, len(rows_t) - 1)
    temp = deliver_t[idx]
    step = float(np.median(np.diff(t_steps))) if len(t_steps) > 1 else 0.0
    ends = np.minimum(np.append(t_steps[1:], t_steps[-1] + step), t_end)
    length = np.clip(ends - t_steps, 0.0, None)  # the steps after the window's last row count 0
    watts = RHO_WATER * CP_WATER * np.asarray(flow, float) / 60000.0 * np.maximum(T_DELIVERY - temp, 0.0)
    watts = np.where(np.asarray(flow) > 0, watts, 0.0)
    return float(np.sum(watts * length[:, None]) / 3.6e6)


def _mode_split(result, n, dt, hp_kwh):
    """(hp_dhw_kwh, hp_floor_kwh) from the rows' P_hp[k] and dhw_cmd[k], or (None, None)
    (module docstring)."""
    if not (_has_block(result, "P_hp", n) and _has_block(result, "dhw_cmd", n)) or hp_kwh is None:
        return None, None
    p = _block(result, "P_hp", n)
    dhw = _block(result, "dhw_cmd", n) >= 0.5  # the plant's own mode_of(): u >= 0.5 charges the tank
    e_dhw = float(np.sum(np.where(dhw, p, 0.0) * dt[:, None]) / 3.6e6)
    e_floor = float(np.sum(np.where(dhw, 0.0, p) * dt[:, None]) / 3.6e6)
    if abs(e_dhw + e_floor - hp_kwh) > MODE_SPLIT_TOLERANCE * abs(hp_kwh) + 1e-6:
        return None, None
    return e_dhw, e_floor


def window_rows(t, window_start):
    """The slice of rows of times ``t`` from ``window_start`` on (all rows when None)."""
    if window_start is None:
        return slice(0, len(t))
    i0 = int(np.searchsorted(np.asarray(t, float), float(window_start) - 1e-6, side="left"))
    if i0 >= len(t):
        raise ValueError(f"the window starts at t={window_start:.17g} s, after the result's last row")
    return slice(i0, len(t))


class _RowsView:
    """The rows ``rows`` of a result, with the same ``names``/``in``/``[name]`` access."""

    def __init__(self, result, rows):
        self._result, self._rows = result, rows
        self.names = result.names

    def __contains__(self, name):
        return name in self._result

    def __getitem__(self, name):
        return np.asarray(self._result[name])[self._rows]


class _ScenarioView:
    """A scenario's steps from ``t0`` on (its ``block`` and ``[name]``), for the window's draws."""

    def __init__(self, scenario, t0):
        times = np.asarray(scenario["time"], float)
        self._scenario = scenario
        self._rows = slice(int(np.searchsorted(times, float(t0) - 1e-6, side="left")), len(times))
        self.meta = scenario.meta

    def __getitem__(self, name):
        return self._scenario[name][self._rows]

    def block(self, quantity):
        return self._scenario.block(quantity)[self._rows]


_c_slab_cache = []


def _c_slab():
    """The plant's slab heat capacity (J/K), from its description; None if unavailable."""
    if not _c_slab_cache:
        try:
            from ..simulate import describe

            v = next(x for x in describe("neighborhood")["variables"] if x["name"] == _C_SLAB_PARAM)
            _c_slab_cache.append(float(v["start"]))
        except Exception:  # no library: the split is not available, the totals still are
            _c_slab_cache.append(None)
    return _c_slab_cache[0]


def energy_account(result, n, c_slab=None):
    """The energy-account keys (module docstring) of ``result``'s rows, or {} when the result
    lacks the plant's account outputs (:data:`ACCOUNT_OUTPUTS`)."""
    if not all(k in result for k in ACCOUNT_OUTPUTS):
        return {}
    col = {k: np.asarray(result[k], float) for k in ACCOUNT_OUTPUTS}

    def stored(i):
        tanks = float(col["tank_energy_kwh"][i])
        zone_all = float(col["zone_energy_kwh"][i])
        slabs = None
        if "slab_energy_kwh" in result and f"T_slab[{n}]" not in result:
            slabs = float(result["slab_energy_kwh"][i])  # a long run keeps the plant's sum only
        elif c_slab is not None and f"T_slab[{n}]" in result:
            # The plant counts the slabs' heat above 0 degC in zone_energy_kwh.
            slabs = float(sum(result[f"T_slab[{k}]"][i] for k in range(1, n + 1)) * c_slab / 3.6e6)
        zones = zone_all if slabs is None else zone_all - slabs
        return {"tanks": tanks, "zones": zones, "slabs": slabs, "total": tanks + zone_all}

    def change(k):
        return float(col[k][-1] - col[k][0])

    start, end = stored(0), stored(-1)
    heat_in = change("tank_heat_kwh") + change("fh_heat_kwh") + change("zone_gain_kwh")
    heat_out = change("draw_kwh") + change("zone_loss_kwh")
    du = end["total"] - start["total"]
    return {"stored_heat_start_kwh": start, "stored_heat_end_kwh": end, "stored_heat_change_kwh": du,
            "heat_in_kwh": heat_in, "heat_out_kwh": heat_out,
            "energy_account_residual_kwh": heat_in - heat_out - du,
            "hp_heat_kwh": change("tank_heat_kwh") + change("fh_heat_kwh"),
            "hp_heat_dhw_kwh": change("tank_heat_kwh"), "hp_heat_floor_kwh": change("fh_heat_kwh")}


def compute(result, scenario=None, wall_s=None, window_start=None, c_slab=None, n_dwellings=None):
    """Metrics dict of a neighbourhood result (a pyctrl.simulate Result or anything with
    ``names``, ``in`` and ``[name]``); ``scenario``: the :class:`~.scenario.Scenario` it ran,
    needed for PV availability, draws and set-points when the plant does not report them.
    ``window_start`` (s): count only the rows from there on (the evaluation window after a
    warm-up).  ``c_slab`` (J/K): the slabs' heat capacity for the stored-heat split (default:
    the plant's parameter).  ``n_dwellings``: needed when the result has no per-dwelling
    columns (a long run keeps the plant's sums and totals only, see :data:`LONG_RUN_COLUMNS`)."""
    rows = window_rows(result["time"], window_start)
    warm = rows.start > 0
    if warm:
        result = _RowsView(result, rows)
        if scenario is not None:
            scenario = _ScenarioView(scenario, window_start)
    n = _n_dwellings(result) if n_dwellings is None else int(n_dwellings)
    t = np.asarray(result["time"], float)
    dt = _dt(t)

    def integral_kwh(name):
        return float(np.sum(_block(result, name, n) * dt[:, None]) / 3.6e6)

    def energy(key, name):
        c = _cumulative(result, key)
        if c is None and not _has_block(result, name, n):
            return None  # the plant's running total (PLANT_TOTALS) fills it in below
        return c if c is not None else integral_kwh(name)

    out = {}
    out["hp_kwh"] = energy("hp_kwh", "P_hp")
    out["household_kwh"] = energy("household_kwh", "P_load")
    out["consumption_kwh"] = (None if out["hp_kwh"] is None or out["household_kwh"] is None
                              else out["hp_kwh"] + out["household_kwh"])
    out["pv_produced_kwh"] = energy("pv_produced_kwh", "P_pv")
    avail = _cumulative(result, "pv_available_kwh")
    if avail is None:
        if "P_pv_avail[1]" in result:
            avail = integral_kwh("P_pv_avail")
        elif scenario is not None:
            avail = float(np.sum(_scenario_on_rows(scenario, "P_pv_avail", t) * dt[:, None]) / 3.6e6)
    out["pv_available_kwh"] = avail
    out["pv_curtailed_kwh"] = None if avail is None or out["pv_produced_kwh"] is None \
        else avail - out["pv_produced_kwh"]
    loss = _cumulative(result, "ohmic_loss_kwh")
    if loss is None and "P_loss" in result:
        loss = float(np.sum(result["P_loss"] * dt) / 3.6e6)
    out["ohmic_loss_kwh"] = loss

    pv = _summed(result, "P_pv", n, "P_pv_sum")
    if _has_block(result, "P_hp", n) and _has_block(result, "P_load", n):
        use = _block(result, "P_hp", n).sum(axis=1) + _block(result, "P_load", n).sum(axis=1)
    else:
        use = np.asarray(result["P_use_sum"], float) if "P_use_sum" in result else None
    produced = float(np.sum(pv * dt)) if pv is not None else 0.0
    out["self_consumption"] = (float(np.sum(np.minimum(pv, use) * dt) / produced)
                               if produced > 0 and use is not None else None)

    if scenario is not None and (_has_block(result, "T_tap", n) or _has_block(result, "T_top", n)):
        deliver = _block(result, "T_tap" if "T_tap[1]" in result else "T_top", n)
        out["dhw_cold_draws"] = _cold_draws(scenario.block("dhw"), scenario["time"], deliver, t)
        out["dhw_unmet_kwh"] = _unmet_dhw_kwh(scenario.block("dhw"), scenario["time"], deliver, t,
                                              float(t[-1]) if len(t) else 0.0)
    else:
        out["dhw_cold_draws"] = None
        out["dhw_unmet_kwh"] = None
    zone = next((z for z in ZONE_COLUMNS if f"{z}[1]" in result), None)
    if zone is not None and scenario is not None:
        deficit = np.maximum(_scenario_on_rows(scenario, "T_set", t) - _block(result, zone, n), 0.0)
        out["zone_deficit_kh"] = float(np.sum(deficit * dt[:, None]) / 3600.0)
    else:
        out["zone_deficit_kh"] = None
    if _has_block(result, "V", n):
        v = _block(result, "V", n)
        out["max_voltage_v"] = float(np.max(v))
        out["min_voltage_v"] = float(np.min(v))
    else:  # a long run: the plant's extremes over the dwellings at each row
        v = np.asarray(result["V_max"], float)
        out["max_voltage_v"] = float(np.max(v))
        out["min_voltage_v"] = float(np.min(result["V_min"])) if "V_min" in result else None
    if _has_block(result, "pv_on", n):
        on = _block(result, "pv_on", n) > 0.5
        out["inverter_trips"] = int(np.sum(on[:-1] & ~on[1:]))
    else:
        out["inverter_trips"] = None  # the plant's count (PLANT_TOTALS) fills it in below
    # The plant's own running totals are exact (integrated by CVODE or summed
    # at every discrete instant, not only at the rows): use them where it
    # reports them.  Each is a total "since the start", so last - first.
    for key in PLANT_TOTALS:
        if key in result:
            c = np.asarray(result[key], float)
            if key == "max_voltage_v":
                if warm and not c[-1] > c[0]:
                    # The running maximum was set in the warm-up: the window's own is the
                    # largest voltage of its rows (the plant's V_max, else every V[k]).
                    vmax = np.asarray(result["V_max"], float) if "V_max" in result else v
                    out[key] = float(max(np.max(vmax), np.max(v)))
                else:
                    out[key] = float(np.max(c))
            elif key in ("dhw_cold_draws", "inverter_trips"):
                out[key] = int(round(c[-1] - c[0]))
            else:
                out[key] = float(c[-1] - c[0])
    if "dhw_unmet_kwh" in result:  # a plant's own running total (SCENARIO_FREE), preferred
        c = np.asarray(result["dhw_unmet_kwh"], float)
        out["dhw_unmet_kwh"] = float(c[-1] - c[0])
    if "pv_curtailed_kwh" in result and "pv_produced_kwh" in result:
        out["pv_available_kwh"] = out["pv_produced_kwh"] + out["pv_curtailed_kwh"]
    out["wall_s"] = None if wall_s is None else float(wall_s)
    out["n_dwellings"] = n
    out["simulated_s"] = float(t[-1] - t[0]) if len(t) else 0.0
    out["window_start_s"] = float(t[0]) if len(t) else None
    account = energy_account(result, n, _c_slab() if c_slab is None else c_slab)
    # Present (None) without the plant's account outputs too, so every run has the keys.
    out.update(dict.fromkeys(("stored_heat_start_kwh", "stored_heat_end_kwh", "stored_heat_change_kwh",
                              "heat_in_kwh", "heat_out_kwh", "energy_account_residual_kwh", "hp_heat_kwh",
                              "hp_heat_dhw_kwh", "hp_heat_floor_kwh")))
    out.update(account)
    hp_heat = account.get("hp_heat_kwh")
    out["cop_mean"] = hp_heat / out["hp_kwh"] if hp_heat is not None and out["hp_kwh"] > 0 else None
    # Per mode: the tanks' heat is bought at the DHW COP and the slabs' at the floor-heating
    # COP, which the stored-heat correction needs apart (sweep.corrected_consumption).
    out["hp_dhw_kwh"], out["hp_floor_kwh"] = _mode_split(result, n, dt, out["hp_kwh"])
    out["cop_dhw"] = out["cop_floor"] = None
    if account:
        heat_dhw, heat_floor = account["hp_heat_dhw_kwh"], account["hp_heat_floor_kwh"]
        if out["hp_dhw_kwh"]:
            out["cop_dhw"] = heat_dhw / out["hp_dhw_kwh"]
        if out["hp_floor_kwh"]:
            out["cop_floor"] = heat_floor / out["hp_floor_kwh"]
    start, end = out["stored_heat_start_kwh"], out["stored_heat_end_kwh"]
    out["stored_heat_change_tanks_kwh"] = out["stored_heat_change_zones_kwh"] = None
    if isinstance(start, dict) and isinstance(end, dict):
        out["stored_heat_change_tanks_kwh"] = end["tanks"] - start["tanks"]
        # zones and their slabs together: both are heated by the floor heating's mode
        out["stored_heat_change_zones_kwh"] = (end["total"] - end["tanks"]) - (start["total"] - start["tanks"])
    return out


__all__ = ["compute", "energy_account", "window_rows", "CUMULATIVE", "ACCOUNT_TOLERANCE", "LONG_RUN_COLUMNS",
           "RHO_WATER", "CP_WATER", "T_DELIVERY"]
