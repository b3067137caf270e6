# SPDX-License-Identifier: BSD-3-Clause
"""The neighbourhood integrated dwelling by dwelling (pyctrl-sim --integrator blocks, the
default for it) gives the plant's results: against CVODE over the whole plant at a tight
tolerance (1e-9, the converged solution), every metric within 0.1 % (of itself, or of 1 kWh or
1 K h for an energy or degree-hour sum nearer zero: agreement.FLOORS) and at least 99 % of the
DHW switchings within one sample, on a window of every month under the reference and on the
summer peak window (with trips) under a Python rule; the energy account still closes.

CVODE at the default rtol (1e-6), the plant as it was, is *not* the yardstick: it is itself
0.1-0.3 % (and up to 10 % of the switchings) away from the converged solution on these windows,
because its error norm runs over all 573 states and a single dwelling's error is diluted in it
(``bench/integrator_agreement.py`` prints all three pairs, with MPC24, on 3-day windows).
"""
import pytest

pytest.importorskip("pvlib")

from pyctrl import weather
from pyctrl.errors import SimulationError
from pyctrl.neighborhood import agreement
from pyctrl.neighborhood import metrics as M
from pyctrl.neighborhood.run import load_timeseries, run_case
from pyctrl.simulate import describe, simulate

UCCLE = weather.bundled("uccle")
TIGHT = 1e-9
#: (period, strategy, settings): a day in every month, and the peak window of June with a rule.
CASES = [(f"2011-{m:02d}-15:2011-{m:02d}-16", "reference", None) for m in range(1, 13)] + [
    ("2011-06-26:2011-06-28", "vgrid_var", {"delta_T": 6.0})]


def _need_plant():
    try:
        describe("neighborhood")
    except Exception as e:  # not built here
        pytest.skip(f"pyctrl-sim has no neighborhood model ({str(e).splitlines()[0][:120]})")


@pytest.fixture(scope="module")
def pairs(tmp_path_factory):
    _need_plant()
    root = tmp_path_factory.mktemp("blocks")
    out = []
    for i, (period, strategy, settings) in enumerate(CASES):
        scen = root / f"s{i}"
        runs = {}
        for name, integrator, rtol in (("blocks", "auto", 1e-6), ("tight", "cvode", TIGHT)):
            d = root / f"{i}-{name}"
            m = run_case(strategy, settings, period, d, seed=0, scenario_dir=scen, weather=UCCLE,
                         warmup_days=1, rtol=rtol, integrator=integrator)
            runs[name] = (m, load_timeseries(d), d)
        out.append((period, strategy, runs))
    return out


def test_every_metric_within_a_thousandth_of_the_converged_plant(pairs):
    worst = []
    for period, strategy, runs in pairs:
        diffs = agreement.relative_differences(runs["blocks"][0], runs["tight"][0])
        assert {"consumption_kwh", "hp_kwh", "ohmic_loss_kwh", "zone_deficit_kh", "dhw_unmet_kwh"} <= set(diffs)
        key = max(diffs, key=diffs.get)
        worst.append((diffs[key], key, period, strategy))
        bad = {k: v for k, v in diffs.items() if v > 1e-3}
        assert not bad, f"{strategy} {period}: metrics more than 0.1 % from CVODE at rtol {TIGHT:g}: {bad}"
    print("worst relative difference per case:", sorted(worst, reverse=True)[:3])


def test_switchings_within_one_sample(pairs):
    total = hit = 0
    for period, strategy, runs in pairs:
        a = agreement.switchings(runs["blocks"][1])
        b = agreement.switchings(runs["tight"][1])
        total += len(a)
        hit += agreement.matched(a, b)
        # and the other way round: no switching of the converged run is missing
        assert agreement.matched(b, a) >= 0.99 * len(b), f"{strategy} {period}"
    assert total > 300  # the reference switches every dwelling's tank several times a day
    assert hit >= 0.99 * total, f"{hit} of {total} switchings within one sample"


def test_the_peak_window_trips_and_both_integrators_count_the_same(pairs):
    period, strategy, runs = pairs[-1]
    assert strategy == "vgrid_var"
    trips = runs["blocks"][0]["inverter_trips"]
    assert trips > 0 and trips == runs["tight"][0]["inverter_trips"]


def test_energy_account_still_closes(pairs):
    for period, strategy, runs in pairs:
        m = runs["blocks"][0]
        residual, heat_in = m["energy_account_residual_kwh"], m["heat_in_kwh"]
        assert abs(residual) <= M.ACCOUNT_TOLERANCE * heat_in + 0.01, (period, strategy, residual, heat_in)


def test_runs_record_the_integrator_and_take_fewer_model_evaluations(pairs):
    import json

    period, strategy, runs = pairs[0]
    stats = {n: json.loads((r[2] / "run.json").read_text())["stats"] for n, r in runs.items()}
    assert stats["blocks"]["integrator"] == "blocks" and stats["tight"]["integrator"] == "cvode"
    ident = {n: json.loads((r[2] / "run.json").read_text())["identity"]["integrator"] for n, r in runs.items()}
    assert ident == {"blocks": "auto", "tight": "cvode"}
    # the same discontinuities are signalled to both (the 60 s instants and the samples)
    assert abs(stats["blocks"]["events"] - stats["tight"]["events"]) <= 0.01 * stats["tight"]["events"]
    assert stats["blocks"]["rhs_evals"] < stats["tight"]["rhs_evals"]


def test_auto_is_cvode_for_a_model_without_blocks():
    r = simulate("room", "native:hysteresis", period=60.0, stop_time=600.0)
    assert r.stats["integrator"] == "cvode"
    with pytest.raises(SimulationError, match="model room declares no independent blocks") as e:
        simulate("room", "native:hysteresis", period=60.0, stop_time=600.0, integrator="blocks")
    assert e.value.status == 2


def test_unknown_integrator_is_refused():
    with pytest.raises(ValueError, match="integrator must be one of auto, cvode, blocks"):
        simulate("room", "native:hysteresis", period=60.0, stop_time=600.0, integrator="rk4")


def test_pyctrl_sim_refuses_an_unknown_integrator(tmp_path):
    import os
    import subprocess
    from pathlib import Path

    exe = Path(os.environ.get("PYCTRL_SIM", Path(__file__).parents[1] / "build" / "csrc" / "sim" / "pyctrl-sim"))
    if not exe.exists():
        pytest.skip(f"no pyctrl-sim at {exe}")
    p = subprocess.run([str(exe), "room", "--controller", "native:hysteresis", "--period", "60", "--stop-time",
                        "600", "--integrator", "rk4", "--output", str(tmp_path / "o.csv")],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode == 2 and "--integrator must be auto, cvode or blocks" in p.stderr
    assert not (tmp_path / "o.csv").exists()
