"""A survey config's text to a checked :class:`SurveyConfig`, and the errors that name file and key path."""

from __future__ import annotations

import re
from typing import Any

import yaml
from pydantic import ValidationError

from processing.stimuli.schema import SurveyConfig

__all__ = ["ConfigError", "ConfigErrors", "read_yaml", "unique", "validate"]


class ConfigError(ValueError):
    """A mistake in a survey config: ``FILE: KEY.PATH: problem``."""

    def __init__(self, file: str, path: str, problem: str) -> None:
        self.file, self.path, self.problem = file, path, problem
        super().__init__(f"{file}: {path}: {problem}" if path else f"{file}: {problem}")


class ConfigErrors(ConfigError):
    """Several mistakes at once (``build --check``): ``errors`` in file order, the message one line each."""

    def __init__(self, errors: list[ConfigError]) -> None:
        if not errors:
            raise ValueError("ConfigErrors needs at least one error")
        self.errors = list(errors)
        first = errors[0]
        ValueError.__init__(self, "\n".join(str(e) for e in errors))
        self.file, self.path, self.problem = first.file, first.path, first.problem


def read_yaml(raw: bytes, file: str) -> dict[str, Any]:
    """The mapping in ``raw``; :class:`ConfigError` for text that is not UTF-8, not YAML, or not a mapping."""
    try:
        data = yaml.load(raw.decode("utf-8"), Loader=_UniqueKeyLoader)
    except UnicodeDecodeError:
        raise ConfigError(file, "", "is not UTF-8 text") from None
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else ""
        problem = getattr(exc, "problem", None) or str(exc)
        raise ConfigError(file, where, f"invalid YAML: {problem}") from None
    except (ValueError, RecursionError) as exc:  # an integer over 4300 digits; nesting deeper than Python's stack
        raise ConfigError(file, "", f"invalid YAML: {exc}") from None
    if not isinstance(data, dict):
        raise ConfigError(file, "", "must be a YAML mapping (survey_id: ..., sections: ...)")
    return data


def validate(data: dict[str, Any], file: str, *, all_errors: bool = False) -> SurveyConfig:
    """``data`` checked against the schema: the first mistake as :class:`ConfigError`, or all of them."""
    try:
        return SurveyConfig.model_validate(data)
    except ValidationError as exc:
        errors = [_error(file, err) for err in exc.errors(include_url=False)]
        raise (ConfigErrors(unique(errors)) if all_errors else errors[0]) from None


class _UniqueKeyLoader(yaml.SafeLoader):
    """SafeLoader that refuses a key given twice (PyYAML would keep the last one silently)."""


def _construct_mapping(loader: yaml.SafeLoader, node: yaml.MappingNode) -> dict:
    seen: set = set()
    for key_node, _ in node.value:
        key = loader.construct_object(key_node)
        if key in seen:
            mark = key_node.start_mark
            raise yaml.constructor.ConstructorError(None, None, f"key {key!r} is given twice", mark)
        seen.add(key)
    return loader.construct_mapping(node)


_UniqueKeyLoader.add_constructor(yaml.resolver.BaseResolver.DEFAULT_MAPPING_TAG, _construct_mapping)


def _loc(parts: tuple) -> str:
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else str(p))
    return out


# pydantic puts the tried member of a union into the location ("float", "dict[...]"): not a key of the file.
_UNION_MEMBER = re.compile(r"[\[\](),-]|^(float|int|str|dict|list|bool|tuple)$")


def _error(file: str, err: Any) -> ConfigError:
    loc = tuple(p for p in err["loc"] if isinstance(p, int) or not _UNION_MEMBER.search(p))
    kind = err["type"]
    if kind == "missing":
        problem = "required key is missing"
    elif kind == "extra_forbidden":
        problem = "unknown key"
    else:
        problem = err["msg"].removeprefix("Value error, ")
    return ConfigError(file, _loc(loc), problem)


def unique(errors: list[ConfigError]) -> list[ConfigError]:
    """``errors`` without repeats (a union's members, or every set, reporting the same key): each said once."""
    seen: set[str] = set()
    out = []
    for e in errors:
        if str(e) not in seen:
            seen.add(str(e))
            out.append(e)
    return out
