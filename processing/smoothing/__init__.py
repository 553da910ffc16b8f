"""Smoothing methods behind one interface: ``smooth(motion, method, **params) -> Motion``.

The registry (:mod:`processing.smoothing.registry`) lists every method with its parameters; importing this
package registers the classical filters (numpy and scipy only). ``"lstm"`` is registered lazily, so torch
loads only when that method is used.
"""

from processing.smoothing import classical, gcv, modern, prior, spline  # noqa: F401  (registers the built-in methods)
from processing.smoothing.apply import smooth, smooth_channels
from processing.smoothing.registry import Method, Param, get, names, register, register_lazy, resolve

__all__ = [
    "Method", "Param", "get", "names", "register", "register_lazy", "resolve", "smooth", "smooth_channels",
]
