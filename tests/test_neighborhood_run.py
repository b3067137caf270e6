# SPDX-License-Identifier: BSD-3-Clause
"""`pyctrl neighborhood scenario|run` end to end (the run only where the plant is built)."""
import json

import numpy as np
import pytest

pytest.importorskip("pvlib")

from pyctrl.cli import main
from pyctrl.neighborhood.sweep import METRIC_KEYS


def _plant_available():
    try:
        from pyctrl.simulate import describe
        describe("neighborhood")
        return True, ""
    except Exception as e:  # not built, or the model is not compiled in yet
        return False, f"pyctrl-sim has no 'neighborhood' model here ({str(e).splitlines()[0][:160]})"


def test_cli_scenario_writes_the_folder(tmp_path, capsys):
    assert main(["neighborhood", "scenario", "--period", "2011-03-18:2011-03-19", "--seed", "5",
                 "--output", str(tmp_path / "s")]) == 0
    meta = json.loads((tmp_path / "s" / "scenario.json").read_text())
    assert meta["stop"] - meta["start"] == 86400 and meta["seed"] == 5
    assert "33 dwellings" in capsys.readouterr().out
    # bad input (a period that does not exist) is exit 2, as for every command
    assert main(["neighborhood", "scenario", "--period", "spring", "--output", str(tmp_path / "x")]) == 2


@pytest.mark.parametrize("python", [False, True], ids=["native", "python"])
def test_reference_run_writes_metrics(tmp_path, python):
    ok, why = _plant_available()
    if not ok:
        pytest.skip(why)
    from pyctrl.neighborhood.run import load_timeseries, run_case

    m = run_case("reference", None, "2011-03-18:2011-03-19", tmp_path, seed=5, native=not python)
    for key in METRIC_KEYS:
        assert key in m
    assert m["consumption_kwh"] == pytest.approx(m["hp_kwh"] + m["household_kwh"])
    assert m["pv_curtailed_kwh"] >= -1e-6 and m["max_voltage_v"] > 200
    saved = json.loads((tmp_path / "metrics.json").read_text())
    assert saved["hp_kwh"] == m["hp_kwh"]
    run = json.loads((tmp_path / "run.json").read_text())
    assert run["seed"] == 5 and run["target"] == ("reference" if python else "native:dhw_reference")
    # The record says what determined the result, and the folder passes the resume check.
    from pyctrl.neighborhood.run import check_run, run_key
    assert run["identity"]["seed"] == 5 and run["identity"]["weather"] == "synthetic"
    assert run["key"] == run_key(run["identity"]) and check_run(tmp_path, run["key"])[0] == ""
    ts = load_timeseries(tmp_path)
    # The time series covers the window; the simulation started a warm-up earlier.
    assert ts.time[0] == run["window_start_time"] and np.isfinite(ts.data).all()
    assert run["window_start_time"] - run["start_time"] == run["warmup_days"] * 86400 > 0


def test_warm_up_is_simulated_and_only_the_window_counts(tmp_path):
    """A run with a 1-day warm-up is the 2-day run from the warm-up's start, counted from the
    window's start on; its energy account closes."""
    ok, why = _plant_available()
    if not ok:
        pytest.skip(why)
    from pyctrl.neighborhood import metrics
    from pyctrl.neighborhood.run import load_timeseries, run_case, run_identity, run_key
    from pyctrl.neighborhood.scenario import read_scenario

    scen = tmp_path / "scenarios"
    m = run_case("reference", None, "2011-03-18:2011-03-19", tmp_path / "w1", seed=5, scenario_dir=scen,
                 warmup_days=1)
    run = json.loads((tmp_path / "w1" / "run.json").read_text())
    assert run["warmup_days"] == 1 and run["identity"]["warmup_days"] == 1 and m["warmup_days"] == 1
    assert run["window_start_time"] - run["start_time"] == 86400
    assert load_timeseries(tmp_path / "w1").time[0] == run["window_start_time"]
    # the warm-up length is part of the key
    assert run["key"] != run_key(run_identity("reference", None, "2011-03-18:2011-03-19", 5, warmup_days=0))

    whole = run_case("reference", None, "2011-03-17:2011-03-19", tmp_path / "w0", seed=5, scenario_dir=scen,
                     warmup_days=0)
    again = metrics.compute(load_timeseries(tmp_path / "w0"), read_scenario(run["scenario"]),
                            window_start=run["window_start_time"])
    for key in ("consumption_kwh", "pv_curtailed_kwh", "ohmic_loss_kwh", "dhw_cold_draws", "inverter_trips",
                "zone_deficit_kh", "max_voltage_v", "stored_heat_change_kwh", "cop_mean"):
        assert again[key] == pytest.approx(m[key], rel=1e-9, abs=1e-9), key
    assert whole["hp_kwh"] > m["hp_kwh"] > 0  # the warm-up's day is not counted

    # The energy account: the stored heat at both ends, and heat in - heat out = dU.
    start, end = m["stored_heat_start_kwh"], m["stored_heat_end_kwh"]
    for s in (start, end):
        assert s["tanks"] > 0 and s["zones"] > 0 and s["slabs"] > 0
        assert s["total"] == pytest.approx(s["tanks"] + s["zones"] + s["slabs"])
    assert m["stored_heat_change_kwh"] == pytest.approx(end["total"] - start["total"])
    assert m["heat_in_kwh"] > 0 and m["heat_out_kwh"] > 0
    assert abs(m["heat_in_kwh"] - m["heat_out_kwh"] - m["stored_heat_change_kwh"]) <= (
        metrics.ACCOUNT_TOLERANCE * m["heat_in_kwh"] + 0.01)
    assert 1.0 < m["cop_mean"] < 8.0
    saved = json.loads((tmp_path / "w1" / "metrics.json").read_text())
    assert saved["stored_heat_change_kwh"] == m["stored_heat_change_kwh"]


@pytest.mark.parametrize("value, match", [
    (-1, "whole number of days"), (1.5, "whole number of days"), ("four", "not a number"),
    (float("nan"), "whole number of days"), (True, "not a number"), (80, "whole number of days"),
])
def test_bad_warm_up_is_a_one_line_error(value, match):
    from pyctrl.errors import SettingsError
    from pyctrl.neighborhood.run import check_warmup

    with pytest.raises(SettingsError, match=match):
        check_warmup(value, "winter")


def test_warm_up_cannot_start_before_the_year():
    from pyctrl.errors import SettingsError
    from pyctrl.neighborhood.run import scenario_period

    assert scenario_period("2011-01-05:2011-01-06", 4) == "2011-01-01:2011-01-06"
    assert scenario_period("2011-12-30:2012-01-01", 2) == "2011-12-28:2012-01-01"
    assert scenario_period("winter", 0) == "winter"
    with pytest.raises(SettingsError, match="starts 3 day"):
        scenario_period("2011-01-04:2011-01-06", 4)


@pytest.mark.parametrize("days, match", [("-1", "whole number of days"), ("90", "whole number of days")])
def test_cli_refuses_a_bad_warm_up_before_building_anything(tmp_path, capsys, days, match):
    assert main(["neighborhood", "run", "--strategy", "reference", "--period", "winter", "--warmup-days", days,
                 "--output", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err
    assert match in err and "Traceback" not in err and not (tmp_path / "o" / "scenario").exists()


def test_cli_refuses_a_warm_up_before_the_year(tmp_path, capsys):
    assert main(["neighborhood", "run", "--strategy", "reference", "--period", "2011-01-02:2011-01-03",
                 "--output", str(tmp_path / "o")]) == 2
    assert "cannot start before it" in capsys.readouterr().err
