# SPDX-License-Identifier: BSD-3-Clause
"""The sweep layer's defects of issue 20, one test each: scenarios keyed by what they hold
(N1, N8, N9), a stop that no code path can swallow (N0, N11), a stopped Dask sweep that ends
its runs (N3) and a scheduler reached before any work (N13).

Runs are one simulated day of the real plant, on a scenario made once for the module (seed 5,
the synthetic year: the sizing cache of tests/test_sweep_reliability.py serves it too).
"""
import json
import os
import shutil
import signal
import stat
import subprocess
import sys
import textwrap
import threading
import time
from pathlib import Path

import numpy as np
import pytest

from children import default_signals
from pyctrl import _profiles
from pyctrl.errors import SettingsError
from pyctrl.neighborhood import run as nbh_run
from pyctrl.neighborhood import scenario as nbh_scenario
from pyctrl.neighborhood import sweep
from pyctrl.neighborhood.sweep import Case

try:
    import pyctrl
    pyctrl.describe("neighborhood")
except Exception as e:  # pragma: no cover - only without a build
    pytest.skip(f"the neighbourhood plant is not built: {e}", allow_module_level=True)

DAY = "2011-03-18:2011-03-19"
SEED = 5
REF = Case("Reference", "Reference", None, "reference", {})
CLOCK = Case("Clock_DHW", "Clock_DHW dT=4", 4, "clock_dhw", {"delta_T": 4})
FAULTS = "pyctrl_fixtures.sweep_faults"
#: Generous bound for a process to go away after it was told to; not a speed assertion.
PATIENCE_S = 60.0


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    parent = tmp_path_factory.mktemp("scenarios")
    span = nbh_run.scenario_period(DAY)
    return nbh_run.ensure_scenario(span, SEED, parent)


def primed(out, scenario):
    """``out`` with the module's scenario where a sweep of DAY looks for it."""
    dest = Path(out) / "scenarios" / nbh_run._slug(nbh_run.scenario_period(DAY), SEED, None)
    dest.parent.mkdir(parents=True, exist_ok=True)
    shutil.copytree(scenario, dest)
    return dest


def meta_of(folder):
    return json.loads((Path(folder) / "scenario.json").read_text())


def record_of(row):
    return json.loads((Path(row["dir"]) / "run.json").read_text())


def rewrite_profiles(folder, change):
    """Rewrite a scenario's profiles.bin with ``change(data)`` applied, as another generator would
    have written it (scenario.json's digests made to match, so only ``made_by`` tells)."""
    names, data = _profiles.read(folder)
    data = change(np.array(data))
    for name in (_profiles.BIN, _profiles.CSV):
        if (Path(folder) / name).exists():
            os.unlink(Path(folder) / name)
    with _profiles.ProfilesWriter(folder, names, csv=False) as w:
        w.append(data)
    meta = meta_of(folder)
    meta["files"] = {_profiles.BIN: _profiles.file_record(folder, _profiles.BIN)}
    (Path(folder) / "scenario.json").write_text(json.dumps(meta))


def more_load(data):
    data[:, 3 + 33:3 + 66] *= 1.5  # P_load[1..33]
    return data


# --------------------------------------------------------------------------- N1, N8, N9

def test_scenario_records_what_made_it_and_its_files(scenario):
    meta = meta_of(scenario)
    assert meta["made_by"] == nbh_scenario.made_by()
    assert meta["files"][_profiles.BIN]["sha256"] == _profiles.digest(Path(scenario) / _profiles.BIN)
    assert nbh_scenario.check_folder(scenario) == ""


def test_n1a_a_scenario_made_by_other_generators_is_made_again(scenario, tmp_path):
    """N1 (a): after an upgrade of the profile generators a resume reused the old profiles."""
    dest = primed(tmp_path, scenario)
    rewrite_profiles(dest, more_load)
    meta = meta_of(dest)
    meta["made_by"]["generators_sha256"] = "0" * 64  # what an older pyctrl's generators would have recorded
    (dest / "scenario.json").write_text(json.dumps(meta))
    stale = meta["files"][_profiles.BIN]["sha256"]

    rows = sweep.execute([REF], [DAY], tmp_path, seed=SEED, progress=False)
    assert [r["status"] for r in rows] == ["ok"]
    now = meta_of(dest)
    assert now["made_by"] == nbh_scenario.made_by()
    assert now["files"] == meta_of(scenario)["files"]  # the profiles this code makes, again
    assert record_of(rows[0])["scenario_sha256"] == now["files"][_profiles.BIN]["sha256"] != stale


def test_n1b_edited_profiles_are_made_again_and_one_summary_reads_one_scenario(scenario, tmp_path):
    """N1 (b): after profiles.bin was edited, finished runs were kept and new ones ran on the
    edited profiles, all in one summary."""
    dest = primed(tmp_path, scenario)
    first = sweep.execute([REF], [DAY], tmp_path, seed=SEED, progress=False)
    assert first[0]["status"] == "ok"
    with open(dest / _profiles.BIN, "r+b") as fh:  # one double of the table changed, in place
        fh.seek(-8, os.SEEK_END)
        fh.write(np.float64(1234.5).tobytes())
    rows = sweep.execute([REF, CLOCK], [DAY], tmp_path, seed=SEED, progress=False)
    assert [r["status"] for r in rows] == ["ok", "ok"]
    content = nbh_scenario.content_id(meta_of(dest))
    assert content == nbh_scenario.content_id(meta_of(scenario))  # made again from the generators
    assert {record_of(r)["scenario_sha256"] for r in rows} == {content}
    assert rows[0]["key"] == first[0]["key"] and rows[0]["note"] == ""  # it read those very profiles: kept


def test_n1_a_run_that_read_another_scenario_is_redone(scenario, tmp_path):
    primed(tmp_path, scenario)
    first = sweep.execute([REF], [DAY], tmp_path, seed=SEED, progress=False)
    run_json = Path(first[0]["dir"]) / "run.json"
    rec = json.loads(run_json.read_text())
    rec["scenario_sha256"] = "sha256:" + "f" * 64
    run_json.write_text(json.dumps(rec))
    again = sweep.execute([REF], [DAY], tmp_path, seed=SEED, progress=False)
    assert again[0]["status"] == "ok"
    assert again[0]["note"].startswith("redone: it read scenario profiles sha256:fffffff")
    assert record_of(again[0])["scenario_sha256"] == nbh_scenario.content_id(meta_of(scenario))


def test_n1_a_run_that_does_not_record_its_scenario_is_redone(scenario, tmp_path):
    primed(tmp_path, scenario)
    first = sweep.execute([REF], [DAY], tmp_path, seed=SEED, progress=False)
    run_json = Path(first[0]["dir"]) / "run.json"
    rec = json.loads(run_json.read_text())
    del rec["scenario_sha256"]  # as an older pyctrl wrote it
    run_json.write_text(json.dumps(rec))
    again = sweep.execute([REF], [DAY], tmp_path, seed=SEED, progress=False)
    assert "does not record the scenario it read" in again[0]["note"]


def test_n8_a_damaged_scenario_in_a_folder_of_scenarios_is_made_again(scenario, tmp_path):
    span = nbh_run.scenario_period(DAY)
    dest = primed(tmp_path, scenario)
    with open(dest / _profiles.BIN, "r+b") as fh:
        fh.truncate(os.path.getsize(dest / _profiles.BIN) - 100)
    got = nbh_run.ensure_scenario(span, SEED, tmp_path / "scenarios")
    assert got == dest and nbh_scenario.check_folder(dest) == ""


def test_n8_a_damaged_scenario_folder_given_by_name_says_how_to_mend_it(scenario, tmp_path):
    span = nbh_run.scenario_period(DAY)
    own = tmp_path / "mine"
    shutil.copytree(scenario, own)
    with open(own / _profiles.BIN, "r+b") as fh:
        fh.truncate(os.path.getsize(own / _profiles.BIN) - 100)
    with pytest.raises(SettingsError, match=r"profiles\.bin has \d+ bytes.*make it again with `pyctrl neighborhood "
                                            r"scenario`"):
        nbh_run.ensure_scenario(span, SEED, own)


def test_n9_profiles_have_the_mode_of_every_other_output(tmp_path):
    old = os.umask(0o022)
    try:
        with _profiles.ProfilesWriter(tmp_path, ["time", "x"], csv=True) as w:
            w.append(np.zeros((3, 2)))
        (tmp_path / _profiles.CSV).unlink()
        _profiles.ensure_csv(tmp_path)
    finally:
        os.umask(old)
    for name in (_profiles.BIN, _profiles.CSV):
        assert stat.S_IMODE(os.stat(tmp_path / name).st_mode) == 0o644, name


# --------------------------------------------------------------------------- N0, N11: stopping

def _swallowing_preparation(*args, **kwargs):
    """A preparation that swallows every exception for 20 s, as the "exception ignored"
    contexts that dropped the handler's exception did."""
    end = time.monotonic() + 20.0
    while time.monotonic() < end:
        try:
            time.sleep(0.01)
        except BaseException:
            pass
    raise AssertionError("not stopped")


def _signal_once_armed(signum, delay, sent):
    """From another thread: ``delay`` s after the sweep's handler is installed (never to this
    process's default handler, which would end the test run), send ``signum``; record when."""
    def send():
        before = signal.getsignal(signum)
        deadline = time.monotonic() + PATIENCE_S
        while signal.getsignal(signum) is before and time.monotonic() < deadline:
            time.sleep(0.005)
        time.sleep(delay)
        if signal.getsignal(signum) is not before:
            sent.append(time.monotonic())
            os.kill(os.getpid(), signum)

    t = threading.Thread(target=send, daemon=True)
    t.start()
    return t


def test_n0_one_sigterm_while_preparing_stops_the_sweep_even_where_exceptions_are_swallowed(
        tmp_path, monkeypatch):
    monkeypatch.setattr(sweep, "_prepare_seed", _swallowing_preparation)
    sent = []
    _signal_once_armed(signal.SIGTERM, 1.0, sent)
    with pytest.raises(sweep.SweepInterrupted) as e:
        sweep.execute([REF], [DAY], tmp_path, seed=SEED, progress=False)
    latency = time.monotonic() - sent[0]
    assert e.value.signum == signal.SIGTERM
    assert [r["status"] for r in e.value.rows] == ["interrupted"]
    assert latency < 1.0, f"stopped {latency:.2f} s after the signal"


WATCHDOG = textwrap.dedent("""
    import sys, time
    from pyctrl.neighborhood import sweep
    from pyctrl.neighborhood.sweep import Case

    def stuck(*a, **k):  # the main thread never polls again: only the watchdog can end it
        time.sleep(120)

    sweep._prepare = stuck
    print("ready", flush=True)
    sweep.execute([Case("Reference", "Reference", None, "reference", {})], [sys.argv[2]], sys.argv[1],
                  seed=5, progress=False)
""")


def test_n0_the_watchdog_ends_a_sweep_whose_orderly_stop_does_not_come(tmp_path):
    p = subprocess.Popen([sys.executable, "-c", WATCHDOG, str(tmp_path), DAY], stdout=subprocess.PIPE,
                         stderr=subprocess.PIPE, text=True, preexec_fn=default_signals)
    assert p.stdout.readline().strip() == "ready"
    time.sleep(1.0)  # into execute's planning or the stuck preparation
    t0 = time.monotonic()
    p.send_signal(signal.SIGTERM)
    _, err = p.communicate(timeout=PATIENCE_S)
    took = time.monotonic() - t0
    assert p.returncode == 128 + signal.SIGTERM, err
    assert "ended by its watchdog" in err
    assert sweep.STOP_GRACE_S - 0.5 < took < sweep.STOP_GRACE_S + 5.0


def _long_preparation(*args, **kwargs):
    """A preparation that takes a minute; it leaves its pid in $PIDS_DIR."""
    (Path(os.environ["PIDS_DIR"]) / str(os.getpid())).write_text("")
    time.sleep(60)


def test_n0_the_helpers_of_a_stopped_preparation_are_gone(tmp_path, monkeypatch):
    """A stop kills the preparation helpers (their own process groups): none outlives it."""
    pids = tmp_path / "pids"
    pids.mkdir()
    monkeypatch.setenv("PIDS_DIR", str(pids))
    monkeypatch.setattr(sweep, "_prepare_seed", _long_preparation)

    def two_started():
        while len(list(pids.iterdir())) < 2:
            time.sleep(0.01)

    waiter = threading.Thread(target=two_started, daemon=True)
    waiter.start()
    before = signal.getsignal(signal.SIGINT)

    def stop_when_both_run():  # both helpers are in their preparation, the sweep's handler is armed
        waiter.join(PATIENCE_S)
        if signal.getsignal(signal.SIGINT) is not before:
            os.kill(os.getpid(), signal.SIGINT)

    threading.Thread(target=stop_when_both_run, daemon=True).start()
    with pytest.raises(sweep.SweepInterrupted):
        sweep.execute([REF], [DAY, "2011-03-19:2011-03-20"], tmp_path / "out", seeds=[5, 6], progress=False)
    started = [int(p.name) for p in pids.iterdir()]
    assert len(started) == 2  # one helper per seed, both running when the stop came
    deadline = time.monotonic() + 5.0
    alive = started
    while alive and time.monotonic() < deadline:
        alive = [pid for pid in started if _alive(pid)]
        time.sleep(0.05)
    assert not alive


def _alive(pid):
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    try:  # a zombie of ours is gone for this purpose
        with open(f"/proc/{pid}/stat") as f:
            return f.read().rsplit(")", 1)[1].split()[0] != "Z"
    except OSError:
        return False


# --------------------------------------------------------------------------- N3, N13: Dask

def test_n13_an_unreachable_scheduler_fails_before_any_scenario(tmp_path):
    pytest.importorskip("distributed")
    out = tmp_path / "out"
    t0 = time.monotonic()
    p = subprocess.run([sys.executable, "-m", "pyctrl.cli", "neighborhood", "sweep", "--periods", DAY,
                        "--strategies", "reference", "--seed", "17", "--no-progress", "--dask", "tcp://127.0.0.1:1",
                        "--output", str(out)], capture_output=True, text=True, timeout=PATIENCE_S * 2)
    assert p.returncode == 2, p.stderr
    assert "127.0.0.1:1" in p.stderr and "cannot connect" in p.stderr
    assert not (out / "scenarios").exists()  # seed 17 was never sized: nothing was built
    assert time.monotonic() - t0 < sweep.DASK_CONNECT_TIMEOUT_S + 30


def test_n3_a_stopped_dask_sweep_ends_its_running_tasks_before_it_exits(scenario, tmp_path, monkeypatch):
    distributed = pytest.importorskip("distributed")
    primed(tmp_path, scenario)
    pid_file = tmp_path / "controller.pid"
    # The Dask workers start the runs: the fault controller reads its settings from their environment.
    monkeypatch.setenv("SWEEP_FAULTS_AT_HOUR", "0")
    monkeypatch.setenv("SWEEP_FAULTS_PID_FILE", str(pid_file))
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        p = subprocess.Popen([sys.executable, "-m", "pyctrl.cli", "neighborhood", "sweep", "--periods", DAY,
                              "--strategies", f"{FAULTS}:Hang", "--seed", str(SEED), "--no-progress",
                              "--dask", cluster.scheduler_address, "--output", str(tmp_path)],
                             stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, preexec_fn=default_signals)
        deadline = time.monotonic() + PATIENCE_S * 2
        while not pid_file.exists():
            assert p.poll() is None, p.stderr.read()
            assert time.monotonic() < deadline, "the Dask task never started its run"
            time.sleep(0.05)
        controller = int(pid_file.read_text())
        p.send_signal(signal.SIGTERM)
        p.communicate(timeout=PATIENCE_S)
        assert p.returncode == 128 + signal.SIGTERM
        # The lock is released now: the run's process must be gone already.
        assert not _alive(controller), "the Dask task's run went on after the sweep had stopped"
