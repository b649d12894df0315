"""Progress of long CLI jobs (``learn``, ``sweep``, ``encounter``, ``figures``) on stderr, with rich;
stdout stays clean (``--json`` included).

On a terminal a rich progress bar (description, bar, percent, message, elapsed time) is redrawn
in place and left on screen when the job ends. Elsewhere (a log file, CI) a live bar would be
noise: one plain line is printed per new message (or per new ``phase`` of it), or per ``every``
of progress.
"""

from __future__ import annotations

import sys
import time
from collections.abc import Callable
from typing import TextIO

from rich.console import Console
from rich.progress import BarColumn, Progress, TextColumn, TimeElapsedColumn
from rich.text import Text


class ProgressReporter:
    """``reporter(fraction, message)`` for a job; a no-op when not ``enabled``. Use as a context
    manager (or call :meth:`close`) so that the bar is finished and the cursor is on a new line.

    Args:
        label: the job's name, shown first ("sweep", "learn").
        enabled: False for ``--quiet``.
        every: off a terminal, print a line when the progress crossed another ``every`` (0.1 =
            per 10%) or the message changed (``None``: only when the message changed).
        phase: off a terminal, the part of a message that counts as a change (say
            ``"predict = none"`` of ``"predict = none: 12/40 running"``), so a line is printed
            per stage, not per item; with ``every``, per stage and per ``every``.
        stream: where to write (stderr by default).
        force_terminal: draw the live bar even if ``stream`` is not a terminal (tests).
        plain: formats the plain line from (fraction, message, elapsed s); default
            ``label [####......] 42.0%  message  1.2 s``.
    """

    def __init__(self, label: str, enabled: bool = True, every: float | None = None, stream: TextIO | None = None,
                 force_terminal: bool | None = None,
                 plain: Callable[[float, str, float], str] | None = None,
                 phase: Callable[[str], str] | None = None) -> None:
        self.label, self.enabled, self.every, self.phase = label, enabled, every, phase
        self.plain = plain if plain is not None else self._default_line
        self.t0 = time.perf_counter()
        self.console = Console(file=stream if stream is not None else sys.stderr, force_terminal=force_terminal,
                               highlight=False, soft_wrap=True)
        self.live = enabled and self.console.is_terminal
        self._last_line: tuple[int, str] | None = None
        self._progress: Progress | None = None
        if self.live:
            self._progress = Progress(
                TextColumn("{task.description}", markup=False), BarColumn(),
                TextColumn("{task.percentage:>5.1f}%", markup=False),
                TextColumn("{task.fields[message]}", markup=False), TimeElapsedColumn(),
                console=self.console, transient=False)
            self._task = self._progress.add_task(label, total=1.0, message="")
            self._progress.start()

    def __call__(self, fraction: float, message: str) -> None:
        if not self.enabled:
            return
        fraction = min(max(float(fraction), 0.0), 1.0)
        if self._progress is not None:
            self._progress.update(self._task, completed=fraction, message=message)
            return
        step = int(fraction / self.every) if self.every else 0
        stage = self.phase(message) if self.phase is not None else ("" if self.every else message)
        key = (step, stage)
        if key != self._last_line:
            self._last_line = key
            self.console.print(Text(self.plain(fraction, message, time.perf_counter() - self.t0)))

    def _default_line(self, fraction: float, message: str, elapsed_s: float) -> str:
        fill = int(round(fraction * 30))
        return f"{self.label} [{'#' * fill}{'.' * (30 - fill)}] {100 * fraction:5.1f}%  {message}  {elapsed_s:6.1f} s"

    def close(self) -> None:
        if self._progress is not None:
            self._progress.stop()
            self._progress = None

    def __enter__(self) -> ProgressReporter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()
