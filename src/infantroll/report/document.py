"""A tiny document model rendered to Markdown and to HTML with the same content."""

from __future__ import annotations

import html
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path

import pandas as pd


@dataclass(frozen=True)
class Heading:
    """Section heading (level 1-3)."""

    text: str
    level: int = 2


@dataclass(frozen=True)
class Paragraph:
    """Plain text (no markup)."""

    text: str


@dataclass(frozen=True)
class Bullets:
    """A bulleted list."""

    items: tuple[str, ...]


@dataclass(frozen=True)
class TableBlock:
    """A table of strings."""

    header: tuple[str, ...]
    rows: tuple[tuple[str, ...], ...]


@dataclass(frozen=True)
class Image:
    """An image by relative path, with a caption."""

    path: str
    caption: str


@dataclass(frozen=True)
class Links:
    """A bulleted list of links: (text, relative path or None for plain text, note)."""

    items: tuple[tuple[str, str | None, str], ...]


Block = Heading | Paragraph | Bullets | TableBlock | Image | Links


@dataclass
class Document:
    """Blocks in order; :meth:`markdown` and :meth:`html` render the same content."""

    title: str
    blocks: list[Block] = field(default_factory=list)

    def add(self, *blocks: Block) -> None:
        """Append blocks."""
        self.blocks.extend(blocks)

    def table(self, header: Sequence[str], rows: Sequence[Sequence[object]]) -> None:
        """Append a table, formatting every cell with ``str``."""
        self.blocks.append(TableBlock(tuple(header), tuple(tuple(str(c) for c in r)
                                                           for r in rows)))

    def markdown(self) -> str:
        """The document as Markdown."""
        out = [f"# {self.title}", ""]
        for block in self.blocks:
            out += _markdown(block) + [""]
        return "\n".join(out).rstrip() + "\n"

    def html(self) -> str:
        """The document as a standalone HTML page."""
        body = "\n".join(_html(b) for b in self.blocks)
        return (f"<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
                f"<title>{html.escape(self.title)}</title><style>{_CSS}</style></head>\n"
                f"<body>\n<h1>{html.escape(self.title)}</h1>\n{body}\n</body></html>\n")


def _cell(text: str) -> str:
    return text.replace("|", "\\|").replace("\n", " ")


def _markdown(block: Block) -> list[str]:
    if isinstance(block, Heading):
        return [f"{'#' * min(max(block.level, 2), 4)} {block.text}"]
    if isinstance(block, Paragraph):
        return [block.text]
    if isinstance(block, Bullets):
        return [f"- {item}" for item in block.items]
    if isinstance(block, Links):
        return [f"- [{t}]({h}): {n}" if h else f"- {t}: {n}" for t, h, n in block.items]
    if isinstance(block, TableBlock):
        lines = ["| " + " | ".join(_cell(h) for h in block.header) + " |",
                 "|" + "|".join("---" for _ in block.header) + "|"]
        return lines + ["| " + " | ".join(_cell(c) for c in row) + " |" for row in block.rows]
    return [f"![{block.caption}]({block.path})", "", f"*{block.caption}*"]


def _html(block: Block) -> str:
    esc = html.escape
    if isinstance(block, Heading):
        level = min(max(block.level, 2), 4)
        return f"<h{level}>{esc(block.text)}</h{level}>"
    if isinstance(block, Paragraph):
        return f"<p>{esc(block.text)}</p>"
    if isinstance(block, Bullets):
        return "<ul>" + "".join(f"<li>{esc(i)}</li>" for i in block.items) + "</ul>"
    if isinstance(block, Links):
        return "<ul>" + "".join(
            f"<li><a href=\"{esc(h)}\">{esc(t)}</a>: {esc(n)}</li>" if h
            else f"<li>{esc(t)}: {esc(n)}</li>" for t, h, n in block.items) + "</ul>"
    if isinstance(block, TableBlock):
        head = "".join(f"<th>{esc(h)}</th>" for h in block.header)
        rows = "".join("<tr>" + "".join(f"<td>{esc(c)}</td>" for c in row) + "</tr>"
                       for row in block.rows)
        return f"<table><thead><tr>{head}</tr></thead><tbody>{rows}</tbody></table>"
    return (f"<figure><img src=\"{esc(block.path)}\" alt=\"{esc(block.caption)}\">"
            f"<figcaption>{esc(block.caption)}</figcaption></figure>")


_CSS = ("body{font-family:sans-serif;max-width:60em;margin:2em auto;padding:0 1em;"
        "line-height:1.4}table{border-collapse:collapse;margin:1em 0;font-size:0.9em}"
        "th,td{border:1px solid #ccc;padding:0.25em 0.5em;text-align:left}"
        "th{background:#f4f4f4}img{max-width:100%}figcaption{font-style:italic;"
        "color:#555}")


def percent(x: float) -> str:
    """``x`` (a share) as ``"94 %"``; ``"n/a"`` where it is missing."""
    return "n/a" if pd.isna(x) else f"{100 * x:.0f} %"


def span(low: float, high: float, fmt: Callable[[float], str]) -> str:
    """An interval as ``"fmt(low)-fmt(high)"``; ``"n/a"`` where an end is missing."""
    return "n/a" if pd.isna(low) or pd.isna(high) else f"{fmt(low)}-{fmt(high)}"


def shown_folder(folder: Path) -> str:
    """``folder`` as a generated document names it, with a trailing slash.

    Relative to the working directory where it lies inside it, so that a committed
    document names no machine's paths.
    """
    try:
        return f"{folder.resolve().relative_to(Path.cwd().resolve())}/"
    except ValueError:
        return f"{folder}/"


def report_command(source: str, markdown: Path) -> str:
    """The command that writes a study's document, as the document's first line names it."""
    return f"infantroll report {source.rstrip('/')} --markdown {markdown}"
