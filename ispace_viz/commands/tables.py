"""The CLI's human-readable tables, drawn with rich as plain text (no colour codes in a pipe).

A report fits :data:`WIDTH` columns: its tables keep their columns narrow (a long head takes two
lines, a line break in its name) and its other lines are folded by :func:`wrap`.
"""

from __future__ import annotations

import io
import textwrap
from collections.abc import Sequence

from rich import box
from rich.console import Console
from rich.table import Table

#: Columns a CLI report may take.
WIDTH = 100


def wrap(line: str, indent: int = 0) -> str:
    """One report line folded at spaces to :data:`WIDTH` columns, the follow-on lines indented."""
    return textwrap.fill(line, WIDTH, subsequent_indent=" " * indent, break_long_words=False,
                         break_on_hyphens=False)


def width(text: str) -> int:
    """The widest line of a text, in characters."""
    return max((len(line) for line in text.splitlines()), default=0)


def table(columns: Sequence[str], rows: Sequence[Sequence[str]], justify: Sequence[str] | None = None) -> str:
    """A table with a header row; the first column left-aligned (labels), the others right-aligned
    unless ``justify`` gives each column's ("left", "right", "center"). A column name may hold a
    line break (a two-line head).

    Returns:
        The table as lines of plain text (trailing spaces removed).
    """
    t = Table(box=box.SIMPLE_HEAD, show_edge=False, pad_edge=False, highlight=False)
    for k, name in enumerate(columns):
        t.add_column(name, justify=justify[k] if justify else ("left" if k == 0 else "right"), no_wrap=True)
    for row in rows:
        t.add_row(*row)
    console = Console(file=io.StringIO(), width=400, color_system=None, force_terminal=False, highlight=False)
    console.print(t)
    return "\n".join(line.rstrip() for line in console.file.getvalue().splitlines())
