"""Typed configuration: dataclasses filled from a TOML file, then environment, then flags.

Precedence, lowest first: dataclass defaults, the TOML file (``--config FILE``), environment
variables ``IMITATE_<SERVICE>_<FIELD>`` (a nested field joined by a double underscore, e.g.
``IMITATE_ROBOT_LINK__PORT_URL``), then ``--cfg key:value`` flags. Values are converted to the
field's type, and the dataclass's ``__post_init__`` validates the result with `require` and
`require_positive`, the checks the services' configurations share.
"""

from __future__ import annotations

import dataclasses
import os
import tomllib
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar

C = TypeVar("C")


class ConfigError(ValueError):
    """A configuration value that does not fit its field; the message says which and why."""


def require(ok: bool, message: str) -> None:
    """Raise ``ValueError(message)`` unless ``ok``: one check of a config's ``__post_init__``."""
    if not ok:
        raise ValueError(message)


def require_positive(name: str, value: float) -> None:
    """Raise ``ValueError`` naming the field ``name`` unless ``value > 0`` (NaN is not)."""
    if not value > 0:
        raise ValueError(f"{name} must be > 0, got {value}")


def with_db_in(cfg: C, data_dir: Path | None, db_name: str) -> C:
    """``cfg`` with its ``db_path`` in ``data_dir`` (created), unless a path is set already.

    For the services that keep a database (a dataclass configuration with a ``db_path``).
    """
    if data_dir is None or getattr(cfg, "db_path", None):
        return cfg
    data_dir.mkdir(parents=True, exist_ok=True)
    out: C = dataclasses.replace(cfg, db_path=str(data_dir / db_name))  # type: ignore[type-var]
    return out


def load_config(
    cls: type[C],
    *,
    toml_path: str | Path | None = None,
    env_prefix: str | None = None,
    overrides: Mapping[str, str] | None = None,
    environ: Mapping[str, str] | None = None,
) -> C:
    """Build a ``cls`` dataclass from defaults, a TOML file, environment and overrides.

    Args:
        cls: the configuration dataclass (nested dataclass fields are allowed).
        toml_path: a TOML file whose tables mirror the dataclass fields.
        env_prefix: e.g. ``IMITATE_SCHEMA_``; ``IMITATE_SCHEMA_MAX_ITERATIONS=50`` sets
            ``max_iterations``, ``IMITATE_SCHEMA_ZENOH__CONNECT`` sets ``zenoh.connect``.
        overrides: dotted keys to string values, from ``--cfg key:value``.
        environ: the environment to read (``os.environ`` when absent).

    Raises:
        ConfigError: for an unknown key, a value of the wrong type, or a failed validation.
    """
    values: dict[str, Any] = {}
    if toml_path is not None:
        with Path(toml_path).open("rb") as handle:
            _merge(values, tomllib.load(handle))
    if env_prefix:
        env = os.environ if environ is None else environ
        for name, raw in env.items():
            if name.startswith(env_prefix) and len(name) > len(env_prefix):
                dotted = name[len(env_prefix) :].lower().replace("__", ".")
                _set_dotted(values, dotted, raw)
    for dotted, raw in (overrides or {}).items():
        _set_dotted(values, dotted, raw)
    return _build(cls, values, prefix="")


def parse_overrides(items: list[str] | None) -> dict[str, str]:
    """Turn ``["a.b:1", "c:x"]`` (``--cfg`` flags) into ``{"a.b": "1", "c": "x"}``."""
    result: dict[str, str] = {}
    for item in items or []:
        key, sep, value = item.partition(":")
        if not sep or not key:
            raise ConfigError(f"--cfg takes KEY:VALUE, got {item!r}")
        result[key.strip()] = value
    return result


def _merge(into: dict[str, Any], new: Mapping[str, Any]) -> None:
    for key, value in new.items():
        if isinstance(value, Mapping) and isinstance(into.get(key), dict):
            _merge(into[key], value)
        else:
            into[key] = dict(value) if isinstance(value, Mapping) else value


def _set_dotted(values: dict[str, Any], dotted: str, raw: Any) -> None:
    *parents, leaf = dotted.split(".")
    node = values
    for part in parents:
        node = node.setdefault(part, {})
        if not isinstance(node, dict):
            raise ConfigError(f"{dotted!r}: {part!r} is a value, not a table")
    node[leaf] = raw


def _build(cls: type[C], values: Mapping[str, Any], *, prefix: str) -> C:
    if not dataclasses.is_dataclass(cls):
        raise ConfigError(f"{cls!r} is not a dataclass")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cls) if f.init}
    unknown = set(values) - set(fields)
    if unknown:
        known = ", ".join(sorted(fields))
        raise ConfigError(f"unknown setting '{prefix}{sorted(unknown)[0]}'; known: {known}")
    kwargs: dict[str, Any] = {}
    for name, raw in values.items():
        kwargs[name] = _convert(hints[name], raw, f"{prefix}{name}")
    try:
        return cls(**kwargs)
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{prefix or cls.__name__}: {exc}") from exc


def _convert(hint: Any, raw: Any, where: str) -> Any:  # one branch per type kind
    origin = typing.get_origin(hint)
    args = typing.get_args(hint)
    if dataclasses.is_dataclass(hint) and isinstance(hint, type):
        if not isinstance(raw, Mapping):
            raise ConfigError(f"{where} is a table, got {raw!r}")
        return _build(hint, raw, prefix=f"{where}.")
    if origin in (typing.Union, types.UnionType):
        is_none = raw is None or (isinstance(raw, str) and raw.lower() in ("", "none", "null"))
        if is_none and type(None) in args:
            return None
        errors = []
        for arg in (a for a in args if a is not type(None)):
            try:
                return _convert(arg, raw, where)
            except ConfigError as exc:
                errors.append(str(exc))
        raise ConfigError("; ".join(errors))
    if origin in (list, tuple):
        items = _split(raw) if isinstance(raw, str) else raw
        if not isinstance(items, list | tuple):
            raise ConfigError(f"{where} takes a list, got {raw!r}")
        item_type = args[0] if args else str
        converted = [_convert(item_type, item, f"{where}[{i}]") for i, item in enumerate(items)]
        return converted if origin is list else tuple(converted)
    if origin is typing.Literal:
        if raw not in args:
            raise ConfigError(f"{where} must be one of {list(args)}, got {raw!r}")
        return raw
    return _convert_scalar(hint, raw, where)


def _convert_scalar(hint: Any, raw: Any, where: str) -> Any:
    try:
        if hint is bool:
            if isinstance(raw, bool):
                return raw
            text = str(raw).strip().lower()
            if text in ("1", "true", "yes", "on"):
                return True
            if text in ("0", "false", "no", "off"):
                return False
            raise ValueError(f"not a boolean: {raw!r}")
        if hint is int and isinstance(raw, float):
            raise ValueError(f"not a whole number: {raw!r}")
        if hint in (int, float, str):
            return hint(raw)
        if hint is Path:
            return Path(str(raw))
    except ValueError as exc:
        raise ConfigError(f"{where}: {exc}") from exc
    return raw


def _split(raw: str) -> list[str]:
    text = raw.strip()
    if text.startswith("[") and text.endswith("]"):
        text = text[1:-1]
    return [part.strip().strip("'\"") for part in text.split(",") if part.strip()]
