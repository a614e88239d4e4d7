"""The in-process copies of prefiltered environments are bounded (glintview/environment/cache.py): a light
dragged under the sky makes a sky per sun direction, and the viewer soak found every one of them kept."""

import numpy as np
import pytest

from glintview.environment import cache


@pytest.fixture(autouse=True)
def _cache(tmp_path, monkeypatch):
    monkeypatch.setenv("GLINTVIEW_CACHE_DIR", str(tmp_path / "cache"))
    cache.forget_memory()
    yield
    cache.forget_memory()


def test_memory_keeps_the_most_recently_used_entries_only():
    made = []

    def maker(i):
        def make():
            made.append(i)
            return {"radiance": np.full((2, 4, 3), float(i), np.float32)}
        return make

    n = cache.MEMORY_ENTRIES
    for i in range(n):
        cache.cached("t", {"i": i}, maker(i), "test")
    cache.cached("t", {"i": 0}, maker(0), "test")  # used again: now the most recent
    for i in range(n, n + 3):
        cache.cached("t", {"i": i}, maker(i), "test")
    assert len(cache._memory) == n
    assert made == list(range(n + 3)), "each made once (entry 0 came from memory)"
    kept = {int(a["radiance"][0, 0, 0]) for a in cache._memory.values()}
    assert 0 in kept and 1 not in kept and n + 2 in kept, kept
    # an entry dropped from memory comes back from the disk, not made again
    a = cache.cached("t", {"i": 1}, maker(1), "test")
    assert made == list(range(n + 3)) and float(a["radiance"][0, 0, 0]) == 1.0
