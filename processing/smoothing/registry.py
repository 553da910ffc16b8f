"""The smoothing-method registry: every method by name, with its parameters, defaults and valid ranges.

How a method is registered
--------------------------
A method is a :class:`Method` passed to :func:`register`. It declares its parameters as :class:`Param` specs
and supplies exactly one of two callables:

``filter(x, fps, **params) -> ndarray``
    A *channel filter*: ``x`` is a float64 array of shape (T, C) (the unrolled quaternion channels of all
    joints, T frames, C = 4 J channels, or the (T, 3) root translation), ``fps`` the frame rate; it returns
    an array of the same shape. :func:`processing.smoothing.smooth` does the unrolling, reshaping and
    renormalising, so the filter sees plain numbers. It must work on all channels at once (``axis=0``).

``apply(motion, **params) -> Motion``
    A *motion method* that needs the whole :class:`processing.motion.Motion` (the LSTM). It returns a new
    Motion; ``smooth`` still validates the parameters first and checks that the result is unit quaternions
    without NaN.

``check(params, n_frames, fps)`` (optional) raises ``ValueError`` for limits that depend on the clip or on two
parameters together (a window longer than the clip, a polynomial order not below the window). Single-parameter
limits (type, range, oddness) come from the :class:`Param` specs and need no code.

Parameters are validated by :func:`resolve` before any computation, and never silently adjusted: a bad value
is a ``ValueError`` that names the method, the parameter and its limit.

Time convention
---------------
A parameter whose unit is ``"frames"`` takes a number of frames (``window_length=21``) or, when its spec says
``seconds=True``, a string of seconds such as ``window_length="0.7s"``. Seconds are converted with the clip's
frame rate to the nearest whole number of frames, ``floor(seconds * fps + 0.5)``, or for a parameter that must
be odd to the nearest odd number, ``2 * floor(seconds * fps / 2) + 1`` (ties go up; a conversion the user
asked for, not a correction). A value given in frames is used as it is: an even window in frames is an error.
Parameters in Hz (``cutoff``) are physical and need no conversion. The values actually used are what
:func:`resolve` returns; callers record those.

Plugins
-------
Other packages add methods through the ``jitterlab.methods`` entry point group, and a config may name a method
by its import path, ``"package.module:function"``; :mod:`processing.smoothing.plugins` loads both on first use
and :func:`get` registers them here, so they are validated like the built-in methods.

The LSTM (lazy)
---------------
``"lstm"`` is listed by :func:`names` without importing anything: the entry in ``_LAZY`` maps it to the module
``processing.smoothing.lstm``, which is imported (and so loads torch) only when the method is first looked up.
That module must call ``register(Method(name="lstm", params=(...), apply=...))`` at import time::

    from processing.smoothing.registry import Method, Param, register

    register(Method(
        name="lstm",
        summary="LSTM denoiser (thesis 3.4)",
        params=(Param("checkpoint", str, default="auto", unit="path"),),
        apply=_smooth_with_lstm,          # (motion, checkpoint=...) -> Motion
        causal=True,
    ))
"""

from __future__ import annotations

import importlib
import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from typing import Any

__all__ = ["Method", "Param", "get", "names", "register", "register_lazy", "resolve"]

_SECONDS = re.compile(r"^\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*s\s*$")


@dataclass(frozen=True)
class Param:
    """One parameter of a smoothing method.

    Parameters
    ----------
    name : str
        Keyword name, e.g. ``"window_length"``.
    type : type
        ``int``, ``float``, ``bool`` or ``str``.
    default : object
        Value used when the caller omits it; ``None`` makes the parameter required.
    low, high : float or None
        Valid range; ``None`` is unbounded on that side.
    low_open, high_open : bool
        ``True`` excludes the bound itself, e.g. alpha in (0, 1] is ``low=0, low_open=True, high=1``.
    unit : str
        ``"frames"``, ``"Hz"``, ``"path"`` or ``""`` (dimensionless); shown in errors and in ``--help``
        tables.
    seconds : bool
        For ``unit="frames"``: the value may also be given as a string of seconds, ``"0.7s"``.
    odd : bool
        The (integer) value must be odd.
    help : str
        One line for documentation.
    grid : tuple of float, optional
        Values that ``jitterlab tune`` tries for this parameter (a plugin's search space); built-in methods
        have theirs in :data:`processing.tuning.search.SPACES`.
    """

    name: str
    type: type
    default: Any = None
    low: float | None = None
    high: float | None = None
    low_open: bool = False
    high_open: bool = False
    unit: str = ""
    seconds: bool = False
    odd: bool = False
    help: str = ""
    grid: tuple[float, ...] | None = None

    def describe_range(self) -> str:
        """The valid range in interval notation, e.g. ``(0, 1]`` or ``>= 1``."""
        if self.low is not None and self.high is not None:
            left = "(" if self.low_open else "["
            right = ")" if self.high_open else "]"
            return f"{left}{_num(self.low)}, {_num(self.high)}{right}"
        if self.low is not None:
            return f"{'>' if self.low_open else '>='} {_num(self.low)}"
        if self.high is not None:
            return f"{'<' if self.high_open else '<='} {_num(self.high)}"
        return "any"


@dataclass(frozen=True)
class Method:
    """A registered smoothing method; see the module docstring for the two kinds."""

    name: str
    params: tuple[Param, ...]
    filter: Callable[..., Any] | None = None
    apply: Callable[..., Any] | None = None
    check: Callable[[dict[str, Any], int, float], None] | None = None
    causal: bool = False
    summary: str = ""

    def __post_init__(self) -> None:
        if (self.filter is None) == (self.apply is None):
            raise ValueError(f"method {self.name!r}: give exactly one of filter= or apply=")
        seen = [p.name for p in self.params]
        if len(set(seen)) != len(seen):
            raise ValueError(f"method {self.name!r}: duplicate parameter names {seen}")

    def param(self, name: str) -> Param:
        """The spec of parameter ``name``; ``ValueError`` listing the known ones if there is none."""
        for p in self.params:
            if p.name == name:
                return p
        known = ", ".join(p.name for p in self.params) or "none"
        raise ValueError(f"method {self.name!r} has no parameter {name!r} (its parameters: {known})")

    def defaults(self) -> dict[str, Any]:
        """The default value of every parameter that has one."""
        return {p.name: p.default for p in self.params if p.default is not None}


_REGISTRY: dict[str, Method] = {}
# Methods whose module is imported only on first use, so that e.g. torch loads only for "lstm".
_LAZY: dict[str, str] = {"lstm": "processing.smoothing.lstm"}


def register(method: Method, *, replace: bool = False) -> Method:
    """Add ``method`` to the registry under ``method.name`` and return it.

    Raises ``ValueError`` if the name is taken, unless ``replace=True``.
    """
    if not replace and method.name in _REGISTRY:
        raise ValueError(f"smoothing method {method.name!r} is already registered")
    _REGISTRY[method.name] = method
    return method


def register_lazy(name: str, module: str) -> None:
    """List method ``name`` now and import ``module`` (which must ``register`` it) on first use."""
    if name in _REGISTRY:
        raise ValueError(f"smoothing method {name!r} is already registered")
    _LAZY[name] = module


def names() -> tuple[str, ...]:
    """Names of all methods, registered, lazy and installed plugins' entry points, sorted; importing nothing.

    Methods named by an import path (``"package.module:function"``) are listed once they have been used.
    """
    from processing.smoothing.plugins import entry_points

    return tuple(sorted(set(_REGISTRY) | set(_LAZY) | set(entry_points())))


def get(name: str) -> Method:
    """The method called ``name``, importing its module first if it is a lazy entry.

    Raises ``ValueError`` naming the known methods if there is none.
    """
    if not isinstance(name, str):
        raise ValueError(f"method must be a method name (str), got {type(name).__name__}")
    if name not in _REGISTRY and name in _LAZY:
        try:
            importlib.import_module(_LAZY[name])
        except ImportError as exc:
            raise ValueError(f"smoothing method {name!r} is unavailable: {exc}") from exc
        if name not in _REGISTRY:
            raise ValueError(f"module {_LAZY[name]} did not register smoothing method {name!r}")
    if name not in _REGISTRY:
        from processing.smoothing import plugins

        try:
            _REGISTRY[name] = plugins.load(name)  # validated like a registered one from here on
        except KeyError:
            raise ValueError(f"unknown smoothing method {name!r}; known methods: {', '.join(names())} (or a "
                             "plugin's \"package.module:function\")") from None
    return _REGISTRY[name]


def resolve(method: str | Method, params: Mapping[str, Any], *, n_frames: int, fps: float) -> dict[str, Any]:
    """Validate ``params`` for a clip of ``n_frames`` frames at ``fps`` and fill in the defaults.

    Returns the concrete values used (seconds converted to frames), in the order of the method's specs; this
    is what a result should record. Raises ``ValueError`` naming the method, the parameter and its limit.
    """
    m = method if isinstance(method, Method) else get(method)
    if not (isinstance(n_frames, int) and n_frames >= 1):
        raise ValueError(f"n_frames must be a positive int, got {n_frames!r}")
    if not (isinstance(fps, int | float) and math.isfinite(fps) and fps > 0):
        raise ValueError(f"fps must be a positive finite number, got {fps!r}")
    for key in params:
        m.param(key)  # unknown keyword -> ValueError listing the known ones
    out: dict[str, Any] = {}
    for p in m.params:
        if p.name in params and params[p.name] is not None:
            out[p.name] = _coerce(m.name, p, params[p.name], fps)
        elif p.default is not None:
            out[p.name] = p.default
        else:
            raise ValueError(f"{m.name}: parameter {p.name!r} is required ({p.help or p.type.__name__})")
    if m.check is not None:
        m.check(out, n_frames, fps)
    return out


def _coerce(method: str, p: Param, value: Any, fps: float) -> Any:
    where = f"{method}: parameter {p.name!r}"
    if p.type is str:
        if not isinstance(value, str) or not value:
            raise ValueError(f"{where} must be a non-empty string, got {value!r}")
        return value
    if p.type is bool:
        if not isinstance(value, bool):
            raise ValueError(f"{where} must be true or false, got {value!r}")
        return value
    if isinstance(value, str):
        match = _SECONDS.match(value)
        if not (p.seconds and match):
            hint = ' or seconds such as "0.5s"' if p.seconds else ""
            raise ValueError(f"{where} must be a number of {p.unit or 'units'}{hint}, got {value!r}")
        frames = float(match.group(1)) * fps
        if p.type is int:
            value = 2 * math.floor(frames / 2) + 1 if p.odd else math.floor(frames + 0.5)
            where += f" ({match.group(1)} s at {_num(fps)} fps = {value} frames)"
        else:
            value = frames
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise ValueError(f"{where} must be a finite number, got {value!r}")
    if p.type is int:
        if float(value) != int(value):
            raise ValueError(f"{where} must be a whole number of {p.unit or 'units'}, got {value!r}")
        value = int(value)
    else:
        value = float(value)
    if not _in_range(p, value):
        unit = f" {p.unit}" if p.unit else ""
        bounds = p.describe_range()
        raise ValueError(f"{where} must be {'in ' if bounds[0] in '[(' else ''}{bounds}{unit}, got {_num(value)}")
    if p.odd and value % 2 == 0:
        raise ValueError(f"{where} must be odd, got {value}")
    return value


def _in_range(p: Param, v: float) -> bool:
    if p.low is not None and (v < p.low or (p.low_open and v == p.low)):
        return False
    return not (p.high is not None and (v > p.high or (p.high_open and v == p.high)))


def _num(x: float) -> str:
    return f"{x:g}"
