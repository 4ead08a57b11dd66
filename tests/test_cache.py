"""The memory-bounded cache of built solvers (brach_ocp.cache)."""

from __future__ import annotations

import gc
import weakref

import pytest

import brach_ocp as bo
from brach_ocp import cache
from brach_ocp.methods.collocation_nlp import Grid, collocation_transcription

MB = 2**20


@pytest.fixture
def budget():
    """Set a budget for one test; the environment's (or the default) afterwards."""
    yield cache.set_budget
    cache.set_budget(None)


@cache.bounded_cache
def _block(index: int, megabytes: int) -> bytearray:
    """A cache entry that holds ``megabytes`` MiB of heap."""
    return bytearray(megabytes * MB)


def test_entries_are_charged_their_heap_and_evicted_least_recent_first(budget):
    budget(4.5)
    blocks = [_block(index, 1) for index in range(6)]
    info = cache.cache_info()
    assert info.budget == int(4.5 * MB)
    assert info.bytes <= info.budget
    sizes = cache.entry_sizes()
    # four 1 MiB blocks fit in 4.5 MiB, five do not: the first two built were dropped
    assert len(sizes) == 4
    assert all(MB <= size <= MB + 64 * 1024 for size in sizes)
    assert _block(5, 1) is blocks[5]  # still stored: the same object
    assert _block(0, 1) is not blocks[0]  # evicted: built again
    assert len(cache.entry_sizes()) == 4


def test_an_entry_larger_than_the_budget_is_returned_but_not_kept(budget):
    budget(1.0)
    first = _block(100, 2)
    assert len(first) == 2 * MB
    assert cache.cache_info().bytes <= MB
    assert _block(100, 2) is not first


def test_entries_built_inside_an_entry_are_not_charged_twice(budget):
    budget(64.0)

    @cache.bounded_cache
    def outer() -> tuple:
        return _block(200, 3), bytearray(2 * MB)

    outer()
    sizes = cache.entry_sizes()[-2:]  # the inner block is stored first, then the outer entry
    assert 3 * MB <= sizes[0] <= 3 * MB + 64 * 1024
    assert 2 * MB <= sizes[1] <= 2 * MB + 64 * 1024


def test_charged_adds_what_is_built_on_first_use(budget):
    budget(64.0)
    holder = _block(300, 1)
    before = cache.entry_sizes()[-1]
    with cache.charged(holder):
        extra = bytearray(2 * MB)
    assert 2 * MB <= cache.entry_sizes()[-1] - before <= 2 * MB + 64 * 1024
    assert len(extra) == 2 * MB


#: Above the 12 MB of the largest transcription of the test below, below the 24 MB of all four.
SMALL_BUDGET_MB = 16.0


def test_solver_caches_stay_within_a_small_budget_and_still_solve(budget):
    budget(SMALL_BUDGET_MB)
    problem = bo.Problem.paper(drag="linear", c=0.01)
    for intervals in (10, 20, 40, 80):  # one level each (about 0.15 MB per interval)
        solution = bo.solve(problem, "collocation", intervals=intervals)
        assert solution.success
        assert solution.final_time == pytest.approx(10.4305917783, rel=1e-9)
        info = cache.cache_info()
        assert info.bytes <= info.budget
    assert cache.cache_info().evictions > 0
    # a transcription costs memory: the 80-interval one, kept last, is charged megabytes
    assert max(cache.entry_sizes()) > MB
    assert collocation_transcription.cache_info().budget == SMALL_BUDGET_MB * MB


def test_the_budget_comes_from_the_environment(monkeypatch):
    monkeypatch.setenv(cache.BUDGET_VARIABLE, "100")
    assert cache._budget_from_environment() == 100 * MB
    monkeypatch.delenv(cache.BUDGET_VARIABLE)
    assert cache._budget_from_environment() == int(cache.DEFAULT_BUDGET_MB * MB)
    assert cache.DEFAULT_BUDGET_MB == 512.0
    for bad in ("lots", "-1", "inf", "nan"):
        monkeypatch.setenv(cache.BUDGET_VARIABLE, bad)
        with pytest.raises(ValueError, match=f"expected e.g. 512, got '{bad}'"):
            cache._budget_from_environment()


def test_an_evicted_transcription_is_freed_at_once_not_by_the_cycle_collector():
    """The solvers refer weakly to the transcription that holds them: with the cyclic garbage
    collector off, dropping the cache frees a solved transcription (and CasADi's memory) at
    once."""
    problem = bo.Problem.paper()
    transcription = collocation_transcription(
        problem.time_model, Grid("graph", 10, 3, "legendre", 1e-10, 500)
    )
    assert transcription.solve(problem, "collocation", None).success
    stored = weakref.ref(transcription)
    del transcription
    gc.disable()
    try:
        cache.clear()
        assert stored() is None
    finally:
        gc.enable()
