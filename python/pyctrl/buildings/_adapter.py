# SPDX-License-Identifier: BSD-3-Clause
"""The Python half of the Buildings drop-in (csrc/buildings/buildings_python.c).

Each ``Buildings.Utilities.IO.Python_3_12`` PythonObject holds one libpyctrl
controller of class :class:`Exchange`.  Its ``exchange(t, u)`` gets the
doubles and then the integers of the call in ``u`` and returns the doubles
and then the integers read back, as floats.  It keeps the rules of Buildings'
own ``pythonExchangeValuesNoModelica``:

- arguments in the order doubles, integers, strings, the passed object; a
  kind with no values is left out; a kind with one value is passed as a
  scalar, more as a list;
- the module is imported, and the function looked up, once per object, at
  its first call, with the names of that call;
- with ``passPythonObject`` the object is ``None`` at the first call, then
  the last element of what the previous call returned;
- with one kind to read the function returns it bare (a number, or a list
  for more than one value); with more it returns a list of them, the object
  last;
- each entry of the ``PYTHONPATH`` that Buildings' Modelica function passes
  (the user's PYTHONPATH, then Buildings' ``Resources/Python-Sources``) is
  put at the front of ``sys.path``, one after the other, as Buildings does
  at its first call, so the last entry comes first;
- ``sys.argv`` is ``['BuildingsPythonAPI']`` when the host set none.

What it changes: one interpreter for the whole process (shared with PyCtrl
blocks), Python errors with their traceback, the object held with a proper
reference (Buildings releases one it never took and keeps every returned
list), and ``sys.path`` set once per object instead of growing at each call.

The C side names the controller ``pyctrl.buildings._adapter:Exchange_<hex>``:
the hex holds the object's id, the names, the sizes and the strings of the
call (see :func:`__getattr__`), so that starting needs no JSON (json imports
re: a third of the first call).

The state of one PythonObject (the function, the object passed back) lives
in :data:`_STATES` under the id the C side gives it, so that the C side can
replace the controller (new strings, new sizes) and carry on.  It imports no
numpy: libpyctrl then starts without numpy (``numpy_inputs = False``).
"""
import sys

from ..errors import ExchangeError

#: id -> _State; an entry lives as long as a controller refers to it.
_STATES = {}

ARGV = ["BuildingsPythonAPI"]


class _State:
    __slots__ = ("func", "obj", "owners", "module", "function")

    def __init__(self, module, function, python_path):
        import importlib

        _put_on_path(python_path)
        if sys.argv in ([], [""]):
            sys.argv[:] = ARGV
        try:
            mod = importlib.import_module(module)
        except ModuleNotFoundError as e:
            # The module itself is missing: one line.  An import failing inside
            # the user's module keeps its traceback.
            if not (e.name == module or module.startswith(f"{e.name}.")):
                raise
            raise ExchangeError(
                f"cannot import module {module!r} ({e}); its folder must be on the PYTHONPATH of the "
                f"simulation, or in Buildings/Resources/Python-Sources (sys.path: {sys.path[:6]})") from None
        func = getattr(mod, function, None)
        if func is None or not callable(func):
            raise ExchangeError(
                f"module {module!r} ({getattr(mod, '__file__', '?')}) has no function {function!r}")
        self.func = func
        self.obj = None
        self.owners = 0
        self.module = module
        self.function = function


def _put_on_path(python_path):
    # Buildings inserts each entry at index 0 in turn.  An entry already on
    # sys.path is moved instead of repeated: the same modules resolve, and
    # the list does not grow.
    for entry in python_path.split(":"):
        if not entry:
            continue
        while entry in sys.path:
            sys.path.remove(entry)
        sys.path.insert(0, entry)


def _describe(value):
    text = repr(value)
    return text if len(text) <= 300 else text[:300] + "..."


def _is_number(x):
    # Buildings accepts a Python float or int (bool is an int), subclasses included.
    return isinstance(x, (float, int))


class Exchange:
    """One Buildings PythonObject's channel; built by libpyctrl from the settings the C side writes."""

    numpy_inputs = False
    allow_nonfinite = True

    def __init__(self, id, module, function, python_path, n_dbl_wri, n_dbl_rea, n_int_wri, n_int_rea,
                 strings, pass_object):
        state = _STATES.get(id)
        if state is None:
            state = _STATES[id] = _State(module, function, python_path)
        state.owners += 1
        self._id = id
        self._state = state
        self._nd, self._ni = n_dbl_wri, n_int_wri
        self._ndr, self._nir = n_dbl_rea, n_int_rea
        self._strings = list(strings)
        self._pass = bool(pass_object)
        self._nret = (n_dbl_rea > 0) + (n_int_rea > 0) + self._pass
        self._read = self._make_read()
        self.exchange = self._make_exchange()

    def close(self):
        state = _STATES.get(self._id)
        if state is not None:
            state.owners -= 1
            if state.owners <= 0:
                del _STATES[self._id]

    def _make_exchange(self):
        nd, ni, ns = self._nd, self._ni, len(self._strings)
        strings, state, read = self._strings, self._state, self._read
        func = state.func
        passing = self._pass

        # The common shapes get their own closure: the per-call cost is the
        # user's function plus about one list conversion.
        if ni == 0 and ns == 0:
            if nd == 1:
                if passing:
                    def exchange(t, u):
                        return read(func(u[0], state.obj))
                else:
                    def exchange(t, u):
                        return read(func(u[0]))
                return exchange
            if nd > 1:
                if passing:
                    def exchange(t, u):
                        return read(func(u.tolist(), state.obj))
                else:
                    def exchange(t, u):
                        return read(func(u.tolist()))
                return exchange

        def exchange(t, u):
            values = u.tolist()
            args = []
            if nd:
                args.append(values[0] if nd == 1 else values[:nd])
            if ni:
                ints = [int(v) for v in values[nd:]]
                args.append(ints[0] if ni == 1 else ints)
            if ns:
                args.append(strings[0] if ns == 1 else list(strings))
            if passing:
                args.append(state.obj)
            return read(func(*args))
        return exchange

    def _make_read(self):
        """:meth:`_check` behind a shortcut for the common shapes when every value is a float already."""
        ndr, nir, check, state = self._ndr, self._nir, self._check, self._state
        if nir == 0 and ndr >= 1 and self._pass:
            if ndr == 1:
                def read(ret):
                    if type(ret) is list and len(ret) == 2 and type(ret[0]) is float:
                        state.obj = ret[1]
                        return [ret[0]]
                    return check(ret)
            else:
                def read(ret):
                    if type(ret) is list and len(ret) == 2:
                        item = ret[0]
                        if type(item) is list and len(item) == ndr and all(type(x) is float for x in item):
                            state.obj = ret[1]
                            return list(item)
                    return check(ret)
            return read
        if nir == 0 and ndr == 1 and not self._pass:
            def read(ret):
                return [ret] if type(ret) is float else check(ret)
            return read
        return check

    def _check(self, ret):
        """What the function returned -> the list of floats the C side reads (doubles, then integers)."""
        nret, ndr, nir = self._nret, self._ndr, self._nir
        if nret == 0:
            return []
        if nret > 1:
            if not isinstance(ret, list):
                raise ExchangeError(f"returned {_describe(ret)}, which is not a list; with "
                                    f"{self._kinds()} to return it must return a list of them")
            if len(ret) < nret or (nret == 2 and len(ret) != 2):
                raise ExchangeError(f"returned a list of {len(ret)} elements, expected {nret} "
                                    f"({self._kinds()}): {_describe(ret)}")
            parts = ret
        elif self._pass:
            # Only the object comes back: Buildings takes element 0 of a list.
            if not isinstance(ret, list) or not ret:
                raise ExchangeError(f"returned {_describe(ret)}; with only the Python object to return it "
                                    f"must return a list holding it")
            parts = ret
        else:
            parts = [ret]
        out = []
        i = 0
        if ndr:
            out += self._numbers(parts[i], ndr, "double", _is_number, ret)
            i += 1
        if nir:
            ints = self._numbers(parts[i], nir, "integer", _is_int, ret)
            for v in ints:
                if not -2147483648 <= v <= 2147483647:
                    raise ExchangeError(f"returned the integer {v}, which does not fit a Modelica Integer "
                                        f"(a C int)")
            out += [float(v) for v in ints]
            i += 1
        if self._pass:
            self._state.obj = parts[i]
        return out

    def _numbers(self, item, n, kind, check, ret):
        if n == 1:
            if not check(item):
                raise ExchangeError(f"returned {_describe(item)} where one {kind} value was expected "
                                    f"(the whole return value: {_describe(ret)})")
            return [float(item)] if kind == "double" else [int(item)]
        if not isinstance(item, list) or len(item) != n:
            size = f"a list of {len(item)}" if isinstance(item, list) else _describe(item)
            raise ExchangeError(f"Modelica declares {n} {kind} values to return, but Python returned {size} "
                                f"(the whole return value: {_describe(ret)})")
        for k, x in enumerate(item):
            if not check(x):
                raise ExchangeError(f"{kind} value {k} is {_describe(x)}, not a number of that kind "
                                    f"(the whole return value: {_describe(ret)})")
        return [float(x) for x in item] if kind == "double" else [int(x) for x in item]

    def _kinds(self):
        kinds = []
        if self._ndr:
            kinds.append(f"{self._ndr} double{'s' if self._ndr > 1 else ''}")
        if self._nir:
            kinds.append(f"{self._nir} integer{'s' if self._nir > 1 else ''}")
        if self._pass:
            kinds.append("the Python object")
        return ", ".join(kinds)


def _is_int(x):
    return isinstance(x, int)


_PREFIX = "Exchange_"
_FIELDS = ("id", "module", "function", "python_path", "n_dbl_wri", "n_dbl_rea", "n_int_wri", "n_int_rea",
           "pass_object")


def _decode(hex_text):
    """The keyword arguments of :class:`Exchange` from the hex of NUL-terminated fields the C side writes."""
    try:
        fields = bytes.fromhex(hex_text).split(b"\0")
    except ValueError:
        raise AttributeError(f"{_PREFIX}{hex_text[:40]}...: not the hex the Buildings drop-in writes") from None
    if len(fields) < len(_FIELDS) + 1 or fields[-1] != b"":
        raise AttributeError(f"{_PREFIX}{hex_text[:40]}...: too few fields for the Buildings drop-in")
    fields.pop()
    try:
        text = [f.decode("utf-8") for f in fields]
    except UnicodeDecodeError as e:
        raise ExchangeError(f"a name, the PYTHONPATH or a string argument is not UTF-8 ({e})") from None
    cfg = dict(zip(_FIELDS, text))
    for key in _FIELDS[4:]:
        cfg[key] = int(cfg[key])
    cfg["id"] = int(cfg["id"])
    cfg["pass_object"] = bool(cfg["pass_object"])
    cfg["strings"] = text[len(_FIELDS):]
    return cfg


def __getattr__(name):
    """``Exchange_<hex>``: :class:`Exchange` bound to the call the hex describes (what libpyctrl instantiates)."""
    if not name.startswith(_PREFIX):
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    cfg = _decode(name[len(_PREFIX):])

    class Bound(Exchange):
        def __init__(self):
            Exchange.__init__(self, **cfg)

    return Bound
