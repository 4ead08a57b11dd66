"""Built solvers kept in memory up to a byte budget, least recently used evicted first.

Building a transcription or a shooting system (CasADi expression graphs, their derivatives,
Ipopt's or the rootfinder's working memory) costs from a few to some hundred megabytes, and
reusing it is what makes a sweep fast. A count bound does not bound the memory: one entry of a
fine mesh can weigh as much as a hundred coarse ones. :func:`bounded_cache` instead charges each
entry the growth of the process heap while it was built and keeps the total of all bounded
caches of the process under one budget, evicting the least recently used entries of any of them.

Before an entry is built, entries are evicted to make room for one as large as the largest
that function has built, so the budget also holds during the build; memory freed by evictions
is handed back to the system (glibc's ``malloc_trim``).

The budget is ``DEFAULT_BUDGET_MB`` megabytes unless the environment variable
``BRACH_OCP_CACHE_MB`` gives another (read when the first entry is stored; ``0`` keeps nothing
beyond the entry just built). :func:`set_budget` changes it at run time.

How an entry is measured: on glibc (Linux) the bytes in use by ``malloc`` (``mallinfo2``), which
is where CasADi and Ipopt allocate; elsewhere the resident set size. The estimate of an entry
is the growth during its build, less that of entries built inside it (they are charged
separately). Parts built later on first use are added with :func:`charged`.
"""

from __future__ import annotations

import ctypes
import ctypes.util
import functools
import os
import sys
import threading
from collections import OrderedDict
from collections.abc import Callable, Hashable, Iterator
from contextlib import contextmanager
from dataclasses import dataclass
from typing import Any

#: Budget of all bounded caches together, in MB, when ``BRACH_OCP_CACHE_MB`` is not set.
DEFAULT_BUDGET_MB = 512.0
#: The environment variable that overrides :data:`DEFAULT_BUDGET_MB`.
BUDGET_VARIABLE = "BRACH_OCP_CACHE_MB"


class _MallInfo2(ctypes.Structure):
    _fields_ = [
        (name, ctypes.c_size_t)
        for name in (
            "arena",
            "ordblks",
            "smblks",
            "hblks",
            "hblkhd",
            "usmblks",
            "fsmblks",
            "uordblks",
            "fordblks",
            "keepcost",
        )
    ]


def _libc() -> ctypes.CDLL | None:
    """glibc on Linux (loaded once: ``find_library`` runs ``ldconfig``), else None."""
    if not sys.platform.startswith("linux"):
        return None
    try:
        return ctypes.CDLL(ctypes.util.find_library("c") or "libc.so.6")
    except OSError:
        return None


_LIBC = _libc()


def _mallinfo2() -> Callable[[], int] | None:
    """Bytes in use by glibc's ``malloc`` (small blocks and mapped ones), if available."""
    function = getattr(_LIBC, "mallinfo2", None)
    if function is None:
        return None
    function.restype = _MallInfo2

    def in_use() -> int:
        info = function()
        return int(info.uordblks + info.hblkhd)

    return in_use


def _resident() -> int:
    """Resident set size in bytes (``/proc/self/statm``, else the peak from ``getrusage``)."""
    try:
        with open("/proc/self/statm") as f:
            return int(f.read().split()[1]) * os.sysconf("SC_PAGE_SIZE")
    except (OSError, ValueError, IndexError):
        import resource

        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        return int(peak) * (1 if sys.platform == "darwin" else 1024)


def _malloc_trim() -> Callable[[], None]:
    """glibc's ``malloc_trim(0)`` (give freed heap back to the system), else a no-op."""
    trim = getattr(_LIBC, "malloc_trim", None)
    if trim is None:
        return lambda: None
    return lambda: trim(0) and None


_trim = _malloc_trim()

#: The memory measure used to charge entries, in bytes.
heap_bytes: Callable[[], int] = _mallinfo2() or _resident


def resident_bytes() -> int:
    """The process's resident set size in bytes (for reports and benchmarks)."""
    return _resident()


def _budget_from_environment() -> int:
    """The budget in bytes from ``BRACH_OCP_CACHE_MB``, or the default."""
    text = os.environ.get(BUDGET_VARIABLE, "").strip()
    if not text:
        return int(DEFAULT_BUDGET_MB * 2**20)
    try:
        value = float(text)
    except ValueError:
        value = -1.0
    if not value >= 0 or value == float("inf"):
        raise ValueError(
            f"{BUDGET_VARIABLE} must be a finite number of MB >= 0, expected e.g. 512, got {text!r}"
        )
    return int(value * 2**20)


@dataclass
class _Entry:
    value: Any
    size: int


class _Store:
    """All bounded entries of the process, in order of last use, with their sizes."""

    def __init__(self) -> None:
        self.entries: OrderedDict[tuple, _Entry] = OrderedDict()
        self.total = 0
        self.budget: int | None = None
        self.evictions = 0
        self.lock = threading.RLock()
        #: Heap growth of entries built inside the build in progress, per nesting level.
        self.nested: list[int] = []

    def limit(self) -> int:
        if self.budget is None:
            self.budget = _budget_from_environment()
        return self.budget

    def add(self, key: tuple, value: Any, size: int) -> None:
        old = self.entries.pop(key, None)
        if old is not None:
            self.total -= old.size
        self.entries[key] = _Entry(value, size)
        self.total += size
        self.shrink()

    def charge(self, key: tuple, size: int) -> None:
        entry = self.entries.get(key)
        if entry is not None:
            self.entries.move_to_end(key)
            entry.size += size
            self.total += size
            self.shrink()

    def shrink(self) -> None:
        """Evict least recently used entries until the total is within the budget (the entry
        just built goes too if it alone exceeds the budget: its caller still gets it)."""
        self.reserve(0)

    def reserve(self, size: int) -> None:
        """Evict least recently used entries until ``size`` more bytes fit in the budget."""
        limit, evicted = self.limit(), False
        while self.total + size > limit and self.entries:
            self._evict(next(iter(self.entries)))
            evicted = True
        if evicted:
            _trim()

    def _evict(self, key: tuple) -> None:
        entry = self.entries.pop(key)
        self.total -= entry.size
        self.evictions += 1

    def clear(self, owner: int | None = None) -> None:
        for key in [k for k in self.entries if owner is None or k[0] == owner]:
            self._evict(key)


_STORE = _Store()


@dataclass(frozen=True)
class CacheInfo:
    """State of the bounded caches: entries, their estimated bytes, budget, evictions."""

    entries: int
    bytes: int
    budget: int
    evictions: int


def cache_info() -> CacheInfo:
    """The entries of every bounded cache of the process and their estimated total size."""
    with _STORE.lock:
        return CacheInfo(len(_STORE.entries), _STORE.total, _STORE.limit(), _STORE.evictions)


def entry_sizes() -> list[int]:
    """Estimated bytes of each stored entry, least recently used first."""
    with _STORE.lock:
        return [entry.size for entry in _STORE.entries.values()]


def set_budget(megabytes: float | None) -> None:
    """Set the budget of all bounded caches in MB (``None``: back to the environment's or the
    default) and evict down to it."""
    with _STORE.lock:
        if megabytes is not None and not megabytes >= 0:
            raise ValueError(f"cache budget: expected a number of MB >= 0, got {megabytes!r}")
        _STORE.budget = None if megabytes is None else int(megabytes * 2**20)
        _STORE.shrink()


def kept(store: dict, key: Any, make: Callable[[], Any], limit: int) -> Any:
    """``store[key]``, made by ``make()`` on first use; the store is emptied once it holds
    ``limit`` entries (a sweep over ever new keys does not grow it). For the small per-object
    stores of values cheap to remake (packed bounds, posed problems), beside
    :func:`bounded_cache`'s memory-bounded caches of built solvers."""
    if key not in store:
        if len(store) >= limit:
            store.clear()
        store[key] = make()
    return store[key]


def clear() -> None:
    """Drop every entry of every bounded cache."""
    with _STORE.lock:
        _STORE.clear()


@contextmanager
def _measured() -> Iterator[list[int]]:
    """Heap growth of the block, less that of bounded entries built inside it; the result is
    the single item of the yielded list."""
    _STORE.nested.append(0)
    start = heap_bytes()
    result = [0]
    try:
        yield result
    finally:
        inner = _STORE.nested.pop()
        grown = max(heap_bytes() - start, 0)
        result[0] = max(grown - inner, 0)
        if _STORE.nested:
            _STORE.nested[-1] += grown


@contextmanager
def charged(value: Any) -> Iterator[None]:
    """Charge the heap growth of the block to the cached entry whose value is ``value``.

    For parts of a cached object built on first use (a solver variant, a derived function).
    Does nothing if ``value`` is not (or no longer) stored.
    """
    with _STORE.lock, _measured() as size:
        yield
    with _STORE.lock:
        for key, entry in _STORE.entries.items():
            if entry.value is value:
                _STORE.charge(key, size[0])
                break


def bounded_cache(function: Callable) -> Callable:
    """Memoize ``function`` (hashable arguments) in the process-wide memory-bounded store.

    Each result is charged the heap growth of its build; once the total of all bounded caches
    exceeds the budget (:data:`DEFAULT_BUDGET_MB`, ``BRACH_OCP_CACHE_MB``), the least recently
    used entries are dropped. The wrapper has ``cache_clear()`` (this function's entries) and
    ``cache_info()`` (:func:`cache_info`, all caches).
    """
    owner = id(function)
    largest = [0]

    @functools.wraps(function)
    def wrapper(*args: Hashable, **kwargs: Hashable) -> Any:
        key = (owner, args, tuple(sorted(kwargs.items())))
        with _STORE.lock:
            entry = _STORE.entries.get(key)
            if entry is not None:
                _STORE.entries.move_to_end(key)
                return entry.value
            # room for an entry as large as the largest this function built, so that the
            # budget also holds while the new entry is being built
            _STORE.reserve(largest[0])
            with _measured() as size:
                value = function(*args, **kwargs)
            largest[0] = max(largest[0], size[0])
            _STORE.add(key, value, size[0])
            return value

    def cache_clear() -> None:
        with _STORE.lock:
            _STORE.clear(owner)

    wrapper.cache_clear = cache_clear
    wrapper.cache_info = cache_info
    return wrapper
