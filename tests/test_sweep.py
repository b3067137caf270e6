# SPDX-License-Identifier: BSD-3-Clause
"""The case-study sweep on a reduced set (one simulated day): local workers, resumability,
failures kept apart, a user controller joining, the Dask path on a loopback LocalCluster,
and the loss-benefit summary.  Crashes, signals and reuse: tests/test_sweep_reliability.py."""
import csv
import json
import os

import pytest

from pyctrl.neighborhood import sweep
from pyctrl.neighborhood.sweep import Case

try:
    import pyctrl
    pyctrl.describe("neighborhood")
except Exception as e:  # pragma: no cover - only without a build
    pytest.skip(f"the neighbourhood plant is not built: {e}", allow_module_level=True)

DAY = "2011-03-18:2011-03-19"
# Seed 5: a new seed's scenario sizes its PV on the plant (cached); tests/test_scenario.py
# sizes seed 5 too.
CASES = [
    Case("Reference", "Reference", None, "reference", {}),
    Case("VGrid_var", "VGrid_var dT=4", 4, "vgrid_var", {"delta_T": 4}),
    Case("SolarHours", "SolarHours", None, "pyctrl_fixtures.dhw:SolarHours", {"start_hour": 11}),
    Case("Broken", "Broken", None, "pyctrl_fixtures.dhw:Broken", {}),
]


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    out = tmp_path_factory.mktemp("sweep")
    rows = sweep.execute(CASES, [DAY], out, seed=5, workers=2, progress=False)
    sweep.write_summary(rows, out)
    return out, rows


def test_every_run_has_metrics_settings_and_series(swept):
    out, rows = swept
    assert [r["label"] for r in rows] == [c.label for c in CASES]
    for case, row in zip(CASES, rows):
        d = sweep.run_dir(out, DAY, case, seed=5)
        if case.label == "Broken":
            continue
        assert row["status"] == "ok", row["status"]
        metrics = json.loads((d / "metrics.json").read_text())
        record = json.loads((d / "run.json").read_text())
        assert (d / "timeseries.npz").is_file()
        assert (d.parent / case.slug).resolve() == d.resolve()  # the stable name scripts use
        assert record["seed"] == 5 and record["period"] == DAY
        for k, v in case.settings.items():
            assert record["settings"][k] == v  # the exact settings that reproduce it
        assert metrics["consumption_kwh"] > 0 and metrics["max_voltage_v"] > 230


def test_a_failing_run_is_reported_and_does_not_lose_the_others(swept):
    out, rows = swept
    broken = rows[-1]
    assert "broken on purpose" in broken["status"]
    err = json.loads((sweep.run_dir(out, DAY, CASES[-1], seed=5) / "error.json").read_text())
    assert "broken on purpose" in err["error"] and err["seed"] == 5
    assert all(r["status"] == "ok" for r in rows[:-1])


def test_coordinates_against_the_reference(swept):
    out, rows = swept
    ref = rows[0]
    assert ref["x"] == 0.0 and ref["y"] == 0.0
    for r in rows[1:-1]:
        use_ref = ref["consumption_kwh"]
        assert r["x_uncorrected"] == pytest.approx((r["consumption_kwh"] - use_ref) / use_ref)
        # x: the use corrected for the stored heat against the reference, per mode (issue 19): the
        # tanks' change at the run's DHW COP, the zones' and slabs' at its floor-heating COP
        corrected = (r["consumption_kwh"]
                     - (r["stored_heat_change_tanks_kwh"] - ref["stored_heat_change_tanks_kwh"]) / r["cop_dhw"]
                     - (r["stored_heat_change_zones_kwh"] - ref["stored_heat_change_zones_kwh"]) / r["cop_floor"])
        assert r["x_basis"] == "corrected per mode" and r["x"] == pytest.approx((corrected - use_ref) / use_ref)
        # the earlier single-COP figure stays as x_mean_cop
        mean_cop = r["consumption_kwh"] - (r["stored_heat_change_kwh"] - ref["stored_heat_change_kwh"]) / r["cop_mean"]
        assert r["x_mean_cop"] == pytest.approx((mean_cop - use_ref) / use_ref)
        loss = lambda q: q["pv_curtailed_kwh"] + q["ohmic_loss_kwh"]  # noqa: E731
        assert r["y"] == pytest.approx((loss(ref) - loss(r)) / use_ref)
    assert rows[-1]["x"] is None


def test_summary_files(swept):
    out, rows = swept
    with open(out / "summary.csv") as f:
        table = list(csv.DictReader(f))
    for col in ("strategy", "period", "label", "x", "y", "status") + sweep.METRIC_KEYS:
        assert col in table[0]
    assert [t["status"] == "ok" for t in table] == [True, True, True, False]
    assert "| winter" not in (out / "summary.md").read_text()  # a START:END period is written as given
    assert DAY in (out / "summary.md").read_text()
    paths = sweep.plot(rows, out)
    assert [p.name for p in paths] == [f"loss_benefit_{DAY}.png"] and paths[0].stat().st_size > 10000


def test_resume_does_not_redo_completed_runs(swept):
    out, rows = swept
    ok_dirs = [sweep.run_dir(out, DAY, c, seed=5) for c in CASES[:-1]]
    stamps = [os.stat(d / "metrics.json").st_mtime_ns for d in ok_dirs]
    again = sweep.execute(CASES[:-1], [DAY], out, seed=5, workers=1, progress=False)
    assert [os.stat(d / "metrics.json").st_mtime_ns for d in ok_dirs] == stamps
    assert [r["consumption_kwh"] for r in again] == [r["consumption_kwh"] for r in rows[:-1]]


def test_dask_local_cluster_gives_the_same_results_and_keeps_a_crash_to_its_run(swept, tmp_path):
    distributed = pytest.importorskip("distributed")
    out, rows = swept
    segfault = Case("Segfault", "Segfault", None, "pyctrl_fixtures.sweep_faults:Segfault", {"at_hour": 1})
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        got = sweep.execute(CASES[:2] + [segfault], [DAY], tmp_path, seed=5, dask=cluster.scheduler_address,
                            progress=False)
    for a, b in zip(got, rows[:2]):
        assert a["status"] == "ok"
        assert a["consumption_kwh"] == b["consumption_kwh"] and a["pv_curtailed_kwh"] == b["pv_curtailed_kwh"]
    assert "SIGSEGV" in got[2]["status"]  # the Dask worker itself survived: the run had its own process


def test_select_cases():
    allc = sweep.select_cases(None)
    assert len(allc) == 21 and allc[0].label == "Reference"
    assert {c.strategy for c in allc} == {"Reference", "Clock_DHW", "VGrid_var", "MPC12", "MPC24"}
    mine = sweep.select_cases("reference,my.module:Cls", {"a": 1})
    assert [c.label for c in mine] == ["Reference", "Cls"] and mine[1].settings == {"a": 1}
    with pytest.raises(ValueError, match="unknown strategy 'bogus'"):
        sweep.select_cases("bogus")
