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
    assert ts.time[0] == run["start_time"] and np.isfinite(ts.data).all()
