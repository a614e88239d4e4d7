"""Hot reload in the running viewer: poll the shader library, report problems, time save-to-image.

Every frame the viewer calls :meth:`Reloader.poll` (``ShaderLibrary.poll``
stats each program's files at most every ``interval`` seconds). On the same
path the method files (``glints/*.glsl``) are watched: a file added,
removed or saved re-reads the catalog of methods (``registry.catalog``),
handed to the viewer (``on_catalog``) so that a dropped-in method is listed
and an edited ``// @param`` line becomes its control; a method file whose
declarations are malformed is a problem with file:line, left out. A broken
edit leaves the last good program serving and its error in
``handle.error``; a program that has never built (a method picked while its
file is broken) is not cached by the library, so :meth:`Reloader.ensure`
remembers the failure and retries only when one of the files it named
changes, instead of recompiling every frame. Nothing here raises for a
shader problem: problems are collected for the panel, with file:line.
"""

from __future__ import annotations

import os
import re
import time
from collections import deque
from dataclasses import dataclass, field
from pathlib import Path

from glintview.errors import BadInput
from glintview.glsl.errors import ShaderError
from glintview.methods import METHOD_DIR, method_files

_LOCATION = re.compile(r"([\w./-]+\.(?:glsl|frag|vert)):(\d+)")


def locations(message: str) -> list[tuple[str, int]]:
    """The file:line pairs a message names, in order, each once."""
    seen: dict[tuple[str, int], None] = {}
    for m in _LOCATION.finditer(message):
        seen[(m.group(1), int(m.group(2)))] = None
    return list(seen)


@dataclass(frozen=True)
class Problem:
    program: str
    message: str

    @property
    def locations(self) -> list[tuple[str, int]]:
        return locations(self.message)

    @property
    def first_location(self) -> str:
        locs = self.locations
        return f"{locs[0][0]}:{locs[0][1]}" if locs else ""


@dataclass
class ReloadEvent:
    when: float  # time.time() when the rebuild finished
    program: str
    ok: bool
    compile_s: float  # the poll that rebuilt it, compile and link included
    saved: float | None  # mtime of the newest file of the program (the save), time.time() clock
    latency_s: float | None = None  # save to the first image presented with the new program
    refined_s: float | None = None  # save to the first full-resolution image with it
    error: str | None = None
    detected: float | None = None  # time.time() when the poll that saw the change began


def label(handle) -> str:
    """``shade.frag + glints/zk16.glsl`` for a handle; the pair of files otherwise."""
    method = handle.defines.get("GLINT_METHOD")
    name = f"{handle.vertex} + {handle.fragment}"
    return f"{name} ({method.strip(chr(34))})" if isinstance(method, str) else name


def _stamp(path: Path):
    try:
        st = os.stat(path)
    except OSError:
        return None
    return (st.st_mtime_ns, st.st_size, st.st_ino)


def _newest_mtime(files) -> float | None:
    """The newest modification time of ``files`` (paths), time.time() clock."""
    times = [s[0] for s in (_stamp(p) for p in files) if s is not None]
    return max(times) / 1e9 if times else None


@dataclass
class _Failed:
    error: str
    stamps: dict = field(default_factory=dict)


METHODS_LABEL = f"{METHOD_DIR}/*.glsl (method files)"


class MethodWatch:
    """The method files of a shader tree: a new catalog when one is added, removed or saved."""

    def __init__(self, root: Path, catalog):
        self.root = Path(root)
        self.catalog = catalog
        self.error: str | None = None  # every method file unusable: the catalog is the last good one
        self._stamps = self._scan()

    def _scan(self) -> dict:
        return {p: _stamp(p) for p in method_files(self.root)}

    def poll(self):
        """The new catalog if the method files changed (None if not); never raises for a bad file."""
        from glintview.registry import catalog as make_catalog

        stamps = self._scan()
        if stamps == self._stamps:
            return None
        self._stamps = stamps
        try:
            self.catalog = make_catalog(self.root)
        except BadInput as e:
            self.error = str(e)
            return None
        self.error = None
        return self.catalog

    def newest_mtime(self) -> float | None:
        return _newest_mtime(list(self._stamps))

    def problems(self) -> list[Problem]:
        out = [Problem(f"{METHOD_DIR}/{name}.glsl", msg) for name, msg in self.catalog.broken.items()]
        if self.error:
            out.append(Problem(METHODS_LABEL, self.error))
        return out


class Reloader:
    def __init__(self, library, interval: float = 0.05, catalog=None, on_catalog=None):
        """``catalog``: the methods at start; ``on_catalog(new)`` is called when the method files change."""
        self.library = library
        self.interval = interval
        self.methods = MethodWatch(library.root, catalog) if catalog is not None else None
        self.on_catalog = on_catalog
        self._next_scan = 0.0
        self.events: deque[ReloadEvent] = deque(maxlen=50)
        self._failed: dict[str, _Failed] = {}
        self._retry: dict[str, tuple[float, float | None]] = {}  # key -> (detected, saved) of a change to retry on
        self._awaiting: list[ReloadEvent] = []
        self.generation = 0  # bumps when the image must be rendered again (a rebuild, a failure to retry)
        self.news = 0  # bumps on every rebuild, good or bad (the panel has something new to show)

    # ------------------------------------------------------------ per frame
    def poll(self) -> bool:
        """Rebuild changed programs; True when the image must be rendered again."""
        t0 = time.perf_counter()
        started = time.time()
        rebuilt = self.library.poll(min_interval=self.interval)
        changed = False
        if rebuilt:
            self.news += 1
            dt = time.perf_counter() - t0
            now = time.time()
            for h in rebuilt:
                ev = ReloadEvent(now, label(h), h.error is None, dt, _newest_mtime(h.files), error=h.error,
                                 detected=started)
                self.events.append(ev)
                if ev.ok:
                    self._awaiting.append(ev)
                    changed = True
        if self.methods is not None and time.monotonic() >= self._next_scan:
            self._next_scan = time.monotonic() + self.interval
            before = (self.methods.catalog, self.methods.error)
            t1 = time.perf_counter()
            new = self.methods.poll()
            if (self.methods.catalog, self.methods.error) != before:
                if new is not None and self.on_catalog is not None:
                    self.on_catalog(new)
                error = "\n".join(p.message for p in self.methods.problems()) or None
                ev = ReloadEvent(time.time(), METHODS_LABEL, new is not None, time.perf_counter() - t1,
                                 self.methods.newest_mtime(), error=error, detected=started)
                self.events.append(ev)
                self.news += 1
                if new is not None:
                    self._awaiting.append(ev)
                    changed = True
        for key, failed in list(self._failed.items()):
            if any(_stamp(p) != s for p, s in failed.stamps.items()):
                del self._failed[key]  # a file it named changed: the next ensure() tries again
                self._retry[key] = (started, _newest_mtime(failed.stamps))
                self.news += 1
                changed = True
        if changed:
            self.generation += 1
        return changed

    def presented(self, refined: bool = True) -> None:
        """A frame rendered after the pending rebuilds is on screen (``refined``: at full resolution)."""
        now = time.time()
        for ev in self._awaiting:
            if ev.saved is not None and ev.latency_s is None:
                ev.latency_s = now - ev.saved
            if ev.saved is not None and refined:
                ev.refined_s = now - ev.saved
        if refined:
            self._awaiting.clear()

    def ensure(self, key: str, build):
        """``build()`` (a library.program call) unless it failed before and nothing changed since.

        Returns the handle, or None after recording the problem.
        """
        if key in self._failed:
            return None
        retry = self._retry.pop(key, None)
        t0 = time.perf_counter()
        try:
            handle = build()
        except (ShaderError, BadInput) as e:
            files = getattr(e, "files", frozenset()) or frozenset(self.library.root.rglob("*"))
            self._failed[key] = _Failed(str(e), {p: _stamp(p) for p in files})
            saved = retry[1] if retry else None
            self.events.append(ReloadEvent(time.time(), key, False, time.perf_counter() - t0, saved, error=str(e),
                                           detected=retry[0] if retry else None))
            return None
        if retry is not None:  # it builds now: a reload like any other, timed to its image
            ev = ReloadEvent(time.time(), key, True, time.perf_counter() - t0, retry[1], detected=retry[0])
            self.events.append(ev)
            self._awaiting.append(ev)
        return handle

    # ------------------------------------------------------------ reading
    def problems(self) -> list[Problem]:
        out = self.methods.problems() if self.methods is not None else []
        out += [Problem(label(h), h.error) for h in self.library.handles if h.error]
        out += [Problem(key, f.error) for key, f in self._failed.items()]
        return out

    def last_latency(self) -> ReloadEvent | None:
        for ev in reversed(self.events):
            if ev.ok and ev.latency_s is not None:
                return ev
        return None

    @property
    def awaiting_image(self) -> bool:
        return bool(self._awaiting)
