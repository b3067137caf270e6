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


def test_state_abi():
    """The checkpoint calls (csrc/lib/state.c): new functions beside the four, never changes to them."""
    assert HEADER_PROTOS["pyctrl_get_state"] == _norm(
        "int pyctrl_get_state(pyctrl_controller *c, void **state, size_t *size)")
    assert HEADER_PROTOS["pyctrl_set_state"] == _norm(
        "int pyctrl_set_state(pyctrl_controller *c, const void *state, size_t size)")
    assert HEADER_PROTOS["pyctrl_state_free"] == _norm("void pyctrl_state_free(void *state)")


def _fmu_pointer_types():
    """The controller FMU binary calls libpyctrl through dlsym'ed pointers typed in ctrl_core.h."""
    text = (ROOT / "csrc" / "fmi" / "ctrl_core.h").read_text()
    text = re.sub(r"/\*.*?\*/", "", text, flags=re.S)
    out = {}
    for m in re.finditer(r"typedef\s+([^;]*?\b(pyctrl_\w+)_fn\s*\([^;]*\))\s*;", text):
        out[m.group(2)] = _norm(m.group(1).replace(m.group(2) + "_fn", m.group(2)))
    return out


def test_controller_fmu_pointer_types_match_header():
    types = _fmu_pointer_types()
    assert set(types) >= {"pyctrl_new", "pyctrl_exchange", "pyctrl_last_error", "pyctrl_free",
                          "pyctrl_get_state", "pyctrl_set_state", "pyctrl_state_free"}
    for name, proto in types.items():
        assert proto == HEADER_PROTOS.get(name), f"ctrl_core.h types {name} as {proto!r}, pyctrl.h has " \
                                                 f"{HEADER_PROTOS.get(name)!r}"
