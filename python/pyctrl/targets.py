# SPDX-License-Identifier: BSD-3-Clause
"""Target resolution: from a target string and JSON settings to a live controller.

A target is ``"package.module:Name"`` (a class or a function, ``Name`` may be
dotted), or the short name of a built-in controller (``BUILTINS``) or of one
registered by another package under the entry-point group
``pyctrl.controllers``.  libpyctrl calls :func:`load` once per handle; the
per-call path never comes back here.
"""
import importlib

from .errors import SettingsError, TargetError

ENTRY_POINT_GROUP = "pyctrl.controllers"

#: Built-in controllers by short name.  The single list of them: the CLI's
#: help, the registry lookup and the tests read it from here.
BUILTINS = {
    "hysteresis": "pyctrl.controllers:Hysteresis",
    "reference": "pyctrl.controllers.reference:Reference",
    "clock_dhw": "pyctrl.controllers.clock_dhw:ClockDHW",
    "vgrid_var": "pyctrl.controllers.vgrid:VGridVar",
    "market_mpc": "pyctrl.controllers.market_mpc:MarketMPC",
}

#: Settings consumed by pyctrl itself and never passed to the controller.
RESERVED_SETTINGS = {
    "pyctrl_allow_nonfinite": "pass NaN and Inf outputs to the simulation instead of failing",
}


def parse_settings(text):
    """Parse JSON settings text into a dict; ``None``, ``""`` and ``"{}"`` mean none."""
    if text is None or not text.strip():
        return {}
    import json  # here: json imports re, and a controller without settings need not pay for it

    try:
        value = json.loads(text)
    except json.JSONDecodeError as e:
        raise SettingsError(
            f"settings are not valid JSON ({e.msg} at line {e.lineno} column {e.colno}): "
            f"{_clip(text)!r}") from None
    if not isinstance(value, dict):
        raise SettingsError(
            f"settings must be a JSON object like {{\"key\": value}}, got a JSON "
            f"{type(value).__name__}: {_clip(text)!r}")
    return value


def _clip(text, n=200):
    return text if len(text) <= n else text[:n] + "..."


def registered():
    """All short names: the built-ins and the entry points of installed packages."""
    names = dict(BUILTINS)
    try:
        from importlib.metadata import entry_points
        eps = entry_points()
        group = eps.select(group=ENTRY_POINT_GROUP) if hasattr(eps, "select") else eps.get(ENTRY_POINT_GROUP, [])
        for ep in group:
            names.setdefault(ep.name, ep.value)
    except Exception:  # broken metadata of some other package must not break pyctrl
        pass
    return names


def resolve(target):
    """Return the object (class or function) a target string names."""
    if not isinstance(target, str) or not target.strip():
        raise TargetError(
            "controller target is empty; expected 'package.module:Name' or a registered name "
            f"({', '.join(sorted(registered()))})")
    target = target.strip()
    if ":" not in target:
        # Built-ins first: scanning every installed package's entry points
        # costs a millisecond, and OpenModelica may construct often.
        known = BUILTINS if target in BUILTINS else registered()
        if target not in known:
            raise TargetError(
                f"controller target {target!r} is neither 'package.module:Name' (no colon) nor a "
                f"registered name; registered: {', '.join(sorted(known))}")
        target = known[target]
    module_name, _, attr_path = target.partition(":")
    if not module_name or not attr_path:
        raise TargetError(f"controller target {target!r} must be 'package.module:Name'")
    try:
        module = importlib.import_module(module_name)
    except ModuleNotFoundError as e:
        missing = e.name or ""
        if missing and (module_name == missing or module_name.startswith(missing + ".")):
            raise TargetError(
                f"module {module_name!r} not found (no module named {missing!r}); install it in "
                "the Python environment pyctrl uses, put its folder on PYTHONPATH, or run the "
                "simulation in the folder that holds it") from None
        raise  # the module exists but an import inside it failed: keep its traceback
    obj = module
    for part in attr_path.split("."):
        try:
            obj = getattr(obj, part)
        except AttributeError:
            public = sorted(n for n in dir(obj) if not n.startswith("_"))
            raise TargetError(
                f"{module_name!r} has no attribute {attr_path!r} (no {part!r}); it has: "
                f"{', '.join(public[:30])}") from None
    if not callable(obj):
        raise TargetError(f"{target!r} is a {type(obj).__name__}, not a class or a function")
    return obj


class Loaded:
    """A live controller as libpyctrl holds it."""

    __slots__ = ("target", "instance", "exchange", "close", "allow_nonfinite")

    def __init__(self, target, instance, exchange, close, allow_nonfinite):
        self.target = target
        self.instance = instance
        self.exchange = exchange
        self.close = close
        self.allow_nonfinite = allow_nonfinite


def _check_count(target, instance, attr, declared_for, n):
    names = getattr(instance, attr, None)
    if names is None:
        return
    names = tuple(names)
    if len(names) != n:
        raise TargetError(
            f"controller {target!r} declares {len(names)} {attr} ({', '.join(map(str, names))}) "
            f"but the simulation passes {declared_for}={n}")


def load(target, settings, nu, ny):
    """Resolve ``target``, construct it with ``settings`` (dict) and check nu/ny."""
    settings = dict(settings or {})
    allow_nonfinite = None
    for key in [k for k in settings if k.startswith("pyctrl_")]:
        if key not in RESERVED_SETTINGS:
            raise SettingsError(
                f"unknown pyctrl setting {key!r}; known: {', '.join(sorted(RESERVED_SETTINGS))}")
        value = settings.pop(key)
        if not isinstance(value, bool):
            raise SettingsError(f"setting {key!r} must be true or false, got {value!r}")
        allow_nonfinite = value
    obj = resolve(target)
    # inspect.isclass, without importing inspect: this runs at a simulation's start.
    if isinstance(obj, type):
        instance = obj(**settings)
        exchange = getattr(instance, "exchange", None)
        if not callable(exchange):
            raise TargetError(f"controller {target!r}: instances of {obj.__name__} have no exchange(t, u) method")
        close = getattr(instance, "close", None)
        if close is not None and not callable(close):
            close = None
        _check_count(target, instance, "inputs", "nu", nu)
        _check_count(target, instance, "outputs", "ny", ny)
        if allow_nonfinite is None:
            allow_nonfinite = bool(getattr(instance, "allow_nonfinite", False))
    else:
        if settings:
            raise SettingsError(
                f"controller {target!r} is a function, which takes no settings; got "
                f"{', '.join(sorted(settings))}. Make it a class to accept settings.")
        instance, exchange, close = None, obj, None
    return Loaded(target, instance, exchange, close, bool(allow_nonfinite))
