# SPDX-License-Identifier: BSD-3-Clause
"""One source of truth for the C API seen from Python: every function that the cffi
declarations (ABI mode, which trusts them) or the ctypes test harness declare must be
in a header of csrc/include with the same signature."""
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
HEADERS = sorted((ROOT / "csrc" / "include").glob("*.h"))


def _norm(decl):
    decl = re.sub(r"\bPYCTRL_\w*API\b", "", decl)
    decl = re.sub(r"\s+", " ", decl).strip()
    decl = re.sub(r"\s*([(),*])\s*", r"\1", decl)
    return decl.rstrip(";")


def _prototypes(text):
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    text = re.sub(r"//[^\n]*", "", text)
    text = re.sub(r"^\s*#.*$", "", text, flags=re.M)
    out = {}
    for m in re.finditer(r"([A-Za-z_][\w\s\*]*?\b(pyctrl_\w+)\s*\([^;{]*\))\s*;", text):
        out[m.group(2)] = _norm(m.group(1))
    return out


HEADER_PROTOS = {}
for h in HEADERS:
    HEADER_PROTOS.update(_prototypes(h.read_text()))


def _cdefs():
    import importlib
    # importlib: the package attribute pyctrl.simulate may be the function
    simulate = importlib.import_module("pyctrl.simulate")
    feeder = importlib.import_module("pyctrl.neighborhood.feeder")
    return {"pyctrl.simulate": simulate._CDEF, "pyctrl.neighborhood.feeder": feeder._CDEF}


@pytest.mark.parametrize("who", ["pyctrl.simulate", "pyctrl.neighborhood.feeder"])
def test_cdef_matches_headers(who):
    declared = _prototypes(_cdefs()[who])
    assert declared, f"no declarations parsed from {who}"
    for name, proto in declared.items():
        assert name in HEADER_PROTOS, f"{who} declares {name}, which no header in csrc/include has"
        assert proto == HEADER_PROTOS[name], f"{who}: {proto!r} differs from the header's {HEADER_PROTOS[name]!r}"


def test_checker_catches_a_changed_signature():
    bad = _cdefs()["pyctrl.simulate"].replace("double rtol,", "float rtol,")
    protos = _prototypes(bad)
    assert protos["pyctrl_sim_run"] != HEADER_PROTOS["pyctrl_sim_run"]


def test_core_abi_is_the_issue_text():
    """The four functions of pyctrl.h, exactly as other programs call them."""
    assert HEADER_PROTOS["pyctrl_new"] == _norm(
        "pyctrl_controller *pyctrl_new(const char *target, const char *settings, int nu, int ny)")
    assert HEADER_PROTOS["pyctrl_exchange"] == _norm(
        "int pyctrl_exchange(pyctrl_controller *c, double time, const double *u, int nu, double *y, int ny)")
    assert HEADER_PROTOS["pyctrl_last_error"] == _norm("const char *pyctrl_last_error(void)")
    assert HEADER_PROTOS["pyctrl_free"] == _norm("void pyctrl_free(pyctrl_controller *c)")
