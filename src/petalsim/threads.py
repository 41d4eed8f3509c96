"""How many threads petalsim's compute kernels use.

The shell kernel releases the GIL (Numba ``nogil``), so the elements are split into contiguous
chunks evaluated on a small thread pool; every element's arithmetic is the same as in one call,
so the forces are bit-identical for any thread count. An optional threaded sparse solver
(:mod:`petalsim.solvers.linalg`) uses the same count.

The count is, in order: :func:`set_threads` (the CLI's ``--threads``), the environment variable
``PETALSIM_THREADS``, else every core this process may run on.
"""
from __future__ import annotations

import functools
import os
import threading
from concurrent.futures import ThreadPoolExecutor

from .errors import InputError

__all__ = ["get_threads", "set_threads", "map_chunks", "run_balanced"]

_requested: int | None = None
_pool: ThreadPoolExecutor | None = None
_pool_size = 0
# set while a thread runs work of a parallel region: a nested region (a shell's own chunks inside
# the shells' concurrent tangents) then runs on that thread alone, so no pool worker ever waits on
# a task queued behind it
_local = threading.local()


@functools.lru_cache(maxsize=1)
def available_cores() -> int:
    """The cores this process may run on (read once: a system call, and asked for at every
    force evaluation)."""
    try:
        return max(1, len(os.sched_getaffinity(0)))
    except (AttributeError, OSError):
        return max(1, os.cpu_count() or 1)


def _parse(value, name: str) -> int:
    try:
        n = int(str(value).strip())
    except ValueError:
        raise InputError(f"{name}: must be an integer >= 1, got {value!r}") from None
    if n < 1:
        raise InputError(f"{name}: must be an integer >= 1, got {value!r}")
    return n


def set_threads(n: int | None) -> None:
    """Use ``n`` threads (``None``: back to ``PETALSIM_THREADS`` or all cores)."""
    global _requested
    _requested = None if n is None else _parse(n, "threads")


def get_threads() -> int:
    """The thread count in effect (see the module docstring)."""
    if _requested is not None:
        return _requested
    env = os.environ.get("PETALSIM_THREADS", "").strip()
    return _parse(env, "PETALSIM_THREADS") if env else available_cores()


def _get_pool(k: int) -> ThreadPoolExecutor:
    global _pool, _pool_size
    if _pool is None or _pool_size < k:
        if _pool is not None:
            _pool.shutdown(wait=False)
        _pool, _pool_size = ThreadPoolExecutor(max_workers=k, thread_name_prefix="petalsim"), k
    return _pool


def _in_region(fn, *args):
    _local.busy = True
    try:
        return fn(*args)
    finally:
        _local.busy = False


def _parallel_width(k: int) -> int:
    return 1 if getattr(_local, "busy", False) else k


def run_balanced(fn, costs) -> None:
    """Call ``fn(i)`` for every item ``i`` of ``costs`` (a work estimate per item), the items
    split into :func:`get_threads` groups of about equal total cost (largest first, each to the
    lightest group) that run concurrently; ``fn`` must release the GIL to gain anything and must
    write disjoint outputs."""
    costs = list(costs)
    k = _parallel_width(max(1, min(get_threads(), len(costs))))
    if k == 1:
        for i in range(len(costs)):
            fn(i)
        return
    groups, load = [[] for _ in range(k)], [0.0] * k
    for i in sorted(range(len(costs)), key=lambda i: -costs[i]):
        g = load.index(min(load))
        groups[g].append(i)
        load[g] += costs[i]

    def work(items):
        for i in items:
            fn(i)
    pool = _get_pool(k)
    futures = [pool.submit(_in_region, work, g) for g in groups[1:]]
    _in_region(work, groups[0])
    for f in futures:
        f.result()


def map_chunks(fn, n_items: int, min_chunk: int = 64) -> None:
    """Call ``fn(start, stop)`` on contiguous chunks of ``range(n_items)``, concurrently on up to
    :func:`get_threads` threads (chunks of at least ``min_chunk`` items; ``fn`` must release the
    GIL to gain anything and must write disjoint outputs)."""
    k = _parallel_width(max(1, min(get_threads(), n_items // max(1, min_chunk))))
    if k == 1:
        fn(0, n_items)
        return
    pool = _get_pool(k)
    bounds = [round(i * n_items / k) for i in range(k + 1)]
    futures = [pool.submit(_in_region, fn, bounds[i], bounds[i + 1]) for i in range(1, k)]
    _in_region(fn, bounds[0], bounds[1])     # the calling thread takes the first chunk
    for f in futures:
        f.result()
