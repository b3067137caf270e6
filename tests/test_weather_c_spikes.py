# SPDX-License-Identifier: BSD-3-Clause
"""N12 in the C weather reader (csrc/models/weather.c), the one pyctrl-sim uses: a one-hour
dry-bulb spike (more than SPIKE_K out and back) and hourly GHI or DNI at or above
IRRADIANCE_LIMIT are refused with exit 2 and the message pyctrl.weather gives for the same file
(file, line, field, value, limit), in EPW and .mos; a front, a sub-hourly table, the wrap from the
last row to the first and the real files are accepted.  The thresholds of weather.h are checked
against pyctrl.weather's, so the two readers keep one source of truth."""
import os
import re
import subprocess
from pathlib import Path

import pytest

from pyctrl import weather
from pyctrl.errors import SettingsError
from weather_edits import DNI_COLUMN, GHI_COLUMN, T_COLUMN, set_field, synthetic_year  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SIM = Path(os.environ.get("PYCTRL_SIM", ROOT / "build" / "csrc" / "sim" / "pyctrl-sim"))
WEATHER_H = ROOT / "csrc" / "models" / "weather.h"
WEATHER_DIR = ROOT.parent / "shared" / "data" / "weather"

needs_sim = pytest.mark.skipif(not SIM.is_file(), reason=f"pyctrl-sim not built ({SIM}; set PYCTRL_SIM)")

_year = synthetic_year
_set = set_field


def _sim(tmp_path, path):
    """pyctrl-sim's building model for one sample on the weather file ``path``."""
    return subprocess.run([str(SIM), "building", "--controller", "native:hysteresis", "--period", "900",
                           "--stop-time", "900", "--param", f"weather={path}", "--output", str(tmp_path / "out.csv")],
                          capture_output=True, text=True, timeout=120)


def _python_error(path):
    with pytest.raises(SettingsError) as info:
        weather.read(path, check_timing=False)
    return str(info.value)


def _refused_alike(tmp_path, path):
    """pyctrl-sim refuses ``path`` with exit 2 and, on one line, the text pyctrl.weather refuses it with."""
    expected = _python_error(path)
    r = _sim(tmp_path, path)
    assert r.returncode == 2, (r.returncode, r.stderr)
    assert f"pyctrl-sim: model building: {expected}\n" in r.stderr, f"C: {r.stderr!r}\nPython: {expected!r}"
    return r.stderr


def _accepted_alike(tmp_path, path):
    weather.read(path, check_timing=False)
    r = _sim(tmp_path, path)
    assert r.returncode == 0, (r.returncode, r.stderr)


# ------------------------------------------------------------------ refused


@needs_sim
@pytest.mark.parametrize("fmt", ["epw", "mos"])
def test_a_one_hour_spike_is_exit_2_naming_file_line_field_and_value(tmp_path, fmt):
    path = _year(tmp_path, fmt)
    line = _set(path, fmt, 2000, T_COLUMN[fmt], "65.0")
    err = _refused_alike(tmp_path, path)
    assert (f"weather file {path} line {line}: field {T_COLUMN[fmt]} (dry bulb temperature) = 65 degC is a "
            f"one-hour spike") in err and "K above the row before" in err, err
    assert "no station records more than 15 K out and back between neighbouring hours" in err, err
    # Downwards too, near the start of the year.
    path = _year(tmp_path, fmt, name="down")
    line = _set(path, fmt, 100, T_COLUMN[fmt], "-40.0")
    err = _refused_alike(tmp_path, path)
    assert re.search(rf"line {line}: field {T_COLUMN[fmt]} \(dry bulb temperature\) = -40 degC is a one-hour "
                     rf"spike, [0-9.]+ K below the row before", err), err


@needs_sim
@pytest.mark.parametrize("fmt", ["epw", "mos"])
@pytest.mark.parametrize("column, what", [(GHI_COLUMN, "global horizontal radiation"),
                                          (DNI_COLUMN, "direct normal radiation")], ids=["ghi", "dni"])
def test_hourly_irradiance_above_the_extraterrestrial_is_exit_2(tmp_path, fmt, column, what):
    path = _year(tmp_path, fmt)
    line = _set(path, fmt, 4500, column[fmt], "1499")  # inside the range check's [0, 1500]
    err = _refused_alike(tmp_path, path)
    assert (f"weather file {path} line {line}: field {column[fmt]} ({what}) = 1499 W/m2 is not below 1408 W/m2"
            in err), err


# ------------------------------------------------------------------ accepted


@needs_sim
@pytest.mark.parametrize("fmt", ["epw", "mos"])
def test_a_front_the_wrap_and_values_at_the_limits_are_weather(tmp_path, fmt):
    path = _year(tmp_path, fmt)
    for row in range(3000, 3004):  # a front: 20 K or more down within an hour, and it stays
        _set(path, fmt, row, T_COLUMN[fmt], "-15.0")
    # Exactly SPIKE_K out and back is not more than it.
    _set(path, fmt, 1000, T_COLUMN[fmt], "5.0")
    _set(path, fmt, 1001, T_COLUMN[fmt], "20.0")
    _set(path, fmt, 1002, T_COLUMN[fmt], "5.0")
    # The first and the last row are not compared with each other (a typical year joins two years).
    _set(path, fmt, 0, T_COLUMN[fmt], "45.0")
    _set(path, fmt, -1, T_COLUMN[fmt], "-30.0")
    _set(path, fmt, 5000, GHI_COLUMN[fmt], "1408")  # high, but below 1408.48
    _set(path, fmt, 5001, DNI_COLUMN[fmt], "1408")
    _accepted_alike(tmp_path, path)
    # Just beyond the limits is refused by both readers the same way.
    _set(path, fmt, 1001, T_COLUMN[fmt], "20.01")
    assert "20.01 degC is a one-hour spike, 15.0 K above" in _refused_alike(tmp_path, path)
    _set(path, fmt, 1001, T_COLUMN[fmt], "20.0")
    _set(path, fmt, 5001, DNI_COLUMN[fmt], "1408.5")
    assert "= 1408.5 W/m2 is not below 1408 W/m2" in _refused_alike(tmp_path, path)


@needs_sim
def test_a_sub_hourly_mos_may_exceed_the_hourly_irradiance_limit(tmp_path):
    """Minute values can be cloud-enhanced beyond the extraterrestrial value: only the range check's
    1500 W/m2 applies to tables finer than an hour."""
    rows = []
    for k in range(8):
        row = [str(900.0 * k), "5.0"] + ["0"] * 28
        row[8], row[9] = ("1450", "1450") if k == 4 else ("100", "100")
        rows.append("\t".join(row))
    path = tmp_path / "minutes.mos"
    path.write_text("\n".join(["#1", "double tab1(8,30)", "#LOCATION,X,,,s,0,50.0,4.0,1.0,0"] + rows) + "\n")
    _accepted_alike(tmp_path, path)


def _real_files():
    found = sorted(WEATHER_DIR.glob("*.epw")) + sorted(WEATHER_DIR.glob("*.mos"))  # besides the clone, if there
    for folder in (ROOT / "tests", ROOT / "python"):  # python/pyctrl/data/weather: the shipped Uccle year
        for p in sorted(folder.rglob("*.epw")) + sorted(folder.rglob("*.mos")):
            if p.read_bytes()[:2] in (b"#1", b"LO"):  # weather tables, not OpenModelica scripts
                found.append(p)
    return found


@needs_sim
def test_the_real_files_and_the_synthetic_years_pass(tmp_path):
    real = _real_files()
    for path in real:
        r = _sim(tmp_path, path)
        assert r.returncode == 0, (path, r.stderr)
    for seed in range(3):
        for fmt in ("epw", "mos"):
            _accepted_alike(tmp_path, _year(tmp_path, fmt, seed))
    assert any(p.parent == ROOT / "python" / "pyctrl" / "data" / "weather" for p in real)  # every clone has them


# ------------------------------------------------------------------ one source of truth


def _c_constants():
    """The #defines of weather.h, each evaluated as a number (a C constant expression of numbers,
    earlier defines and + - * / ( ) is also a Python one)."""
    text = re.sub(r"/\*.*?\*/", "", WEATHER_H.read_text(), flags=re.S)
    values = {}
    for name, expr in re.findall(r"^\s*#define\s+(PYCTRL_WEATHER_\w+)\s+(.+?)\s*$", text, flags=re.M):
        for known, v in values.items():
            expr = re.sub(rf"\b{known}\b", repr(v), expr)
        assert re.fullmatch(r"[0-9.eE+\-*/() ]+", expr), f"{name}: not a plain constant expression: {expr!r}"
        values[name] = float(eval(expr, {"__builtins__": {}}))  # digits and operators only, checked above
    return values


def test_the_c_thresholds_are_pyctrl_weathers():
    c = _c_constants()
    assert c["PYCTRL_WEATHER_SPIKE_K"] == weather.SPIKE_K
    assert c["PYCTRL_WEATHER_IRRADIANCE_LIMIT"] == weather.IRRADIANCE_LIMIT
    assert c["PYCTRL_WEATHER_SOLAR_CONSTANT"] == weather.SOLAR_CONSTANT
