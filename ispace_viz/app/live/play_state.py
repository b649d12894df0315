"""The live sandbox's play state: a pure object, no viser, no threads.

:class:`PlayState` is the one place that decides whether the loop runs: a phase (playing, paused,
finished, error) changed only by the named transitions below, plus ``self_paused`` — the app
paused itself (the goal is inside a zone, or the loop failed) and resumes by itself once the
cause is gone. The live sandbox holds it under its lock, next to its
:class:`~ispace_viz.app.support.jobs.RealTimeClock`.
"""

from __future__ import annotations

from dataclasses import dataclass
from enum import StrEnum


class Phase(StrEnum):
    """What the live loop is doing."""

    PLAYING = "playing"
    PAUSED = "paused"
    FINISHED = "finished"  # the run ended (goal, timeout, left the room); Play starts it over
    ERROR = "error"  # a step raised; the message is kept until the run starts over


@dataclass
class PlayState:
    """The sandbox's play state. Every method is one transition; nothing else writes the fields.

    Args of the transitions: ``blocked`` — the goal is inside a zone (the field has no valid
    goal, so the loop must not run).
    """

    phase: Phase = Phase.PAUSED
    self_paused: bool = False  # paused by the app, not the user: resumes by itself when unblocked
    error: str = ""
    finished_at: float | None = None  # when the loop saw the run end (s, any monotonic clock)

    @property
    def playing(self) -> bool:
        return self.phase is Phase.PLAYING

    @property
    def needs_restart(self) -> bool:
        """Play / Step start the run over first (it finished or failed)."""
        return self.phase in (Phase.FINISHED, Phase.ERROR)

    def play(self, blocked: bool) -> None:
        """The user pressed Play (after the app restarted a run that :attr:`needs_restart`)."""
        self.error = ""
        self.phase = Phase.PAUSED if blocked else Phase.PLAYING
        self.self_paused = blocked

    def pause(self) -> None:
        """The user (or the replay view) paused: only Play resumes. A finished/failed run stays so."""
        if self.phase is Phase.PLAYING:
            self.phase = Phase.PAUSED
        self.self_paused = False

    def restart(self, blocked: bool) -> None:
        """The run started over from the start pose (Reset): clears an error; resumes a self-pause."""
        self.error = ""
        if self.needs_restart:
            self.phase = Phase.PAUSED
        if self.self_paused and not blocked:
            self.phase, self.self_paused = Phase.PLAYING, False

    def rewound(self) -> None:
        """The robot is back at the start without a Reset (Step on a finished run): clears an
        error; a self-pause stays one."""
        self.error = ""
        if self.needs_restart:
            self.phase = Phase.PAUSED

    def finish(self, now: float | None = None) -> None:
        """The run ended (goal, timeout, left the room): an ordinary pause, not a self-pause.
        ``now``: the time it ended (the live loop gives it, so Loop can restart it later)."""
        self.phase, self.self_paused, self.finished_at = Phase.FINISHED, False, now

    def loop_due(self, now: float, delay_s: float) -> bool:
        """A run that ended in the live loop ``delay_s`` ago or more (Loop restarts it then)."""
        return self.phase is Phase.FINISHED and self.finished_at is not None and now - self.finished_at >= delay_s

    def fail(self, message: str) -> None:
        """A step (or a push) raised: stop and show ``message``; Reset clears it, and plays again
        only if the run was playing (or paused by the app) when it failed — a failure while the
        user paused or the run finished does not start the robot."""
        resume = self.phase is Phase.PLAYING or self.self_paused
        self.phase, self.self_paused, self.error = Phase.ERROR, resume, message

    def scene_changed(self, blocked: bool, restarted: bool) -> None:
        """A parameter changed: pause while the goal is blocked, resume a self-pause once it is not.

        Args:
            restarted: the change put the robot back at its start (a finished run is then an
                ordinary pause; an error stays until Reset).
        """
        if restarted and self.phase is Phase.FINISHED:
            self.phase = Phase.PAUSED
        if blocked and self.phase is Phase.PLAYING:
            self.phase, self.self_paused = Phase.PAUSED, True
        elif self.self_paused and not blocked and self.phase is Phase.PAUSED:
            self.phase, self.self_paused = Phase.PLAYING, False

    def loaded(self, blocked: bool) -> None:
        """A new scene replaced the old one (the robot is at its start): a user pause carries over,
        a self-pause of the old scene does not; a playing run that is blocked pauses itself."""
        was_playing = self.phase is Phase.PLAYING
        self.error = ""
        if blocked:
            self.phase, self.self_paused = Phase.PAUSED, was_playing
        else:
            self.phase = Phase.PLAYING if was_playing else Phase.PAUSED
            self.self_paused = False
