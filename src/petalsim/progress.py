"""A terminal progress bar for simulations: simulated time, step rate and ETA, on stderr.

Workflow::

    bar = ProgressBar(t_end=10.0)
    for step, t in ...:
        bar.update(t, step)          # cheap: redraws at most every 0.2 s (TTY)
    bar.close("completed")

On a terminal the bar is tqdm's, redrawn in place with the step rate beside it; otherwise (CI,
a log file) it prints a plain line every ``plain_interval`` seconds of wall time, which a log
keeps as it is (tqdm's carriage returns would run into one line there).
"""
from __future__ import annotations

import collections
import math
import sys
import time

__all__ = ["ProgressBar", "format_duration"]


def format_duration(seconds: float) -> str:
    """``3725 -> '1h02m'``, ``95 -> '1m35s'``, ``4.2 -> '4.2s'``; ``'?'`` when unknown."""
    if seconds is None or not math.isfinite(seconds) or seconds < 0:
        return "?"
    if seconds < 10:
        return f"{seconds:.1f}s"
    s = int(round(seconds))
    if s < 3600:
        return f"{s // 60}m{s % 60:02d}s" if s >= 60 else f"{s}s"
    return f"{s // 3600}h{(s % 3600) // 60:02d}m"


class ProgressBar:
    """Progress of a time integration from 0 to ``t_end`` [s].

    Parameters
    ----------
    t_end
        Simulated end time [s].
    stream
        Where to write (default ``sys.stderr``).
    tty
        Force terminal (True) or plain-line (False) mode; default: ``stream.isatty()``.
    plain_interval
        Wall time between two plain lines [s].
    label
        Text before the bar.
    """

    def __init__(self, t_end: float, stream=None, *, tty: bool | None = None,
                 min_interval: float = 0.2, plain_interval: float = 10.0, label: str = ""):
        self.t_end = float(t_end)
        self.stream = sys.stderr if stream is None else stream
        self.tty = bool(getattr(self.stream, "isatty", lambda: False)()) if tty is None else tty
        self.interval = min_interval if self.tty else plain_interval
        self.label = label
        self.start = time.monotonic()
        self._last_draw = -math.inf
        self._window = collections.deque(maxlen=50)     # (wall, sim time, steps)
        self._window.append((self.start, 0.0, 0))
        self.t, self.steps = 0.0, 0
        self._tqdm = None
        if self.tty:
            from tqdm import tqdm
            self._tqdm = tqdm(total=self.t_end, file=self.stream, ncols=100, mininterval=min_interval,
                              desc=label or None, unit="s", leave=True,
                              bar_format="{desc}{bar:28} t = {n:.3f}/{total:g} s {percentage:5.1f}%"
                                         "{postfix}  elapsed {elapsed}  ETA {remaining}")

    def rates(self) -> tuple[float, float]:
        """Recent ``(steps per wall second, simulated seconds per wall second)``."""
        w0, t0, s0 = self._window[0]
        w1, t1, s1 = self._window[-1]
        dw = w1 - w0
        if dw <= 0:
            return math.nan, math.nan
        return (s1 - s0) / dw, (t1 - t0) / dw

    def eta(self) -> float:
        _, sim_rate = self.rates()
        if not sim_rate > 0:
            return math.nan
        return max(self.t_end - self.t, 0.0) / sim_rate

    def text(self) -> str:
        frac = min(max(self.t / self.t_end, 0.0), 1.0) if self.t_end > 0 else 1.0
        step_rate, _ = self.rates()
        rate = f"{step_rate:.1f} steps/s" if math.isfinite(step_rate) and self.steps else "- steps/s"
        elapsed = format_duration(time.monotonic() - self.start)
        core = (f"t = {self.t:.3f}/{self.t_end:g} s {100 * frac:5.1f}%  {rate}  "
                f"elapsed {elapsed}  ETA {format_duration(self.eta())}")
        return (self.label + " " if self.label else "") + core

    def update(self, t: float, steps: int | None = None, force: bool = False) -> None:
        """Report simulated time ``t`` [s] after ``steps`` time steps."""
        now = time.monotonic()
        self.t = float(t)
        self.steps = int(steps) if steps is not None else self.steps
        if now - self._window[-1][0] > 0.05:
            self._window.append((now, self.t, self.steps))
        if force or now - self._last_draw >= self.interval:
            self._draw()
            self._last_draw = now

    def _draw(self) -> None:
        if self._tqdm is not None:
            step_rate, _ = self.rates()
            rate = f"{step_rate:.1f} steps/s" if math.isfinite(step_rate) and self.steps else "- steps/s"
            self._tqdm.n = min(self.t, self.t_end)
            self._tqdm.set_postfix_str(rate, refresh=False)
            self._tqdm.refresh()
            return
        self.stream.write(self.text() + "\n")
        self.stream.flush()

    def close(self, message: str | None = None) -> None:
        """Draw the final state, end the line, and print ``message`` if given."""
        self._draw()
        if self._tqdm is not None:
            self._tqdm.close()
        if message:
            self.stream.write(message + "\n")
        self.stream.flush()
