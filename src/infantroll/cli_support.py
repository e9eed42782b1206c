"""Command-line machinery: commands built on first use, options generated from settings.

:mod:`infantroll.cli` wires commands; this module holds the two generic pieces it uses.
"""

from __future__ import annotations

import functools
import inspect
from collections.abc import Callable, Mapping
from typing import Any

import typer
from typer.core import TyperGroup

__all__ = ["LazyGroup", "lazy_command", "with_setting_flags"]

Builder = Callable[[], Callable[..., Any]]
#: Commands built on first use, per group ("" is the top level): name -> builder, a
#: function that returns the command's function.
_LAZY: dict[str, dict[str, Builder]] = {"": {}, "experiment": {}}
#: Where a lazy command is listed: after this command (None: last).
_AFTER: dict[str, str | None] = {}


class LazyGroup(TyperGroup):
    """A command group that builds its commands of :data:`_LAZY` only when asked for.

    Only the invoked command is built (the top-level ``--help`` builds all of them).
    """

    def _lazy(self) -> dict[str, Builder]:
        return _LAZY["experiment" if self.name == "experiment" else ""]

    def list_commands(self, ctx: Any) -> list[str]:
        """Every command's name, a lazy one after the command it was registered after."""
        names = super().list_commands(ctx)
        for name in self._lazy():
            after = _AFTER.get(name)
            names.insert(names.index(after) + 1 if after in names else len(names), name)
        return names

    def get_command(self, ctx: Any, name: str) -> Any:
        """Command ``name``, built now if it is a lazy one."""
        if name not in self._lazy():
            return super().get_command(ctx, name)
        single = typer.Typer(add_completion=False)
        single.command(name)(self._lazy()[name]())
        return typer.main.get_command(single)


def lazy_command(name: str, group: str = "",
                 after: str | None = None) -> Callable[[Builder], Builder]:
    """Register a builder of command ``name`` of ``group`` ("" or "experiment")."""
    def register(build: Builder) -> Builder:
        _LAZY[group][name] = build
        _AFTER[name] = after
        return build

    return register



def with_setting_flags(func: Callable[..., Any], flags: Mapping[str, str],
                       aliases: Mapping[str, tuple[str, ...]] | None = None
                       ) -> Callable[..., Any]:
    """``func`` with one option per entry of ``flags`` (flag -> dotted setting) added.

    Type, default and help come from the setting's field; an option left out is not
    passed on, so ``func(settings=...)`` receives only the settings typed. ``aliases``
    gives a flag further spellings (``{"total-timesteps": ("steps",)}``).
    """
    from infantroll.train.config import settings  # here: it imports MuJoCo

    rows = {row.path: row for row in settings()}
    own = [p for p in inspect.signature(func, eval_str=True).parameters.values()
           if p.name != "settings"]
    added = []
    for flag, path in flags.items():
        row = rows[path]
        base = next((a for a in getattr(row.hint, "__args__", ()) if a is not type(None)),
                    row.hint)
        help_text = f"{row.doc} ({row.allowed}; default {row.default!r}; --set {path}=...)"
        added.append(inspect.Parameter(
            flag.replace("-", "_"), inspect.Parameter.POSITIONAL_OR_KEYWORD,
            annotation=base | None,
            default=typer.Option(None, f"--{flag}",
                                 *(f"--{a}" for a in (aliases or {}).get(flag, ())),
                                 help=help_text, show_default=False)))

    @functools.wraps(func)
    def wrapper(**kwargs: Any) -> Any:
        given = {path: kwargs.pop(flag.replace("-", "_")) for flag, path in flags.items()}
        return func(settings={k: v for k, v in given.items() if v is not None}, **kwargs)

    wrapper.__signature__ = inspect.Signature([*added, *own])  # type: ignore[attr-defined]
    wrapper.__annotations__ = {p.name: p.annotation for p in (*own, *added)}
    return wrapper
