"""Bounded waits for the tests that start processes or wait on a Dask cluster.

Every wait has a timeout, so that a child process that dies or hangs fails its test within that
time instead of hanging the suite. The timeouts are generous (tens of times what a wait takes on
a loaded machine): they bound a failure, they never measure speed.
"""
from __future__ import annotations

import contextlib
import queue
import signal
import subprocess
import threading
import time

import pytest

#: a child process starting up (interpreter, imports, a Dask scheduler listening) [s]
STARTUP = 120.0
#: a short run or sweep of a test, from start to end [s]
RUN = 600.0
#: polling interval of :func:`wait_until` [s]
POLL = 0.02


class LineReader:
    """The lines of a text stream, read by a thread so that a test can wait for one with a
    timeout (a blocking ``readline`` would wait forever on a child that hangs). The thread keeps
    draining the stream, so a child never blocks on a full pipe."""

    def __init__(self, stream):
        self._lines: queue.Queue = queue.Queue()
        self._seen: list[str] = []
        self._thread = threading.Thread(target=self._pump, args=(stream,), daemon=True)
        self._thread.start()

    def _pump(self, stream):
        for line in stream:
            self._lines.put(line)
        self._lines.put(None)                   # end of the stream

    def _next(self, end):
        while True:
            try:
                return self._lines.get(timeout=max(end - time.monotonic(), 0.0))
            except queue.Empty:
                return ""

    def wait_for(self, predicate, what: str, timeout: float = STARTUP) -> str:
        """The first line (from here on) for which ``predicate(line)`` is true; the test fails if
        the stream ends first or no such line comes within ``timeout`` seconds."""
        end = time.monotonic() + timeout
        while True:
            line = self._next(end)
            if line is None:
                pytest.fail(f"the stream ended before {what}; it held: {''.join(self._seen)!r}")
            if line == "":
                pytest.fail(f"no {what} within {timeout:g} s; the stream held: {''.join(self._seen)!r}")
            self._seen.append(line)
            if predicate(line):
                return line

    def rest(self, timeout: float = STARTUP) -> str:
        """Everything after the lines already taken, up to the end of the stream (the test fails
        if it does not end within ``timeout`` seconds)."""
        end = time.monotonic() + timeout
        taken = len(self._seen)
        while True:
            line = self._next(end)
            if line is None:
                return "".join(self._seen[taken:])
            if line == "":
                pytest.fail(f"the stream did not end within {timeout:g} s")
            self._seen.append(line)


def wait_until(condition, what: str, proc: subprocess.Popen | None = None, timeout: float = STARTUP):
    """Poll ``condition()`` until it is true; the test fails once ``timeout`` seconds have passed
    or as soon as the child ``proc`` has exited without the condition becoming true."""
    end = time.monotonic() + timeout
    while not condition():
        if proc is not None and proc.poll() is not None:
            if condition():
                return
            pytest.fail(f"the child process exited (code {proc.returncode}) before {what}")
        if time.monotonic() > end:
            pytest.fail(f"no {what} within {timeout:g} s")
        time.sleep(POLL)


def wait_exit(proc: subprocess.Popen, timeout: float = STARTUP) -> int:
    """The child's exit code; it is killed and the test fails if it has not exited within
    ``timeout`` seconds."""
    try:
        return proc.wait(timeout)
    except subprocess.TimeoutExpired:
        proc.kill()
        proc.wait()
        pytest.fail(f"the child process did not exit within {timeout:g} s (killed)")


def stop(procs, timeout: float = 60.0):
    """Terminate child processes (the last started first), then kill those still running after
    ``timeout`` seconds."""
    procs = list(reversed(procs))
    for p in procs:
        if p.poll() is None:
            p.terminate()
    for p in procs:
        try:
            p.wait(timeout)
        except subprocess.TimeoutExpired:
            p.kill()
            p.wait()


@contextlib.contextmanager
def deadline(seconds: float, what: str):
    """Fail the test if the block (e.g. a sweep waiting on Dask futures) has not finished within
    ``seconds``: SIGALRM interrupts the main thread's wait. Main thread only; nests."""
    def expired(signum, frame):
        pytest.fail(f"{what} did not finish within {seconds:g} s")

    previous = signal.signal(signal.SIGALRM, expired)
    outer = signal.setitimer(signal.ITIMER_REAL, seconds)[0]
    start = time.monotonic()
    try:
        yield
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0.0)
        signal.signal(signal.SIGALRM, previous)
        if outer:                               # an enclosing deadline keeps its own end
            signal.setitimer(signal.ITIMER_REAL, max(outer - (time.monotonic() - start), 1e-3))
