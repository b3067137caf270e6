# SPDX-License-Identifier: BSD-3-Clause
"""pyctrl-sim, the CVODE harness, as a program: arguments, exit statuses,
CSV and .mat results, the room with native:hysteresis, Python controllers
(same trajectory as native, failures, printing, Ctrl-C).

The binary is $PYCTRL_SIM if set (a build tree; the source-tree python/ is
then put first on the embedded interpreter's path), else the one installed
in the pyctrl package (pyctrl/_lib/pyctrl-sim).  Every file goes to tmp_path;
the processes run in an empty folder that must stay empty.
"""
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest

from children import default_signals

REPO = Path(__file__).resolve().parent.parent
WEEK = 604800
PERIOD = 900


def _find_binary():
    env = os.environ.get("PYCTRL_SIM")
    if env:
        return Path(env).resolve(), True
    try:
        import pyctrl
    except ImportError:
        return None, False
    return Path(os.path.dirname(pyctrl.__file__)) / "_lib" / "pyctrl-sim", False


SIM, FROM_BUILD_TREE = _find_binary()

pytestmark = pytest.mark.skipif(
    SIM is None or not SIM.is_file(),
    reason=f"pyctrl-sim not found ({SIM}); set PYCTRL_SIM=<build>/csrc/sim/pyctrl-sim or pip install .")


@pytest.fixture
def cwd(tmp_path):
    """An empty working directory for the process; checked to stay empty."""
    d = tmp_path / "cwd"
    d.mkdir()
    yield d
    assert list(d.iterdir()) == [], "pyctrl-sim wrote into its working directory"


def _env(extra_paths=()):
    env = dict(os.environ)
    parts = [str(p) for p in extra_paths]
    if FROM_BUILD_TREE:
        parts.append(str(REPO / "python"))
    parts += [p for p in env.get("PYTHONPATH", "").split(os.pathsep) if p]
    env["PYTHONPATH"] = os.pathsep.join(parts)
    return env


def run(cwd, *args, extra_paths=(), timeout=120):
    return subprocess.run([str(SIM), *map(str, args)], cwd=cwd, env=_env(extra_paths), capture_output=True,
                          text=True, timeout=timeout)


def room_args(output, controller="native:hysteresis", period=PERIOD, stop=WEEK, *extra):
    return ["room", "--controller", controller, "--period", period, "--stop-time", stop, "--output", output,
            *extra]


def read_csv(path):
    text = Path(path).read_text()
    assert text.endswith("\n"), "every row is complete"
    lines = text.splitlines()
    names = lines[0].split(",")
    data = np.array([[float(v) for v in line.split(",")] for line in lines[1:]], dtype=float)
    return names, data.reshape(len(lines) - 1, len(names))


def mat_strings(a):
    # binTrans: one name per column of the char matrix
    return ["".join(col).rstrip() for col in np.asarray(a).T]


def check_hysteresis(names, data, low=20.0, high=21.0, initial=0.0):
    """y at each post-exchange row follows the law for that row's T_a."""
    Ta, y = data[:, names.index("T_a")], data[:, names.index("y")]
    prev = initial
    for t, a, b in zip(data[:, 0], Ta, y):
        want = 1.0 if a < low else 0.0 if a > high else prev
        assert b == want, f"t={t}: T_a={a} gives y={b}, expected {want}"
        prev = b


@pytest.fixture
def controllers(tmp_path):
    """Python controllers for the failure/printing/interrupt cases, as a module in tmp_path."""
    d = tmp_path / "ctrl"
    d.mkdir()
    (d / "simcli_ctrl.py").write_text(textwrap.dedent("""
        import sys, time

        class FailAt:
            def __init__(self, at=9000.0):
                self.at = at
            def exchange(self, t, u):
                if t >= self.at:
                    raise RuntimeError(f"sensor broke at t={t}")
                return [1.0 if u[0] < 20.0 else 0.0]

        class Chatty:
            '''The hysteresis of the brief, printing to stdout at every exchange.'''
            def __init__(self):
                self.on = False
            def exchange(self, t, u):
                print(f"Chatty: t={t} u={u[0]} 1,2,3,not,a,row", flush=True)
                sys.stdout.write("no newline here ")
                if u[0] < 20.0:
                    self.on = True
                elif u[0] > 21.0:
                    self.on = False
                return [1.0 if self.on else 0.0]

        class Slow:
            def __init__(self, sleep=0.01):
                self.sleep = sleep
            def exchange(self, t, u):
                time.sleep(self.sleep)
                return [0.0]
    """))
    return d


# --------------------------------------------------------------- informational

def test_help_and_list_models(cwd):
    r = run(cwd, "--help")
    assert r.returncode == 0
    assert "usage: pyctrl-sim MODEL --controller TARGET" in r.stdout
    r = run(cwd, "--list-models")
    assert r.returncode == 0
    assert "room" in r.stdout.split()


def test_describe_room(cwd):
    r = run(cwd, "room", "--describe")
    assert r.returncode == 0, r.stderr
    d = json.loads(r.stdout)
    assert d["name"] == "room"
    assert d["measurements"] == ["T_a"] and d["commands"] == ["y"]
    by = {(v["causality"], v["name"]): v for v in d["variables"]}
    assert by[("parameter", "C_a")]["start"] == 2.0e6 and by[("parameter", "C_a")]["unit"] == "J/K"
    assert by[("parameter", "t_shift")]["start"] == 32400
    assert by[("parameter", "Q_h")]["start"] == 3000
    assert by[("state", "T_a")]["start"] == 18
    assert by[("input", "y")]["start"] == 0
    assert by[("output", "T_out")]["start"] is None
    assert {n for c, n in by if c == "output"} == {"T_a", "T_w", "T_out", "Q"}


# ------------------------------------------------------------------ bad input

OUT = "{out}"
OK = ["--controller", "native:hysteresis", "--period", "900", "--stop-time", "3600", "--output", OUT]


def with_opt(option, value):
    """The valid room arguments with option replaced by value."""
    args = ["room"] + list(OK)
    if option in args:
        args[args.index(option) + 1] = value
    else:
        args += [option, value]
    return args


BAD = [
    (["nope"] + OK, 'unknown model "nope"'),
    (["room"] + OK + ["--frobnicate", "1"], 'unknown option "--frobnicate"'),
    (["room"] + OK + ["--period"], "--period needs a value"),
    (["room"] + OK + ["--output"], "--output needs a value"),
    (with_opt("--period", "abc"), '--period expects a finite number, got "abc"'),
    (with_opt("--stop-time", "1e400"), '--stop-time expects a finite number, got "1e400"'),
    (with_opt("--start-time", "nan"), '--start-time expects a finite number, got "nan"'),
    (with_opt("--rtol", "1e-6x"), '--rtol expects a finite number, got "1e-6x"'),
    (with_opt("--period", "0"), "--period must be > 0, got 0"),
    (with_opt("--period", "-1"), "--period must be > 0, got -1"),
    (with_opt("--start-time", "4000"), "--start-time 4000 is after --stop-time 3600"),
    (with_opt("--param", "C_x=1"), 'has no parameter "C_x"'),
    (with_opt("--param", "C_a=warm"), '--param C_a: value "warm" is not a finite number'),
    (with_opt("--param", "C_a"), '--param expects name=value, got "C_a"'),
    (with_opt("--controller", "native:nothing"), 'unknown native controller "native:nothing"'),
    (with_opt("--rtol", "0"), "--rtol must be > 0, got 0"),
]


@pytest.mark.parametrize("args,message", BAD, ids=[m for _, m in BAD])
def test_bad_input_exits_2(cwd, tmp_path, args, message):
    out = tmp_path / "r.csv"
    argv = [str(out) if a == OUT else a for a in args]
    r = run(cwd, *argv)
    assert r.returncode == 2, (argv, r.returncode, r.stderr)
    assert message in r.stderr, r.stderr
    assert r.stdout == ""
    assert not out.exists(), "nothing is written for bad input"


def test_output_directory_must_exist(cwd, tmp_path):
    out = tmp_path / "no-such-dir" / "r.csv"
    r = run(cwd, *room_args(out))
    assert r.returncode == 2
    assert f"--output {out}: cannot create" in r.stderr and "No such file or directory" in r.stderr


@pytest.mark.parametrize("missing", ["--controller", "--period", "--stop-time", "--output"])
def test_missing_required_option(cwd, tmp_path, missing):
    args = room_args(tmp_path / "r.csv")
    i = args.index(missing)
    del args[i:i + 2]
    r = run(cwd, *args)
    assert r.returncode == 2
    assert f"missing {missing}" in r.stderr


def test_missing_model_and_unknown_extension(cwd, tmp_path):
    r = run(cwd, "--controller", "native:hysteresis", "--period", "1", "--stop-time", "1")
    assert r.returncode == 2 and "missing MODEL" in r.stderr
    r = run(cwd, *room_args(tmp_path / "r.txt"))
    assert r.returncode == 2 and "use a .csv or .mat" in r.stderr


# ------------------------------------------------------------ results: room

def test_room_week_csv_native(cwd, tmp_path):
    out = tmp_path / "room.csv"
    t0 = time.perf_counter()
    r = run(cwd, *room_args(out))
    elapsed = time.perf_counter() - t0
    assert r.returncode == 0, r.stderr
    assert r.stdout == "", "results never go to stdout"
    names, d = read_csv(out)
    assert names == ["time", "T_a", "T_w", "T_out", "Q", "y"]
    assert d.shape == (WEEK // PERIOD + 1, 6)
    np.testing.assert_array_equal(d[:, 0], np.arange(0, WEEK + 1, PERIOD))
    Ta, y = d[:, 1], d[:, 5]
    # Heats up from 18 degC with the heater on from the first sample ...
    assert Ta[0] == 18.0 and y[0] == 1.0
    first_off = int(np.argmax(y == 0.0))
    assert np.all(np.diff(Ta[:first_off + 1]) > 0) and Ta[first_off] > 21.0
    # ... then switches between the 20/21 degC band for the rest of the week.
    check_hysteresis(names, d)
    late = Ta[d[:, 0] >= 86400]
    assert 18.5 < late.min() < 20.0 and 21.0 < late.max() < 22.5
    switch = np.flatnonzero(np.diff(y) != 0) + 1
    assert len(switch) > 50
    assert np.all(Ta[switch][y[switch] == 1.0] < 20.0) and np.all(Ta[switch][y[switch] == 0.0] > 21.0)
    np.testing.assert_array_equal(d[:, 4], 3000.0 * y)
    t = d[:, 0]
    np.testing.assert_allclose(d[:, 3], 5 + 5 * np.sin(2 * np.pi * (t - 32400) / 86400), rtol=0, atol=1e-12)
    assert elapsed < 5.0


def test_stats_timing_at_60s(cwd, tmp_path):
    out = tmp_path / "room60.csv"
    r = run(cwd, *room_args(out, period=60), "--stats")
    assert r.returncode == 0, r.stderr
    assert "10081 rows, 10081 exchanges" in r.stderr
    seconds = float(r.stderr.rsplit(",", 1)[1].split()[0])
    assert seconds < 0.5, f"a week at 60 s with native:hysteresis took {seconds} s"
    names, d = read_csv(out)
    assert d.shape == (10081, 6)
    check_hysteresis(names, d)


def test_param_override_and_start_time(cwd, tmp_path):
    out = tmp_path / "p.csv"
    r = run(cwd, "room", "--controller", "native:hysteresis", "--period", "300", "--start-time", "100",
            "--stop-time", "1000", "--param", "Q_h=0", "--param=T_a_start=19.5", f"--output={out}")
    assert r.returncode == 0, r.stderr
    names, d = read_csv(out)
    np.testing.assert_array_equal(d[:, 0], [100, 400, 700, 1000])
    assert d[0, 1] == 19.5
    assert np.all(d[:, names.index("Q")] == 0.0) and np.all(d[:, names.index("y")] == 1.0)
    assert np.all(np.diff(d[:, 1]) < 0), "no heater power: the room cools"


def test_stop_time_between_samples_gets_a_row(cwd, tmp_path):
    out = tmp_path / "s.csv"
    r = run(cwd, *room_args(out, period=300, stop=1000))
    assert r.returncode == 0, r.stderr
    names, d = read_csv(out)
    np.testing.assert_array_equal(d[:, 0], [0, 300, 600, 900, 1000])
    assert d[4, 5] == d[3, 5], "y is held after the last sample"


def test_mat_matches_csv(cwd, tmp_path):
    sio = pytest.importorskip("scipy.io")
    csv, mat = tmp_path / "room.csv", tmp_path / "room.mat"
    assert run(cwd, *room_args(csv, "native:hysteresis", PERIOD, WEEK, "--param", "R_ao=0.025")).returncode == 0
    r = run(cwd, *room_args(mat, "native:hysteresis", PERIOD, WEEK, "--param", "R_ao=0.025"))
    assert r.returncode == 0, r.stderr
    assert not Path(str(mat) + ".tmp").exists()
    m = sio.loadmat(str(mat), chars_as_strings=False)
    assert ["".join(row).rstrip() for row in m["Aclass"]] == ["Atrajectory", "1.1", "", "binTrans"]
    names = mat_strings(m["name"])
    desc = mat_strings(m["description"])
    cnames, cdata = read_csv(csv)
    nser = len(cnames)
    assert names[:nser] == cnames
    assert names[nser:] == ["C_a", "C_w", "R_aw", "R_ao", "R_wo", "Q_h", "T_out_mean", "T_out_amp", "t_shift",
                            "T_a_start", "T_w_start"]
    assert desc[names.index("Q_h")] == "Heater power"
    info = m["dataInfo"]
    assert info.shape == (4, len(names))
    assert list(info[:, 0]) == [0, 1, 0, -1]
    assert all(info[0, 1:nser] == 2) and list(info[1, 1:nser]) == list(range(2, nser + 1))
    assert all(info[0, nser:] == 1) and list(info[1, nser:]) == list(range(2, len(names) - nser + 2))
    d1, d2 = m["data_1"], m["data_2"]
    assert d1.shape == (1 + 11, 2) and list(d1[0]) == [0.0, WEEK]
    assert d1[1 + names.index("R_ao") - nser, 0] == 0.025 and d1[1 + names.index("C_a") - nser, 1] == 2e6
    assert d2.shape == (nser, WEEK // PERIOD + 1)
    np.testing.assert_array_equal(d2.T, cdata)  # %.17g in the CSV round-trips exactly

    # How a result reader (DyMat, buildingspy) finds a variable: via dataInfo.
    def var(name):
        blk, row = info[0, names.index(name)], info[1, names.index(name)]
        return (d2 if blk in (0, 2) else d1)[row - 1]
    np.testing.assert_array_equal(var("T_a"), cdata[:, 1])
    assert var("Q_h")[0] == 3000.0


# ------------------------------------------------------ Python controllers

def test_python_hysteresis_matches_native(cwd, tmp_path):
    settings = '{"low": 20.0, "high": 21.0, "initial": false}'
    nat, py = tmp_path / "native.csv", tmp_path / "python.csv"
    r = run(cwd, *room_args(nat), "--settings", settings)
    assert r.returncode == 0, r.stderr
    r = run(cwd, *room_args(py, "pyctrl.controllers:Hysteresis"), "--settings", settings)
    assert r.returncode == 0, r.stderr
    n_names, n = read_csv(nat)
    p_names, p = read_csv(py)
    assert n_names == p_names and n.shape == p.shape
    y = n_names.index("y")
    switch_n = n[1:, 0][np.diff(n[:, y]) != 0]
    switch_p = p[1:, 0][np.diff(p[:, y]) != 0]
    np.testing.assert_array_equal(switch_n, switch_p)
    assert len(switch_n) > 50
    np.testing.assert_allclose(p, n, rtol=0, atol=1e-6)


def test_python_settings_reach_the_controller(cwd, tmp_path):
    out = tmp_path / "band.csv"
    r = run(cwd, *room_args(out, "pyctrl.controllers:Hysteresis", PERIOD, 2 * 86400),
            "--settings", '{"low": 18.5, "high": 19.0, "initial": true}')
    assert r.returncode == 0, r.stderr
    names, d = read_csv(out)
    check_hysteresis(names, d, low=18.5, high=19.0, initial=1.0)
    assert d[d[:, 0] >= 86400, 1].max() < 20.5


def test_python_failure_exit_1_keeps_rows(cwd, tmp_path, controllers):
    for ext in ("csv", "mat"):
        out = tmp_path / f"fail.{ext}"
        r = run(cwd, *room_args(out, "simcli_ctrl:FailAt"), extra_paths=[controllers])
        assert r.returncode == 1, r.stderr
        assert "sensor broke at t=9000" in r.stderr
        assert "RuntimeError" in r.stderr and "simcli_ctrl.py" in r.stderr, "the full pyctrl_last_error() text"
        assert "controller simcli_ctrl:FailAt failed at t=9000" in r.stderr
        if ext == "csv":
            names, d = read_csv(out)
            t = d[:, 0]
        else:
            sio = pytest.importorskip("scipy.io")
            t = sio.loadmat(str(out), chars_as_strings=False)["data_2"][0]
        # the rows up to the failure stay: samples 0 ... 8100
        np.testing.assert_array_equal(t, np.arange(0, 9000, PERIOD))


def test_python_import_failure_exit_1(cwd, tmp_path):
    r = run(cwd, *room_args(tmp_path / "x.csv", "no_such_module_for_simcli:Thing"))
    assert r.returncode == 1
    assert "no_such_module_for_simcli" in r.stderr


def test_python_stdout_does_not_corrupt_results(cwd, tmp_path, controllers):
    nat, chatty = tmp_path / "native.csv", tmp_path / "chatty.csv"
    assert run(cwd, *room_args(nat, stop=86400)).returncode == 0
    r = run(cwd, *room_args(chatty, "simcli_ctrl:Chatty", PERIOD, 86400), extra_paths=[controllers])
    assert r.returncode == 0, r.stderr
    assert "Chatty: t=0.0" in r.stdout, "the controller's prints go to stdout ..."
    assert chatty.read_bytes() == nat.read_bytes(), "... and never into the result file"


@pytest.mark.parametrize("sig,ext", [(signal.SIGINT, "csv"), (signal.SIGTERM, "csv"), (signal.SIGINT, "mat")])
def test_signal_stops_cleanly(cwd, tmp_path, controllers, sig, ext):
    out = tmp_path / f"slow.{ext}"
    # The .mat file only appears at the end, so for it wait 2 s instead.
    p = subprocess.Popen([str(SIM), *map(str, room_args(out, "simcli_ctrl:Slow", 60, WEEK))], cwd=cwd,
                         env=_env([controllers]), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                         preexec_fn=default_signals)
    try:
        deadline = time.monotonic() + 30
        while time.monotonic() < deadline:
            if ext == "csv" and out.exists() and out.read_text().count("\n") > 20:
                break
            if ext == "mat" and time.monotonic() > deadline - 28:
                break
            time.sleep(0.05)
        assert p.poll() is None, "still running when signalled"
        p.send_signal(sig)
        stdout, stderr = p.communicate(timeout=30)
    finally:
        if p.poll() is None:
            p.kill()
            p.wait()
    assert p.returncode == 130, stderr
    assert "stopped on request" in stderr
    if ext == "csv":
        names, d = read_csv(out)
        t = d[:, 0]
    else:
        sio = pytest.importorskip("scipy.io")
        assert not Path(str(out) + ".tmp").exists()
        t = sio.loadmat(str(out), chars_as_strings=False)["data_2"][0]
    assert 5 < len(t) < 10081
    np.testing.assert_array_equal(t, np.arange(len(t)) * 60.0)
