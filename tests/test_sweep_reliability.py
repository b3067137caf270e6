# SPDX-License-Identifier: BSD-3-Clause
"""The neighbourhood run and sweep layer under faults (issue 12): one test per defect.

Runs are one simulated day of the real plant; every sweep starts from a scenario made once
for the module and copied into its output folder, so that only the runs cost time.  Making a
scenario of a new seed or weather year sizes its PV on the plant (a minute of CPU,
pyctrl.neighborhood.sizing, cached): every scenario here is of seed 5 and the synthetic
year's values, which tests/test_scenario.py sizes too, so the cache serves both.  The misbehaving controllers are
in tests/fixtures/pyctrl_fixtures/sweep_faults.py.
"""
import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from children import default_signals
from pyctrl import _atomic
from pyctrl.cli import main
from pyctrl.neighborhood import run as nbh_run
from pyctrl.neighborhood import sweep
from pyctrl.neighborhood.sweep import Case

try:
    import pyctrl
    pyctrl.describe("neighborhood")
except Exception as e:  # pragma: no cover - only without a build
    pytest.skip(f"the neighbourhood plant is not built: {e}", allow_module_level=True)

DAY = "2011-03-18:2011-03-19"
SEED = 5
FAULTS = "pyctrl_fixtures.sweep_faults"
REF = Case("Reference", "Reference", None, "reference", {})
#: Generous bound for a process to go away after it was told to; not a speed assertion.
PATIENCE_S = 60.0


def fault(name, **settings):
    return Case(name, name, None, f"{FAULTS}:{name}", settings)


@pytest.fixture(scope="module")
def scenario(tmp_path_factory):
    parent = tmp_path_factory.mktemp("scenarios")
    return nbh_run.ensure_scenario(DAY, SEED, parent)


def primed(out, scenario, seed=SEED, weather=None):
    """``out`` with the module's scenario where a sweep looks for it (saves making it again)."""
    dest = Path(out) / "scenarios" / nbh_run._slug(DAY, seed, weather)
    dest.parent.mkdir(parents=True, exist_ok=True)
    shutil.copytree(scenario, dest)
    return Path(out)


def start_sweep(out, strategies, pid_file, *extra):
    """``pyctrl neighborhood sweep`` in a process of its own; the fault controllers hit their
    fault at their first exchange and write their pid to ``pid_file``."""
    env = dict(os.environ, SWEEP_FAULTS_AT_HOUR="0", SWEEP_FAULTS_PID_FILE=str(pid_file))
    return subprocess.Popen([sys.executable, "-m", "pyctrl.cli", "neighborhood", "sweep", "--periods", DAY,
                             "--strategies", strategies, "--seed", str(SEED), "--no-progress", "--output", str(out),
                             *extra],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env,
                            preexec_fn=default_signals)


def wait_for(predicate, what, proc=None):
    deadline = time.monotonic() + PATIENCE_S
    while not predicate():
        if proc is not None and proc.poll() is not None:
            raise AssertionError(f"the sweep ended (status {proc.returncode}) before {what}: "
                                 f"{proc.stderr.read() if proc.stderr else ''}")
        if time.monotonic() > deadline:
            raise AssertionError(f"gave up waiting for {what}")
        time.sleep(0.05)


def alive(pid):
    try:
        with open(f"/proc/{pid}/status") as f:
            return "\nState:\tZ" not in f.read()  # a zombie has ended
    except FileNotFoundError:
        return False


def read_pid(path):
    return int(Path(path).read_text())


# --------------------------------------------------------------------------- crashes

@pytest.fixture(scope="module")
def crashed(tmp_path_factory, scenario):
    out = primed(tmp_path_factory.mktemp("crash"), scenario)
    cases = [REF, fault("Segfault", at_hour=2), fault("KillSelf", at_hour=2), fault("ExitZero", at_hour=2)]
    rows = sweep.execute(cases, [DAY], out, workers=2, seed=SEED, progress=False)
    return out, {r["label"]: r for r in rows}


def test_a_segfaulting_controller_fails_its_run_with_the_signal_target_and_place(crashed):
    out, rows = crashed
    assert rows["Reference"]["status"] == "ok"
    assert "SIGSEGV" in rows["Segfault"]["status"]
    err = json.loads((Path(rows["Segfault"]["dir"]) / "error.json").read_text())
    assert err["signal"] == "SIGSEGV" and err["target"] == f"{FAULTS}:Segfault"
    assert "sweep_faults.py" in err["where"] and "in fault" in err["where"]
    start = json.loads((Path(rows["Reference"]["dir"]) / "run.json").read_text())["start_time"]
    assert err["when"] == f"during the exchange at t={start + 7200:.17g} s"  # at_hour=2


def test_an_out_of_memory_style_kill_fails_only_its_run(crashed):
    out, rows = crashed
    err = json.loads((Path(rows["KillSelf"]["dir"]) / "error.json").read_text())
    assert err["signal"] == "SIGKILL" and "out-of-memory" in err["error"]
    assert err["when"].startswith("during the exchange at t=")


def test_os_exit_0_in_a_controller_is_a_failed_run_not_a_result(crashed):
    out, rows = crashed
    assert "exited with code 0 before finishing" in rows["ExitZero"]["status"]
    assert not (Path(rows["ExitZero"]["dir"]) / "run.json").exists()


def test_crashed_runs_are_retried_and_the_finished_one_reused(crashed):
    out, rows = crashed
    stamp = os.stat(Path(rows["Reference"]["dir"]) / "run.json").st_mtime_ns
    again = {r["label"]: r for r in sweep.execute([REF, fault("ExitZero", at_hour=2)], [DAY], out,
                                                  seed=SEED, workers=1, progress=False)}
    assert os.stat(Path(rows["Reference"]["dir"]) / "run.json").st_mtime_ns == stamp
    assert again["Reference"]["note"] == ""
    assert again["ExitZero"]["note"].startswith("retried: the previous attempt failed")


def test_a_hung_controller_is_ended_by_the_run_timeout(tmp_path, scenario):
    out = primed(tmp_path, scenario)
    rows = sweep.execute([fault("Hang", at_hour=0)], [DAY], out, seed=SEED, workers=1, progress=False,
                         run_timeout=3)
    assert "timed out: killed after 3 s (--run-timeout) during the exchange at t=" in rows[0]["status"]
    err = json.loads((Path(rows[0]["dir"]) / "error.json").read_text())
    assert err["timeout_s"] == 3 and err["when"].startswith("during the exchange at t=")


def test_a_worker_killed_from_outside_fails_its_run_and_the_run_alongside_finishes(tmp_path, scenario):
    out = primed(tmp_path / "out", scenario)
    pid_file = tmp_path / "hang.pid"
    proc = start_sweep(out, f"reference,{FAULTS}:Hang", pid_file, "--workers", "2")
    try:
        wait_for(pid_file.exists, "the hung controller to start", proc)
        os.kill(read_pid(pid_file), signal.SIGKILL)
        stdout, stderr = proc.communicate(timeout=PATIENCE_S)
    finally:
        proc.kill()
    assert proc.returncode == 1, stderr
    assert "Traceback" not in stderr and "BrokenProcessPool" not in stderr
    assert "FAILED" in stderr and "SIGKILL" in stderr
    summary = (out / "summary.csv").read_text()
    assert ",reference," in summary and summary.count(",ok,") == 1


# --------------------------------------------------------------------------- the sweep's own process

def test_kill_9_of_the_sweep_ends_its_workers(tmp_path, scenario):
    out = primed(tmp_path / "out", scenario)
    pid_file = tmp_path / "hang.pid"
    proc = start_sweep(out, f"{FAULTS}:Hang", pid_file)
    try:
        wait_for(pid_file.exists, "the hung controller to start", proc)
        worker = read_pid(pid_file)
        proc.kill()
        proc.wait()
        wait_for(lambda: not alive(worker), f"worker {worker} to end with its sweep")
    finally:
        proc.kill()
        if pid_file.exists() and alive(read_pid(pid_file)):
            os.kill(read_pid(pid_file), signal.SIGKILL)


def test_a_second_sweep_on_one_folder_is_refused_and_sigterm_stops_the_first_with_a_summary(
        tmp_path, scenario, capsys):
    out = primed(tmp_path / "out", scenario)
    pid_file = tmp_path / "hang.pid"
    first = start_sweep(out, f"reference,{FAULTS}:Hang", pid_file, "--workers", "2")
    try:
        wait_for(pid_file.exists, "the hung controller to start", first)
        assert main(["neighborhood", "sweep", "--periods", DAY, "--strategies", "reference", "--seed", str(SEED),
                     "--no-progress", "--output", str(out)]) == 2
        err = capsys.readouterr().err
        assert "in use by another sweep" in err and f"pid {first.pid}" in err
        wait_for(lambda: list(out.glob("*/Reference-*/run.json")), "the reference run to finish")
        worker = read_pid(pid_file)
        first.send_signal(signal.SIGTERM)
        stdout, stderr = first.communicate(timeout=PATIENCE_S)
    finally:
        first.kill()
    assert first.returncode == 128 + signal.SIGTERM, stderr
    assert "Traceback" not in stderr and "stopped by SIGTERM" in stderr
    lines = (out / "summary.csv").read_text().splitlines()
    assert any(",ok," in ln and ln.startswith("Reference,") for ln in lines)
    assert any(",interrupted," in ln and ln.startswith("Hang,") for ln in lines)
    wait_for(lambda: not alive(worker), "the hung worker to be ended")


def test_sigint_during_a_sweep_exits_130_and_keeps_the_finished_runs(tmp_path, scenario):
    out = primed(tmp_path / "out", scenario)
    pid_file = tmp_path / "hang.pid"
    proc = start_sweep(out, f"{FAULTS}:Hang", pid_file)
    try:
        wait_for(pid_file.exists, "the hung controller to start", proc)
        proc.send_signal(signal.SIGINT)
        stdout, stderr = proc.communicate(timeout=PATIENCE_S)
    finally:
        proc.kill()
    assert proc.returncode == 130 and "Traceback" not in stderr, stderr
    assert "interrupted" in (out / "summary.md").read_text()


def test_a_second_signal_stops_at_once_and_kills_the_workers(tmp_path):
    # The sweep's handler, driven directly: the first signal only asks for a stop (the loop
    # then ends the workers and writes the summary); the second ends the process at once.
    code = f"""
import signal, subprocess, sys
from pyctrl.neighborhood.sweep import _Stop
class W:
    def __init__(self): self.p = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(600)"])
    def kill(self): self.p.kill()
w = W()
open({str(tmp_path / "child")!r}, "w").write(str(w.p.pid))
with _Stop() as stop:
    stop.preparing = False
    stop.workers = [w]
    signal.raise_signal(signal.SIGTERM)
    assert stop.signum == signal.SIGTERM
    print("first signal: still running", flush=True)
    signal.raise_signal(signal.SIGTERM)
    print("not reached", flush=True)
"""
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=PATIENCE_S)
    assert proc.returncode == 128 + signal.SIGTERM, proc.stderr
    assert "first signal: still running" in proc.stdout and "not reached" not in proc.stdout
    wait_for(lambda: not alive(read_pid(tmp_path / "child")), "the worker to be killed")


def test_a_stale_lock_of_a_dead_sweep_does_not_block(tmp_path, scenario):
    out = primed(tmp_path, scenario)
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (out / sweep.LOCK_NAME).write_text(f"{dead.pid} 2026-01-01T00:00:00\n")
    rows = sweep.execute([REF], [DAY], out, workers=1, seed=SEED, progress=False)
    assert rows[0]["status"] == "ok"


# --------------------------------------------------------------------------- identity and reuse

@pytest.fixture(scope="module")
def reference_run(tmp_path_factory, scenario):
    out = primed(tmp_path_factory.mktemp("ref"), scenario)
    rows = sweep.execute([REF], [DAY], out, workers=1, seed=SEED, progress=False)
    assert rows[0]["status"] == "ok"
    return out, rows[0]


def test_a_run_of_another_seed_is_not_reused(reference_run):
    # The reuse decision itself: running seed 6 would first size a new scenario's PV on the
    # plant (a minute of CPU); the weather test below goes through a whole sweep.
    out, first = reference_run
    assert sweep.completed_row(REF, DAY, out, seed=SEED)["consumption_kwh"] == first["consumption_kwh"]
    assert sweep.completed_row(REF, DAY, out, seed=SEED + 1) is None
    other = sweep.run_dir(out, DAY, REF, seed=SEED + 1)
    assert other != Path(first["dir"]) and other.parent == Path(first["dir"]).parent
    identity = sweep.run_identity(REF, DAY, SEED + 1)
    assert sweep._why_redone(other, "not run yet", identity) == f"new run: seed {SEED} -> {SEED + 1}"


def _write_epw(path, table, comment):
    """An hourly EPW of ``table`` (a pyctrl.weather.Weather year) with ``comment`` in its header."""
    days = (31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31)
    lines = [f"LOCATION,Test,,,pyctrl,000000,{table.latitude!r},{table.longitude!r},{table.time_zone!r},100.0",
             "DESIGN CONDITIONS,0", "TYPICAL/EXTREME PERIODS,0", "GROUND TEMPERATURES,0",
             "HOLIDAYS/DAYLIGHT SAVINGS,No,0,0,0", f"COMMENTS 1,{comment}", "COMMENTS 2,",
             "DATA PERIODS,1,1,Data,Sunday,1/ 1,12/31"]
    k = 0
    for month, n in enumerate(days, start=1):
        for day in range(1, n + 1):
            for hour in range(1, 25):
                lines.append(f"2011,{month},{day},{hour},0,?9?9,{float(table.T_dry[k])!r},0.0,80,101325,0,0,300,"
                             f"{float(table.ghi[k])!r},{float(table.dni[k])!r},{float(table.dhi[k])!r},0,0,0,0,180,"
                             f"{float(table.wind[k])!r}")
                k += 1
    path.write_text("\n".join(lines) + "\n", encoding="latin-1")


def test_a_weather_file_whose_content_changed_is_not_reused(tmp_path):
    # The synthetic year as an EPW: its values are the synthetic year's, so the PV sizing's
    # cache (keyed on the values as read) serves it; the run key follows the file's bytes.
    from pyctrl.neighborhood._weather import synthetic_table

    w = tmp_path / "weather.epw"
    _write_epw(w, synthetic_table(), "first version")
    a = sweep.execute([REF], [DAY], tmp_path / "out", weather=w, seed=SEED, workers=1, progress=False)[0]
    first_id = nbh_run.weather_id(w)
    _write_epw(w, synthetic_table(), "second version")  # same path, other content
    b = sweep.execute([REF], [DAY], tmp_path / "out", weather=w, seed=SEED, workers=1, progress=False)[0]
    assert a["status"] == b["status"] == "ok"
    assert a["dir"] != b["dir"] and b["note"].startswith(f"new run: weather {first_id[:15]}... -> sha256:")
    record = json.loads((Path(b["dir"]) / "run.json").read_text())
    assert record["identity"]["weather"] == nbh_run.weather_id(w) != first_id


@pytest.mark.parametrize("damage", ["truncated npz", "empty metrics", "no run.json", "foreign run.json"])
def test_a_damaged_run_is_redone_and_the_summary_says_why(reference_run, damage):
    out, first = reference_run
    d = Path(first["dir"])
    if damage == "truncated npz":
        data = (d / "timeseries.npz").read_bytes()
        (d / "timeseries.npz").write_bytes(data[: len(data) // 2])
        why = "timeseries.npz is unreadable"
    elif damage == "empty metrics":
        (d / "metrics.json").write_text("{}")
        why = "metrics.json lacks consumption_kwh"
    elif damage == "no run.json":
        (d / "run.json").unlink()
        why = "run.json is missing"
    else:
        record = json.loads((d / "run.json").read_text())
        (d / "run.json").write_text(json.dumps(dict(record, key="0123456789ab")))
        why = "run.json is of another run"
    rows = sweep.execute([REF], [DAY], out, workers=1, seed=SEED, progress=False)
    assert rows[0]["status"] == "ok" and rows[0]["note"].startswith(f"redone: {why}")
    assert rows[0]["consumption_kwh"] == first["consumption_kwh"]
    assert nbh_run.check_run(d, first["key"])[0] == ""
    sweep.write_summary(rows, out)
    assert why in (out / "summary.md").read_text()


def test_a_stale_error_json_is_removed_when_the_retry_succeeds(tmp_path, scenario):
    out = primed(tmp_path, scenario)
    d = sweep.run_dir(out, DAY, REF, seed=SEED)
    d.mkdir(parents=True)
    (d / "error.json").write_text(json.dumps({"error": "an earlier attempt failed"}))
    rows = sweep.execute([REF], [DAY], out, workers=1, seed=SEED, progress=False)
    assert rows[0]["status"] == "ok" and "an earlier attempt failed" in rows[0]["note"]
    assert not (d / "error.json").exists()


def test_same_label_strategies_get_their_own_folders_and_the_builtin_reference_is_the_norm(
        tmp_path, scenario):
    cases = sweep.select_cases(f"reference,{FAULTS}:Reference")
    assert [c.label for c in cases] == ["Reference", f"{FAULTS}:Reference"]
    assert [c.is_reference for c in cases] == [True, False]
    out = primed(tmp_path, scenario)
    rows = sweep.execute(cases, [DAY], out, workers=2, seed=SEED, progress=False)
    assert rows[0]["dir"] != rows[1]["dir"]
    assert rows[0]["x"] == 0.0 and rows[0]["y"] == 0.0  # the built-in one is the norm
    assert rows[1]["x"] != 0.0  # the user's Reference, which keeps its tanks hotter, is measured against it


def test_two_modules_with_one_class_name_are_two_cases():
    cases = sweep.select_cases("a.mod:Ctrl,b.mod:Ctrl")
    assert [c.label for c in cases] == ["a.mod:Ctrl", "b.mod:Ctrl"]
    assert len({sweep.run_dir("OUT", DAY, c) for c in cases}) == 2


# --------------------------------------------------------------------------- input

@pytest.mark.parametrize("args, message", [
    (["--strategies", ","], "names no strategy"),
    (["--strategies", "bogus"], "unknown strategy 'bogus'"),
    (["--strategies", "nosuch.module:Ctrl"], "module 'nosuch.module' not found"),
    (["--strategies", "clock_dhw", "--settings", '{"dleta_T": 3}'], "no setting 'dleta_T'"),
    (["--strategies", "clock_dhw", "--settings", '{"delta_T": 3}'], "varies itself"),
    (["--strategies", "reference", "--periods", "spring"], "spring"),
    (["--strategies", "reference", "--weather", "/nonexistent/w.epw"], "/nonexistent/w.epw"),
])
def test_bad_sweep_input_is_exit_2_before_any_work(tmp_path, capsys, args, message):
    out = tmp_path / "out"
    assert main(["neighborhood", "sweep", "--no-progress", "--output", str(out), *args]) == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert not (out / "scenarios").exists()  # nothing was built


@pytest.mark.parametrize("args", [["--workers", "0"], ["--seed", "-1"], ["--run-timeout", "-5"]])
def test_bad_numbers_are_refused_by_the_parser(tmp_path, capsys, args):
    with pytest.raises(SystemExit) as e:
        main(["neighborhood", "sweep", "--strategies", "reference", "--output", str(tmp_path), *args])
    assert e.value.code == 2 and args[0] in capsys.readouterr().err


def test_sweep_settings_are_applied_to_builtin_strategies():
    (case,) = sweep.select_cases("vgrid_var", {"V_lim": 250.0})[:1]
    assert case.settings == {"delta_T": 2, "V_lim": 250.0}


@pytest.mark.parametrize("command", ["sweep", "run", "scenario"])
def test_an_output_that_is_a_file_is_a_one_line_error(tmp_path, capsys, command):
    f = tmp_path / "file"
    f.write_text("x")
    extra = {"sweep": ["--strategies", "reference", "--periods", DAY],
             "run": ["--strategy", "reference", "--period", DAY],
             "scenario": ["--period", DAY]}[command]
    assert main(["neighborhood", command, *extra, "--output", str(f)]) == 2
    err = capsys.readouterr().err
    assert "is a file, not a folder" in err and len(err.strip().splitlines()) == 1


def test_run_with_an_unknown_strategy_or_setting_is_exit_2_before_the_scenario(tmp_path, capsys):
    assert main(["neighborhood", "run", "--strategy", "nosuch", "--period", DAY, "-o", str(tmp_path / "a")]) == 2
    assert main(["neighborhood", "run", "--strategy", "vgrid_var", "--settings", '{"Vlim": 250}',
                 "--period", DAY, "-o", str(tmp_path / "b")]) == 2
    err = capsys.readouterr().err
    assert "'nosuch'" in err and "'Vlim'" in err
    assert not (tmp_path / "a" / "scenario").exists() and not (tmp_path / "b" / "scenario").exists()


def test_run_with_a_scenario_folder_of_another_seed_is_refused(tmp_path, scenario, capsys):
    before = sorted(p.name for p in scenario.iterdir())
    assert main(["neighborhood", "run", "--strategy", "reference", "--period", DAY, "--seed", "7",
                 "--scenario", str(scenario), "-o", str(tmp_path / "r")]) == 2
    err = capsys.readouterr().err
    assert f"seed {SEED}" in err and "seed 7" in err
    assert sorted(p.name for p in scenario.iterdir()) == before  # nothing made inside it


def test_plot_day_on_a_corrupt_or_missing_npz_is_a_clear_error(reference_run, tmp_path, capsys):
    out, first = reference_run
    d = tmp_path / "run"
    shutil.copytree(first["dir"], d)
    (d / "timeseries.npz").write_bytes(b"PK\x03\x04 not a zip")
    assert main(["neighborhood", "plot-day", str(d), "-o", str(tmp_path / "a.png")]) == 2
    (d / "timeseries.npz").unlink()
    assert main(["neighborhood", "plot-day", str(d), "-o", str(tmp_path / "b.png")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 2 and "unreadable" in err[0] and "missing" in err[1]


# --------------------------------------------------------------------------- atomic writes

def test_a_failed_write_leaves_the_previous_file(tmp_path):
    p = tmp_path / "metrics.json"
    _atomic.write_json(p, {"a": 1})
    with pytest.raises(TypeError):
        _atomic.write_json(p, {"a": object()})
    with pytest.raises(RuntimeError):
        with _atomic.replacing(p) as f:
            f.write('{"half": ')
            raise RuntimeError("killed in the middle")
    assert json.loads(p.read_text()) == {"a": 1}
    assert [x.name for x in tmp_path.iterdir()] == ["metrics.json"]


def test_temporaries_of_dead_writers_are_cleared(tmp_path):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    (tmp_path / f".timeseries.npz.{dead.pid}.tmp").write_bytes(b"half")
    (tmp_path / f".metrics.json.{os.getppid()}.tmp").write_text("a live writer's")
    assert _atomic.remove_temporaries(tmp_path) == 1
    assert [x.name for x in tmp_path.iterdir()] == [f".metrics.json.{os.getppid()}.tmp"]
