# SPDX-License-Identifier: BSD-3-Clause
"""The Buildings drop-in (csrc/buildings, pyctrl.buildings) without a Modelica tool.

The library is loaded with ctypes and called as Buildings' pythonWrapper.c
calls it, with a ModelicaFormatError that records the message instead of
stopping.  libpyctrl then uses this process's interpreter.  The calls and
the expected values of Buildings' own examples (testFunctions.py, copied
semantics, not the file) come first, then the rules, the errors, sys.path,
the start-up without numpy, and the `pyctrl buildings` command.  The
OpenModelica runs are in tests/test_buildings_omc.py.
"""
import ctypes
import os
import subprocess
import sys
from pathlib import Path

import pytest

from conftest import pyctrl_child_env

ROOT = Path(__file__).resolve().parent.parent
FIXTURES = Path(__file__).resolve().parent / "fixtures"
MODULE = b"pyctrl_fixtures.buildings_funcs"

ERROR = ctypes.CFUNCTYPE(None, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p)


def _library():
    from pyctrl.buildings._install import InstallError, built_library

    try:
        return built_library("libModelicaBuildingsPython_3_12.so")
    except InstallError as e:
        pytest.fail(str(e))


class DropIn:
    """The three C functions, and the messages ModelicaFormatError got."""

    def __init__(self, path):
        self.lib = ctypes.CDLL(str(path))
        self.lib.initPythonMemory.restype = ctypes.c_void_p
        self.lib.freePythonMemory.argtypes = [ctypes.c_void_p]
        f = self.lib.pythonExchangeValuesNoModelica
        d, i, s, z = ctypes.POINTER(ctypes.c_double), ctypes.POINTER(ctypes.c_int), ctypes.POINTER(ctypes.c_char_p), \
            ctypes.c_size_t
        f.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p, d, z, d, z, i, z, i, z, s, z, ERROR,
                      ctypes.c_void_p, ctypes.c_int]
        self.messages = []

        # ModelicaFormatError(fmt, function, module, text): the drop-in always passes these three.
        @ERROR
        def record(fmt, function, module, text):
            self.messages.append((fmt % (function, module, text)).decode())

        self._record = record  # kept alive as long as the library may call it

    def new(self):
        return self.lib.initPythonMemory()

    def free(self, obj):
        self.lib.freePythonMemory(obj)

    def call(self, obj, function, dbl=(), ints=(), strs=(), n_dbl_rea=0, n_int_rea=0, pass_object=False,
             module=MODULE, python_path=None):
        """(doubles read, ints read, message or None)."""
        dw = (ctypes.c_double * max(1, len(dbl)))(*dbl)
        iw = (ctypes.c_int * max(1, len(ints)))(*ints)
        sw = (ctypes.c_char_p * max(1, len(strs)))(*[x.encode() for x in strs])
        dr = (ctypes.c_double * max(1, n_dbl_rea))(*([-7.0] * max(1, n_dbl_rea)))
        ir = (ctypes.c_int * max(1, n_int_rea))(*([-7] * max(1, n_int_rea)))
        path = str(FIXTURES) if python_path is None else python_path
        before = len(self.messages)
        self.lib.pythonExchangeValuesNoModelica(module, function.encode(), path.encode(), dw, len(dbl), dr,
                                                n_dbl_rea, iw, len(ints), ir, n_int_rea, sw, len(strs),
                                                self._record, obj, 1 if pass_object else 0)
        msg = self.messages[before] if len(self.messages) > before else None
        return list(dr), list(ir), msg


@pytest.fixture(scope="module")
def dropin():
    return DropIn(_library())


# Buildings' testFunctions.py, rewritten for these tests under another name.
TEST_FUNCTIONS = '''
def r1_r1(xR):
    return 2.*xR
def r2_r1(xR):
    return xR[0] * xR[1]
def r1_r2(xR):
    return [xR, 2.*xR]
def i1_i1(xI):
    return 2*xI
def i1_i2(xI):
    return [xI, 2*xI]
def r1i1_r2(xR, xI):
    return [2.*xR, 2.*float(xI)]
def s2_r1(xS):
    with open(xS[0] + "." + xS[1]) as f:
        return float(f.readline())
def r1i1_r2i1(xR, xI):
    return [[2.*xR, 2.*float(xI)], int(3)]
def r1_r1PassPythonObject(xR, obj):
    if obj is None:
        obj = {"a": xR, "b": 1}
    else:
        obj["a"] = obj["a"] + xR
        obj["b"] = obj["b"] + 10
    return [obj["a"] + obj["b"], obj]
'''


@pytest.fixture(scope="module")
def examples_dir(tmp_path_factory):
    d = tmp_path_factory.mktemp("bpy")
    (d / "bldg_test_functions.py").write_text(TEST_FUNCTIONS)
    return d


def test_buildings_exchange_example_values(dropin, examples_dir, tmp_path):
    """The calls and checks of Buildings.Utilities.IO.Python_3_12.Functions.Examples.Exchange."""
    kw = dict(module=b"bldg_test_functions", python_path=str(examples_dir))

    def call(*a, **k):
        k.update(kw)
        r, i, msg = dropin.call(dropin.new(), *a, **k)
        assert msg is None, msg
        return r, i

    assert call("r1_r1", dbl=[2.0], n_dbl_rea=1)[0] == [4.0]
    assert call("r2_r1", dbl=[2.0, 3.0], n_dbl_rea=1)[0] == [6.0]
    assert call("r1_r2", dbl=[2.0], n_dbl_rea=2)[0] == [2.0, 4.0]
    assert call("i1_i1", ints=[3], n_int_rea=1) == ([0.0], [6])  # the unread double is zeroed
    assert call("i1_i2", ints=[2], n_int_rea=2)[1] == [2, 4]
    assert call("r1i1_r2", dbl=[0.3], ints=[2], n_dbl_rea=2)[0] == [0.6, 4.0]
    (tmp_path / "num.txt").write_text("1.23\n")
    assert call("s2_r1", strs=[str(tmp_path / "num"), "txt"], n_dbl_rea=1)[0] == [1.23]
    assert call("r1i1_r2i1", dbl=[0.3], ints=[2], n_dbl_rea=2, n_int_rea=1) == ([0.6, 4.0], [3])
    # ExchangeWithPassPythonObject: the same object twice, the second call with the first result.
    obj = dropin.new()
    r1, _, msg = dropin.call(obj, "r1_r1PassPythonObject", dbl=[2.0], n_dbl_rea=1, pass_object=True, **kw)
    assert (r1, msg) == ([3.0], None)
    r2, _, msg = dropin.call(obj, "r1_r1PassPythonObject", dbl=r1, n_dbl_rea=1, pass_object=True, **kw)
    assert (r2, msg) == ([16.0], None)
    dropin.free(obj)


def test_object_is_none_first_then_kept_and_freed(dropin):
    from pyctrl.buildings import _adapter

    obj = dropin.new()
    for n in range(1, 6):
        r, _, msg = dropin.call(obj, "counter", dbl=[0.0], n_dbl_rea=3, pass_object=True)
        assert msg is None and r[0] == n
    assert len(_adapter._STATES) >= 1
    before = len(_adapter._STATES)
    dropin.free(obj)
    assert len(_adapter._STATES) == before - 1, "freePythonMemory left the Python state behind"


def test_state_survives_new_strings(dropin):
    """Strings travel in the controller's settings: a new string makes a new controller, same Python state."""
    obj = dropin.new()
    seen = []
    for s in ("a", "bb", "bb", "cccc", "a"):
        r, _, msg = dropin.call(obj, "count_with_string", strs=[s], n_dbl_rea=2, pass_object=True)
        assert msg is None, msg
        seen.append(r)
    assert seen == [[1.0, 1.0], [2.0, 2.0], [3.0, 2.0], [4.0, 4.0], [5.0, 1.0]]
    dropin.free(obj)


def test_error_has_traceback(dropin):
    obj = dropin.new()
    for _ in range(2):
        r, _, msg = dropin.call(obj, "raise_at_third", dbl=[1.5], n_dbl_rea=1, pass_object=True)
        assert msg is None and r == [1.5]
    r, _, msg = dropin.call(obj, "raise_at_third", dbl=[1.5], n_dbl_rea=1, pass_object=True)
    assert r == [-7.0], "the outputs must be left alone after a failure"
    assert msg is not None
    assert 'Python function "raise_at_third" of module "pyctrl_fixtures.buildings_funcs"' in msg
    assert "Traceback (most recent call last):" in msg
    assert "buildings_funcs.py" in msg and "in _deeper" in msg
    assert "ValueError: failed on purpose at the third call (x=1.5)" in msg
    assert "_adapter.py" not in msg, "pyctrl's own frames must not be shown"
    dropin.free(obj)


def test_missing_module_and_function(dropin):
    _, _, msg = dropin.call(dropin.new(), "f", dbl=[1.0], n_dbl_rea=1, module=b"no_such_module_xyz")
    assert "cannot import module 'no_such_module_xyz'" in msg and "Traceback" not in msg
    _, _, msg = dropin.call(dropin.new(), "no_such_function", dbl=[1.0], n_dbl_rea=1)
    assert "has no function 'no_such_function'" in msg


@pytest.mark.parametrize("what, n_dbl_rea, expected", [
    ("tuple", 2, "Modelica declares 2 double values to return, but Python returned (1.0, 2.0)"),
    ("short", 2, "but Python returned a list of 1"),
    ("str", 1, "returned '1.0' where one double value was expected"),
    ("big", 1, None),    # an int is a double for Buildings
    ("bool", 1, None),   # and so is a bool
    ("nan", 1, None),    # NaN goes through, as in Buildings
])
def test_return_rules(dropin, what, n_dbl_rea, expected):
    r, _, msg = dropin.call(dropin.new(), "returns", dbl=[0.0], strs=[what], n_dbl_rea=n_dbl_rea)
    if expected is None:
        assert msg is None, msg
    else:
        assert msg is not None and expected in msg, msg


def test_integer_rules(dropin):
    _, i, msg = dropin.call(dropin.new(), "returns", dbl=[0.0], strs=["int"], n_int_rea=1)
    assert (i, msg) == ([3], None)
    _, _, msg = dropin.call(dropin.new(), "returns", dbl=[0.0], strs=["big"], n_int_rea=1)
    assert "does not fit a Modelica Integer" in msg
    _, _, msg = dropin.call(dropin.new(), "twice", dbl=[1.0], n_int_rea=1)
    assert "where one integer value was expected" in msg


def test_two_kinds_need_a_list_of_two(dropin):
    _, _, msg = dropin.call(dropin.new(), "counter", dbl=[0.0], n_dbl_rea=3)
    assert "not a list" not in (msg or "")
    assert msg is not None  # counter returns [[...], state]: a list of 2, but 3 doubles declared and no object
    _, _, msg = dropin.call(dropin.new(), "scalar_with_object", dbl=[1.0], n_dbl_rea=1, pass_object=True)
    assert "which is not a list" in msg


def test_sys_path_is_set_once(dropin, tmp_path):
    """Each PYTHONPATH entry goes to the front in turn (the last first), and sys.path does not grow per call."""
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir(), b.mkdir()
    path = f"{a}:{FIXTURES}:{b}"
    obj = dropin.new()
    lengths = []
    for _ in range(200):
        r, _, msg = dropin.call(obj, "argv_and_path", dbl=[0.0], n_dbl_rea=2, python_path=path)
        assert msg is None, msg
        lengths.append(r[1])
    assert len(set(lengths)) == 1
    assert sys.path[:3] == [str(b), str(FIXTURES), str(a)]
    dropin.free(obj)


def test_first_call_imports_no_numpy(tmp_path):
    """A C host would start Python without numpy; checked here in a fresh Python process."""
    code = (
        "import ctypes, sys\n"
        f"lib = ctypes.CDLL({str(_library())!r})\n"
        "lib.initPythonMemory.restype = ctypes.c_void_p\n"
        "E = ctypes.CFUNCTYPE(None, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p)\n"
        "err = E(lambda *a: print('ERROR', a))\n"
        "d = (ctypes.c_double * 1)(2.0); r = (ctypes.c_double * 1)(); i = (ctypes.c_int * 1)()\n"
        "s = (ctypes.c_char_p * 1)(b'')\n"
        "f = lib.pythonExchangeValuesNoModelica\n"
        "f.argtypes = [ctypes.c_char_p, ctypes.c_char_p, ctypes.c_char_p] + [ctypes.c_void_p, ctypes.c_size_t] * 5"
        " + [E, ctypes.c_void_p, ctypes.c_int]\n"
        f"f(b'pyctrl_fixtures.buildings_funcs', b'twice', {str(FIXTURES)!r}.encode(), d, 1, r, 1, i, 0, i, 0, s, 0,"
        " err, lib.initPythonMemory(), 0)\n"
        "print(r[0], 'numpy' in sys.modules)\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=pyctrl_child_env(),
                       timeout=120)
    assert p.returncode == 0, p.stderr
    assert p.stdout.split() == ["4.0", "False"], p.stdout + p.stderr


# ------------------------------------------------------------ pyctrl buildings

def _cli(home, *args):
    env = pyctrl_child_env(HOME=str(home))
    return subprocess.run([sys.executable, "-m", "pyctrl.cli", "buildings", *args], capture_output=True, text=True,
                          env=env, timeout=120)


def test_cli_install_status_uninstall(tmp_path):
    folder = tmp_path / ".openmodelica" / "binaries" / "Buildings"
    p = _cli(tmp_path, "status")
    assert p.returncode == 0 and "Python_3_12: Buildings' own library" in p.stdout, p.stdout + p.stderr
    p = _cli(tmp_path, "install")
    assert p.returncode == 0, p.stderr
    assert "must be rebuilt" in p.stderr
    names = sorted(x.name for x in folder.iterdir())
    assert names == ["libModelicaBuildingsPython_3_12.so", "libModelicaBuildingsPython_3_8.so",
                     "libpython3.12.so", "libpython3.8.so"]
    assert "INPUT(AS_NEEDED(" in (folder / "libpython3.12.so").read_text()
    p = _cli(tmp_path, "status")
    assert "Python_3_12: pyctrl drop-in (libpyctrl in " in p.stdout, p.stdout
    # The copy finds libpyctrl through its rewritten run path, from any folder.
    ldd = subprocess.run(["ldd", str(folder / "libModelicaBuildingsPython_3_12.so")], capture_output=True, text=True)
    assert "libpyctrl.so => /" in ldd.stdout and "not found" not in ldd.stdout, ldd.stdout
    p = _cli(tmp_path, "uninstall")
    assert p.returncode == 0 and p.stdout.count("removed ") == 4, p.stdout
    assert list(folder.iterdir()) == []


def test_cli_refuses_cleanly(tmp_path):
    folder = tmp_path / ".openmodelica" / "binaries" / "Buildings"
    folder.mkdir(parents=True)
    (folder / "libModelicaBuildingsPython_3_12.so").write_bytes(b"\x7fELF not ours")
    p = _cli(tmp_path, "install")
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert "is not pyctrl's drop-in" in p.stderr
    assert (folder / "libModelicaBuildingsPython_3_12.so").read_bytes() == b"\x7fELF not ours"
    p = _cli(tmp_path, "uninstall")
    assert p.returncode == 0 and (folder / "libModelicaBuildingsPython_3_12.so").exists()
    p = _cli(tmp_path, "install", "--buildings", str(tmp_path / "nowhere"))
    assert p.returncode == 2 and len(p.stderr.strip().splitlines()) == 1, p.stderr
    assert "no Modelica Buildings library there" in p.stderr
    p = _cli(tmp_path, "frobnicate")
    assert p.returncode == 2


def test_cli_into_a_buildings_tree(tmp_path):
    tree = tmp_path / "lib" / "Buildings"
    (tree / "Utilities" / "IO").mkdir(parents=True)
    (tree / "package.mo").write_text("package Buildings end Buildings;\n")
    p = _cli(tmp_path, "install", "--buildings", str(tree.parent), "--only", "Python_3_12")
    assert p.returncode == 0, p.stderr
    dest = tree / "Resources" / "Library" / "x86_64-linux"
    assert sorted(x.name for x in dest.iterdir()) == ["libModelicaBuildingsPython_3_12.so", "libpython3.12.so"]
