# SPDX-License-Identifier: BSD-3-Clause
"""Checkpoint and rollback of a live controller: what libpyctrl's
pyctrl_get_state/pyctrl_set_state (csrc/lib/state.c) call.

The protocol, the same as the copy and pickle modules use:

* the state is ``obj.__getstate__()`` (Python >= 3.11 gives every object one:
  its ``__dict__``, plus its slots); define it to leave out what cannot or
  should not be saved (a socket, a cache);
* restoring calls ``obj.__setstate__(state)`` if the class defines it, else
  refills ``__dict__`` (and the slots) with the saved values, in place: the
  bound ``exchange`` the C handle holds stays valid;
* the state is pickled, so it must be picklable, and a restored state shares
  nothing with the live object (numpy arrays are copies);
* ``pyctrl_checkpoint = False`` on the class says it cannot be rolled back
  (its state lives outside Python: a process, a file, a remote service);
  function targets have no state that pyctrl can see and cannot either.
"""
import pickle

from ..errors import PyctrlError

_MAGIC = "pyctrl-state-1"


class StateError(PyctrlError, RuntimeError):
    """The controller's state cannot be saved or restored."""


def _owner(exchange):
    obj = getattr(exchange, "__self__", None)
    if obj is None or isinstance(obj, type(pickle)):  # a function, or a module-level builtin
        raise StateError("the target is a function, which has no state pyctrl can save; make it a class "
                         "whose state is its attributes")
    if getattr(obj, "pyctrl_checkpoint", True) is False:
        raise StateError(f"{type(obj).__qualname__} sets pyctrl_checkpoint = False: its state cannot be saved")
    return obj


def _name(obj):
    return f"{type(obj).__module__}.{type(obj).__qualname__}"


def _getstate(obj):
    get = getattr(obj, "__getstate__", None)
    if get is not None:
        return get()
    return dict(vars(obj)) if hasattr(obj, "__dict__") else None  # Python < 3.11


def get_state(exchange):
    """The controller's state as bytes (raises StateError saying why not)."""
    obj = _owner(exchange)
    try:
        return pickle.dumps((_MAGIC, _name(obj), _getstate(obj)), protocol=pickle.HIGHEST_PROTOCOL)
    except StateError:
        raise
    except Exception as e:
        raise StateError(f"the state of {_name(obj)} cannot be pickled ({type(e).__name__}: {e}); define "
                         "__getstate__/__setstate__ to save only what can be, or set pyctrl_checkpoint = False"
                         ) from None


def set_state(exchange, data):
    """Put the controller back in the state ``data`` (from :func:`get_state`) holds."""
    obj = _owner(exchange)
    try:
        magic, name, state = pickle.loads(bytes(data))
    except Exception as e:
        raise StateError(f"the saved state is not one pyctrl wrote ({type(e).__name__}: {e})") from None
    if magic != _MAGIC:
        raise StateError(f"the saved state is not one pyctrl wrote (it starts {magic!r})")
    if name != _name(obj):
        raise StateError(f"the saved state is of a {name}, not of this {_name(obj)}")
    setter = getattr(type(obj), "__setstate__", None)
    if setter is not None:
        obj.__setstate__(state)
        return
    slots = None
    if isinstance(state, tuple) and len(state) == 2:
        state, slots = state
    if state is not None:
        obj.__dict__.clear()
        obj.__dict__.update(state)
    for key, value in (slots or {}).items():
        setattr(obj, key, value)


def check(exchange):
    """None if the state of this controller can be saved and restored, else the reason (for export)."""
    try:
        set_state(exchange, get_state(exchange))
    except StateError as e:
        return str(e)
    except Exception as e:  # a user's __setstate__ that fails
        return f"restoring its state raised {type(e).__name__}: {e}"
    return None


def format_exception(exc):
    """What state.c reports: one line for the protocol's own errors, else the user's traceback."""
    if isinstance(exc, StateError):
        return str(exc)
    from .._embed import format_exception as full
    return full(exc)
