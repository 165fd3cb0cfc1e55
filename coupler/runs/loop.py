"""The step loop every run uses (``coupler turbulence``, ``coupler run``, the spin-up) and
its progress reporter.

A run supplies its clock, a step function and its outputs; the loop advances to the end
time (landing on it exactly, never with a sliver step: :mod:`coupler.runs.schedule`),
writes each output at the first step at or past its next time, and reports progress with
an ETA. Outputs do not move the steps: the time step never depends on the output
intervals, so changing them (or a checkpoint interval) never changes a trajectory.
"""
from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import Callable

from .schedule import next_after, reached


@dataclass
class Output:
    """An output due every ``every`` time units (T0; 0: off), written by ``write()``.
    ``next`` is its next time (inf when off); set it with :meth:`schedule`."""
    name: str
    every: float
    write: Callable[[], None]
    next: float = math.inf

    def schedule(self, t: float) -> None:
        """Next due at the first multiple of ``every`` after ``t``."""
        self.next = next_after(t, self.every)


def fmt_wall(seconds: float) -> str:
    """h:mm:ss, or '?' for an unknown duration."""
    if not math.isfinite(seconds):
        return "?"
    s = int(seconds)
    return f"{s // 3600:d}:{s % 3600 // 60:02d}:{s % 60:02d}"


class Progress:
    """Progress lines: simulated time against the end, the step, run-specific fields, the
    wall time and the ETA from the rate so far. ``emit`` prints (or logs) one line."""

    def __init__(self, emit: Callable[[str], None], t_start: float, t_end: float,
                 label: str = "t"):
        self.emit, self.t_start, self.t_end, self.label = emit, t_start, t_end, label
        self.wall0 = time.perf_counter()

    def wall(self) -> float:
        return time.perf_counter() - self.wall0

    def report(self, t: float, step: int, fields: str = "") -> None:
        wall = self.wall()
        rate = (t - self.t_start) / wall if wall > 0 else 0.0
        eta = (self.t_end - t) / rate if rate > 0 else math.inf
        self.emit(f"{self.label} = {t:9.3f} / {self.t_end:g}  step {step:7d}  "
                  f"{fields + '  ' if fields else ''}wall {fmt_wall(wall)}  ETA {fmt_wall(eta)}")


def advance(clock: Callable[[], float], step: Callable[[float], None], t_end: float,
            outputs: list[Output] = (), after_step: Callable[[], None] | None = None,
            max_steps: int | None = None, longest_step: float | None = None,
            before_landing: Callable[[], None] | None = None,
            should_stop: Callable[[], bool] | None = None) -> bool:
    """Call ``step(max_dt)`` until ``clock()`` reaches ``t_end`` (``max_dt`` is the time
    left, so the last step lands on it) or ``max_steps`` steps are done; after each step
    call ``after_step()`` then write the outputs that fell due. Once the time left is at
    most ``longest_step`` (the largest step the source can take), ``before_landing()`` is
    called once: the only step that depends on ``t_end`` may follow, and a checkpoint
    there lets a later extension retake it as a longer run would. ``should_stop()``, asked
    after each step and its outputs, ends the loop early (a wall-time budget). Returns True
    when the end time was reached."""
    steps_left = math.inf if max_steps is None else max_steps
    landing_called = False
    while not reached(clock(), t_end):
        if steps_left <= 0:
            return False
        left = t_end - clock()
        if (before_landing is not None and not landing_called and longest_step is not None
                and left <= longest_step * (1 + 1e-12)):
            landing_called = True
            before_landing()
        steps_left -= 1
        step(left)
        if after_step is not None:
            after_step()
        t = clock()
        for out in outputs:
            if reached(t, out.next):
                out.write()
                out.schedule(t)
        if should_stop is not None and should_stop() and not reached(t, t_end):
            return False
    return True
