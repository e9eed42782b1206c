"""Check settings against the type hints of the frozen dataclasses that hold them.

Every configuration dataclass (``RollConfig``, ``PPOConfig``, ``TrainConfig``,
``SceneOptions``) calls :func:`check_fields` first in its ``__post_init__``, so a value
from ``--set``, an experiment spec, a ``config.toml`` or Python code is checked the same
way, driven by the field's annotation alone: a field added later is checked without
listing it anywhere. Supported annotations: ``float``, ``int``, ``bool``, ``str``,
``tuple[T, ...]``, ``X | None``, ``Literal[...]`` and nested dataclasses.

A field declared with :func:`setting` also carries its documentation and, where it has
them, bounds (``ge``, ``gt``, ``le``, ``lt``) and allowed values (``choices``), which
:func:`check_fields` checks after the type. Checks that need the class's meaning (one
field against another, whole physics steps) stay with each class. :func:`setting_rows`
lists every field of a (nested) configuration with its dotted path, for the command
line, the configuration reference and the message of :func:`reject_unknown`.
"""

from __future__ import annotations

import dataclasses
import math
import operator
import types
import typing
from collections.abc import Callable, Iterable
from dataclasses import dataclass
from functools import cache
from typing import Any

__all__ = ["SettingError", "SettingRow", "allowed_values", "check_fields", "check_value",
           "coerce", "describe", "field_types", "reject_unknown", "setting", "setting_rows"]


class SettingError(ValueError):
    """A setting has a value its type does not allow (message: one line)."""


@cache
def field_types(cls: type) -> dict[str, Any]:
    """Resolved type hints of the dataclass ``cls``'s fields, by name."""
    hints = typing.get_type_hints(cls)
    return {f.name: hints[f.name] for f in dataclasses.fields(cls)}


def describe(hint: Any) -> str:
    """What a value of type ``hint`` looks like, in words (for error messages)."""
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if hint is bool:
        return "true or false"
    if hint is int:
        return "an integer"
    if hint is float:
        return "a finite number"
    if hint is str:
        return "a string"
    if origin is typing.Literal:
        return f"one of {list(args)}"
    if origin in (types.UnionType, typing.Union):
        return " or ".join("none" if a is type(None) else describe(a) for a in args)
    if origin is tuple:
        item = args[0] if args else Any
        return f"a list of {describe(item).removeprefix('a ').removeprefix('an ')}s"
    if isinstance(hint, type) and dataclasses.is_dataclass(hint):
        return f"a table of {hint.__name__} settings"
    return getattr(hint, "__name__", str(hint))


def setting(default: Any = dataclasses.MISSING, *, doc: str,
            default_factory: Callable[[], Any] | Any = dataclasses.MISSING,
            ge: float | None = None, gt: float | None = None, le: float | None = None,
            lt: float | None = None,
            choices: tuple[Any, ...] | Callable[[], tuple[Any, ...]] | None = None) -> Any:
    """A dataclass field with its documentation and the bounds :func:`check_fields` checks.

    ``choices`` may be a function returning the allowed values, so that a registry kept
    in a heavy module (one that imports MuJoCo) is read only when a value is checked.
    """
    meta = {"doc": doc, "ge": ge, "gt": gt, "le": le, "lt": lt, "choices": choices}
    meta = {k: v for k, v in meta.items() if v is not None}
    if default_factory is not dataclasses.MISSING:
        return dataclasses.field(default_factory=default_factory, metadata=meta)
    return dataclasses.field(default=default, metadata=meta)


def allowed_values(meta: Any) -> tuple[Any, ...] | None:
    """The ``choices`` of a field's metadata (called if given as a function)."""
    choices = meta.get("choices")
    return choices() if callable(choices) else choices


def bounds_text(meta: Any) -> str:
    """The bounds of a field's metadata in words: ``"in [0, 1]"``, ``">= 1"``, ``""``."""
    low = ("[", meta["ge"]) if "ge" in meta else ("(", meta["gt"]) if "gt" in meta else None
    high = ("]", meta["le"]) if "le" in meta else (")", meta["lt"]) if "lt" in meta else None
    if low and high:
        return f"in {low[0]}{low[1]:g}, {high[1]:g}{high[0]}"
    if low:
        return f"{'>=' if low[0] == '[' else '>'} {low[1]:g}"
    if high:
        return f"{'<=' if high[0] == ']' else '<'} {high[1]:g}"
    return ""


def _in_bounds(value: Any, meta: Any) -> bool:
    checks = (("ge", operator.ge), ("gt", operator.gt), ("le", operator.le), ("lt", operator.lt))
    return all(check(value, meta[name]) for name, check in checks if name in meta)


class _Mismatch(Exception):
    pass


def _coerce(value: Any, hint: Any) -> Any:  # noqa: C901 - one branch per kind of hint
    origin, args = typing.get_origin(hint), typing.get_args(hint)
    if hint is Any:
        return value
    if origin in (types.UnionType, typing.Union):
        for option in args:
            if option is type(None):
                if value is None:
                    return None
                continue
            try:
                return _coerce(value, option)
            except _Mismatch:
                continue
        raise _Mismatch
    if origin is typing.Literal:
        if any(value == a and type(value) is type(a) for a in args):
            return value
        raise _Mismatch
    if isinstance(value, bool) and hint is not bool:
        raise _Mismatch  # True is an int to Python, never a number of months to a user
    if hint is bool:
        if isinstance(value, bool):
            return value
        raise _Mismatch
    if hint is int:
        if isinstance(value, int):
            return value
        if isinstance(value, float) and math.isfinite(value) and value.is_integer():
            return int(value)
        raise _Mismatch
    if hint is float:
        if isinstance(value, int | float) and math.isfinite(value):
            return float(value)
        raise _Mismatch
    if hint is str:
        if isinstance(value, str):
            return value
        raise _Mismatch
    if origin is tuple:
        if not isinstance(value, list | tuple):
            raise _Mismatch
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_coerce(v, args[0]) for v in value)
        if len(args) != len(value):
            raise _Mismatch
        return tuple(_coerce(v, a) for v, a in zip(value, args, strict=True))
    if isinstance(hint, type):  # a nested dataclass or a plain class
        if isinstance(value, hint):
            return value
        raise _Mismatch
    return value


def coerce(value: Any, hint: Any, key: str) -> Any:
    """``value`` as type ``hint`` (an int becomes a float where a float is asked for).

    Raises
    ------
    SettingError
        Naming ``key``, the value and what is allowed.
    """
    try:
        return _coerce(value, hint)
    except _Mismatch:
        raise SettingError(f"{key}={value!r} is not allowed; expected "
                           f"{describe(hint)}") from None


def check_value(cls: type, name: str, value: Any, key: str) -> Any:
    """``value`` checked and normalised as field ``name`` of the dataclass ``cls``.

    The type first, then the field's :func:`setting` bounds and choices.

    Raises
    ------
    SettingError
        Naming ``key``, the value and what is allowed.
    """
    checked = coerce(value, field_types(cls)[name], key)
    meta = _metadata(cls)[name]
    choices = allowed_values(meta)
    if choices is not None and checked not in choices:
        raise SettingError(f"{key}={value!r} is not allowed; expected one of {list(choices)}")
    if isinstance(checked, int | float) and not isinstance(checked, bool) \
            and not _in_bounds(checked, meta):
        noun = "an integer" if isinstance(checked, int) else "a number"
        raise SettingError(f"{key}={value!r} is not allowed; expected {noun} "
                           f"{bounds_text(meta)}")
    return checked


@cache
def _metadata(cls: Any) -> dict[str, Any]:
    return {f.name: f.metadata for f in dataclasses.fields(cls)}


def check_fields(instance: Any, prefix: str = "") -> None:
    """Check (and normalise in place) every field of a frozen dataclass ``instance``.

    ``prefix`` (e.g. ``"env."``) makes the error name the dotted key a user types.
    """
    cls: type = type(instance)  # type(Any) is type[Any], which mypy cannot hash
    for name in field_types(cls):
        value = getattr(instance, name)
        checked = check_value(cls, name, value, f"{prefix}{name}")
        if checked is not value:
            object.__setattr__(instance, name, checked)


def reject_unknown(keys: Iterable[str], allowed: Iterable[str], where: str = "") -> None:
    """Raise one line naming every key not in ``allowed`` and listing the allowed ones.

    The one message for an unknown setting, wherever it was typed: ``--set``, a
    ``config.toml``, an experiment spec. ``where`` (e.g. ``"in [evaluation]"``) says where.
    """
    allowed = set(allowed)
    unknown = sorted(set(keys) - allowed)
    if unknown:
        place = f" {where}" if where else ""
        raise SettingError(f"unknown setting {', '.join(repr(k) for k in unknown)}{place}; "
                           f"allowed: {', '.join(sorted(allowed))}")


@dataclass(frozen=True)
class SettingRow:
    """One field of a configuration, by the dotted path a user types."""

    path: str
    hint: Any
    default: Any
    doc: str
    meta: Any

    @property
    def allowed(self) -> str:
        """What values are allowed, in words."""
        choices = allowed_values(self.meta)
        if choices is None and typing.get_origin(self.hint) is typing.Literal:
            choices = typing.get_args(self.hint)
        if choices is not None:
            return "one of " + ", ".join(str(c) for c in choices)
        bounds = bounds_text(self.meta)
        return f"{describe(self.hint)} {bounds}".strip()


def setting_rows(cls: type, prefix: str = "") -> list[SettingRow]:
    """Every leaf field of the dataclass ``cls`` in declaration order, nested ones dotted.

    A field whose type is a dataclass (``env: RollConfig``) contributes its own fields
    as ``env.<name>``.
    """
    rows: list[SettingRow] = []
    for f in dataclasses.fields(cls):
        hint = field_types(cls)[f.name]
        if dataclasses.is_dataclass(hint):
            rows += setting_rows(hint, f"{prefix}{f.name}.")  # type: ignore[arg-type]
            continue
        default = f.default if f.default_factory is dataclasses.MISSING else f.default_factory()
        rows.append(SettingRow(f"{prefix}{f.name}", hint, default, f.metadata.get("doc", ""),
                               f.metadata))
    return rows
