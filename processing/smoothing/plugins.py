"""Smoothing methods from other packages: the ``jitterlab.methods`` entry points and ``"package.module:function"``.

A plugin is an installed distribution whose ``pyproject.toml`` declares::

    [project.entry-points."jitterlab.methods"]
    median = "my_package.filters:MEDIAN"

The entry point's name (``median``) is the method's name in configs and on the command line; its object is
either a :class:`processing.smoothing.registry.Method` (parameter specs with ranges, seconds, a ``check``) or a
plain channel filter ``f(x, fps, *, name=default, ...)`` whose keyword parameters become the specs (type from
the default or the annotation, no range). A config can also name such an object directly by its import path,
``method: "my_package.filters:median"``, without an entry point; a module file beside the config
(``mymethods.py`` for ``"mymethods:smooth"``, or a package folder ``mymethods/``) is found there first, without
``PYTHONPATH`` (:func:`add_folder`, which the config loader calls with the config's folder).

Either way the method goes through the same registry as the built-in ones (validation, seconds/frames, the
unit-quaternion check); built-in names take precedence over an entry point of the same name. Where a method
comes from (distribution, version, the sha256 of its module file) is :func:`provenance`, which the bundle
records in ``key.json``.
"""

from __future__ import annotations

import dataclasses
import hashlib
import importlib
import inspect
import re
import sys
from functools import lru_cache
from importlib import metadata
from pathlib import Path
from typing import Any

from processing.smoothing.registry import Method, Param

__all__ = ["ENTRY_POINT_GROUP", "add_folder", "entry_points", "is_import_path", "load", "provenance"]

ENTRY_POINT_GROUP = "jitterlab.methods"
_IMPORT_PATH = re.compile(r"^[A-Za-z_][\w]*(\.[A-Za-z_]\w*)*:[A-Za-z_]\w*(\.[A-Za-z_]\w*)*$")
_TYPES = (bool, int, float, str)
_PROVENANCE: dict[str, dict[str, Any]] = {}
_FOLDERS: list[Path] = []


def add_folder(folder: str | Path) -> None:
    """Look for an import path's module in ``folder`` (a config's folder) before the installed packages."""
    path = Path(folder).resolve()
    if path not in _FOLDERS:
        _FOLDERS.insert(0, path)


def _import(module_name: str) -> Any:
    """The module, from a folder of :func:`add_folder` when its top package is a file or folder there."""
    top = module_name.split(".", 1)[0]
    for folder in _FOLDERS:
        if (folder / f"{top}.py").is_file() or (folder / top / "__init__.py").is_file():
            loaded = sys.modules.get(top)
            if loaded is not None and Path(getattr(loaded, "__file__", "") or "").resolve().parent not in (
                    folder, folder / top):
                del sys.modules[top]  # a module of that name from elsewhere: the config's own file wins
            sys.path.insert(0, str(folder))
            try:
                return importlib.import_module(module_name)
            finally:
                sys.path.remove(str(folder))
    return importlib.import_module(module_name)


def is_import_path(name: str) -> bool:
    """True for ``"package.module:attribute"``."""
    return bool(_IMPORT_PATH.match(name))


@lru_cache(maxsize=1)
def entry_points() -> dict[str, metadata.EntryPoint]:
    """The installed ``jitterlab.methods`` entry points by name (read from package metadata, nothing imported)."""
    found: dict[str, metadata.EntryPoint] = {}
    for ep in metadata.entry_points(group=ENTRY_POINT_GROUP):
        found.setdefault(ep.name, ep)
    return found


def load(name: str) -> Method:
    """The method ``name``: an entry point's name or an import path; ``ValueError`` naming what went wrong."""
    if is_import_path(name):
        module_name, _, attr = name.partition(":")
        where = f"method {name!r}"
        try:
            module = _import(module_name)
        except ImportError as exc:
            looked = f"; looked beside the config in {', '.join(map(str, _FOLDERS))}" if _FOLDERS else ""
            raise ValueError(f"{where}: cannot import module {module_name!r} ({exc}{looked})") from None
        except Exception as exc:  # the plugin's own code failed on import: one line, no traceback
            raise ValueError(f"{where}: importing module {module_name!r} failed ({type(exc).__name__}: {exc})") \
                from None
        obj: Any = module
        for part in attr.split("."):
            if not hasattr(obj, part):
                raise ValueError(f"{where}: module {module_name!r} has no attribute {attr!r}")
            obj = getattr(obj, part)
        method = _as_method(name, obj, where)
        _PROVENANCE[name] = _describe(name, module, _distribution_of(module_name))
        return method
    ep = entry_points().get(name)
    if ep is None:
        raise KeyError(name)
    where = f"method {name!r} (entry point {ep.value!r} of {ENTRY_POINT_GROUP})"
    try:
        obj = ep.load()
    except Exception as exc:  # a broken plugin must not take the whole command down with a traceback
        raise ValueError(f"{where}: cannot be loaded ({type(exc).__name__}: {exc})") from None
    method = _as_method(name, obj, where)
    module = importlib.import_module(ep.module)
    dist = ep.dist.name if ep.dist is not None else _distribution_of(ep.module)
    _PROVENANCE[name] = {**_describe(ep.value, module, dist), "entry_point": name}
    return method


def provenance(name: str) -> dict[str, Any] | None:
    """Where a plugin method came from, ``None`` for a built-in one.

    ``{"target": "pkg.module:attr", "distribution": "jitterlab-example-plugin" | None, "version": "0.1.0" | None,
    "sha256": <of the module's file>, "entry_point": name}`` (``entry_point`` only when loaded through one).
    """
    return _PROVENANCE.get(name)


def _as_method(name: str, obj: Any, where: str) -> Method:
    if isinstance(obj, Method):
        return obj if obj.name == name else dataclasses.replace(obj, name=name)
    if not callable(obj):
        raise ValueError(f"{where}: is neither a processing.smoothing.Method nor a function, got {type(obj).__name__}")
    try:
        signature = inspect.signature(obj)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{where}: its signature cannot be read ({exc})") from None
    positional = [p for p in signature.parameters.values()
                  if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD) and p.default is p.empty]
    if len(positional) != 2:
        raise ValueError(f"{where}: a channel filter takes (x, fps, *, params...), got {obj.__name__}{signature}")
    params = []
    for p in signature.parameters.values():
        if p.name in (positional[0].name, positional[1].name) or p.kind in (p.VAR_POSITIONAL, p.VAR_KEYWORD):
            continue
        kind = type(p.default) if p.default is not p.empty else p.annotation
        if isinstance(kind, str):  # postponed annotations: "int", "float"
            kind = {t.__name__: t for t in _TYPES}.get(kind, kind)
        if kind not in _TYPES:
            raise ValueError(f"{where}: parameter {p.name!r} needs a default or an annotation of bool, int, float "
                             "or str")
        default = None if p.default is p.empty else p.default
        params.append(Param(p.name, kind, default=default, help=f"{kind.__name__} (from the signature)"))
    summary = (inspect.getdoc(obj) or "").split("\n", 1)[0]
    return Method(name=name, params=tuple(params), filter=obj, summary=summary)


def _distribution_of(module_name: str) -> str | None:
    top = module_name.split(".", 1)[0]
    dists = metadata.packages_distributions().get(top) or []
    return dists[0] if dists else None


def _describe(target: str, module: Any, dist: str | None) -> dict[str, Any]:
    version = None
    if dist is not None:
        try:
            version = metadata.version(dist)
        except metadata.PackageNotFoundError:
            dist = None
    if version is None:
        version = getattr(module, "__version__", None)
    file = getattr(module, "__file__", None)
    digest = hashlib.sha256(Path(file).read_bytes()).hexdigest() if file and Path(file).is_file() else None
    return {"target": target, "distribution": dist, "version": None if version is None else str(version),
            "sha256": digest}
