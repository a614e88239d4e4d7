"""The in-process copies of prefiltered environments are bounded (glintview/environment/cache.py): a light
dragged under the sky makes a sky per sun direction, and the viewer soak found every one of them kept."""

import numpy as np
import pytest

from glintview.environment import cache


pytestmark = pytest.mark.usefixtures("env_cache")  # conftest.py: a private cache folder, empty memory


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


def test_the_disk_keeps_the_most_recently_written_entries_of_each_kind(tmp_path, monkeypatch):
    monkeypatch.setattr(cache, "DISK_ENTRIES", 3)
    for i in range(5):
        cache.cached("sky", {"i": i}, lambda i=i: {"radiance": np.full((2, 4, 3), float(i), np.float32)}, "test")
    cache.cached("file", {"i": 0}, lambda: {"radiance": np.zeros((2, 4, 3), np.float32)}, "test")
    folder = tmp_path / "cache" / "environment"
    assert len(list(folder.glob("sky-*.npz"))) == 3 and len(list(folder.glob("file-*.npz"))) == 1
    cache.forget_memory()
    made = []
    cache.cached("sky", {"i": 4}, lambda: made.append(4) or {"radiance": np.zeros((2, 4, 3), np.float32)}, "test")
    cache.cached("sky", {"i": 0}, lambda: made.append(0) or {"radiance": np.zeros((2, 4, 3), np.float32)}, "test")
    assert made == [0]  # the newest was kept, the oldest pruned
