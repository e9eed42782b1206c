"""Check settings against the type hints of the frozen dataclasses that hold them.

Every configuration dataclass (``RollConfig``, ``PPOConfig``, ``TrainConfig``,
``SceneOptions``) calls :func:`check_fields` first in its ``__post_init__``, so a value
from ``--set``, an experiment spec, a ``config.toml`` or Python code is checked the same
way, driven by the field's annotation alone: a field added later is checked without
listing it anywhere. Supported annotations: ``float``, ``int``, ``bool``, ``str``,
``tuple[T, ...]``, ``X | None``, ``Literal[...]`` and nested dataclasses. Range checks
stay with each class (they need its meaning); this module only makes sure they compare
numbers with numbers.
"""

from __future__ import annotations

import dataclasses
import math
import types
import typing
from functools import cache
from typing import Any

__all__ = ["SettingError", "check_fields", "coerce", "describe", "field_types"]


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
    if dataclasses.is_dataclass(hint):
        return f"a table of {hint.__name__} settings"
    return getattr(hint, "__name__", str(hint))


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
    if dataclasses.is_dataclass(hint):
        if isinstance(value, hint):
            return value
        raise _Mismatch
    if isinstance(hint, type):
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


def check_fields(instance: Any, prefix: str = "") -> None:
    """Check (and normalise in place) every field of a frozen dataclass ``instance``.

    ``prefix`` (e.g. ``"env."``) makes the error name the dotted key a user types.
    """
    for name, hint in field_types(type(instance)).items():
        value = getattr(instance, name)
        checked = coerce(value, hint, f"{prefix}{name}")
        if checked is not value:
            object.__setattr__(instance, name, checked)
