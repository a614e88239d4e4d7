"""Scripted mode: frame-indexed actions for tests and demos (``glintview view --script FILE``).

A script is a JSON file: a list of actions (or ``{"actions": [...]}``), run
in order, each no earlier than its ``frame`` if it has one::

    [{"do": "slider", "key": "material.density", "position": 0.8},
     {"do": "edit", "file": "shade.frag", "replace": ["color * 1.0", "color * 0.5"]},
     {"do": "wait_reload"},
     {"do": "screenshot", "path": "out/a.png", "what": "scene"},
     {"do": "report", "path": "out/state.json"}]

Actions (optional fields in brackets):

* ``set`` key value [side]: through the model, as ``--set`` (a string value is parsed as ``--set`` text);
* ``slider`` key position [axis u|v] [side]: the function the panel's slider calls;
* ``drag`` key position [axis]: real mouse events, fed to imgui, drag that slider on the panel;
* ``drag_view`` dx dy [button 0 orbit|1 pan] [frames] [at [fx, fy]]: a mouse drag in the viewport
  (or on the A/B divider when ``at`` is on it), spread over ``frames`` frames;
* ``camera`` preset | ``reset`` | ``orbit`` dx dy | ``pan`` dx dy | ``zoom`` steps;
* ``compare`` [on] [divider] [edit A|B]; ``copy`` from to;
* ``edit`` file (relative to the shaders root) and one of ``replace`` [old, new], ``append`` text, ``text``;
  written atomically (as editors save), the time noted for ``wait_reload``;
* ``delete`` file: remove a file under the shaders root (an editor's save by delete and rename; the
  library keeps the last good program until the file is back);
* ``wait_reload`` [timeout]: until the library rebuilt (or failed to rebuild) after the last edit, and a
  successful rebuild's image is on screen;
* ``wait_idle`` [timeout]: until no coarse image awaits refinement (nor a stand-in sky its own); ``wait_frames`` n;
* ``screenshot`` path [what window|scene]; ``report`` path (JSON: values, uniforms, shader
  problems, reload latencies, timings, CPU per frame);
* ``save_preset`` path; ``load_preset`` path; ``quit``;
* ``record`` [path] [frames] [fps]: start recording the view (glintview/viewer/record.py), every frame
  from this one on; it stops by itself after ``frames``, at ``stop_record``, or when the run ends.

The script is checked before the window opens: an unknown action or a
missing field is bad input (exit 2) naming the file and the action.
"""

from __future__ import annotations

import json
import os
import tempfile
import time
from dataclasses import dataclass
from pathlib import Path

from glintview.errors import BadInput, WorkFailed

# action -> (required fields, optional fields)
ACTIONS: dict[str, tuple[tuple[str, ...], tuple[str, ...]]] = {
    "set": (("key", "value"), ("side",)),
    "slider": (("key", "position"), ("axis", "side")),
    "drag": (("key", "position"), ("axis",)),
    "drag_view": (("dx", "dy"), ("button", "frames", "at")),
    "camera": (("preset",), ()),
    "reset": ((), ()),
    "orbit": (("dx", "dy"), ()),
    "pan": (("dx", "dy"), ()),
    "zoom": (("steps",), ()),
    "compare": ((), ("on", "divider", "edit")),
    "copy": (("from", "to"), ()),
    "edit": (("file",), ("replace", "append", "text")),
    "delete": (("file",), ()),
    "wait_reload": ((), ("timeout",)),
    "wait_idle": ((), ("timeout",)),
    "wait_frames": (("n",), ()),
    "screenshot": (("path",), ("what",)),
    "report": (("path",), ()),
    "save_preset": (("path",), ()),
    "load_preset": (("path",), ()),
    "record": ((), ("path", "frames", "fps")),
    "stop_record": ((), ()),
    "quit": ((), ()),
}


@dataclass(frozen=True)
class Action:
    index: int
    do: str
    args: dict
    frame: int | None = None

    def where(self, path) -> str:
        return f"{path}: action {self.index} ({self.do})"


class ScriptFailed(WorkFailed):
    """A script action could not be carried out (exit status 1)."""


def load(path: str | os.PathLike) -> list[Action]:
    path = Path(path)
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except FileNotFoundError:
        raise BadInput(f"{path}: no such script file") from None
    except (OSError, UnicodeDecodeError) as e:
        raise BadInput(f"{path}: cannot read the script: {e}") from None
    except json.JSONDecodeError as e:
        raise BadInput(f"{path}:{e.lineno}: not valid JSON: {e.msg}") from None
    return parse(data, str(path))


def parse(data, where: str) -> list[Action]:
    if isinstance(data, dict):
        if set(data) != {"actions"}:
            raise BadInput(f"{where}: expected a list of actions, or an object with only \"actions\"")
        data = data["actions"]
    if not isinstance(data, list):
        raise BadInput(f"{where}: expected a list of actions")
    out = []
    for i, raw in enumerate(data, 1):
        if not isinstance(raw, dict) or not isinstance(raw.get("do"), str):
            raise BadInput(f"{where}: action {i}: expected an object with \"do\": one of {', '.join(ACTIONS)}")
        do = raw["do"]
        if do not in ACTIONS:
            raise BadInput(f"{where}: action {i}: unknown action {do!r}; expected one of {', '.join(ACTIONS)}")
        required, optional = ACTIONS[do]
        args = {k: v for k, v in raw.items() if k not in ("do", "frame")}
        for k in required:
            if k not in args:
                raise BadInput(f"{where}: action {i} ({do}): missing {k!r}")
        for k in args:
            if k not in required and k not in optional:
                raise BadInput(f"{where}: action {i} ({do}): unknown field {k!r}; expected {', '.join(required + optional) or 'none'}")
        if "key" in args and not isinstance(args["key"], str):
            raise BadInput(f"{where}: action {i} ({do}): key must be a parameter key (a string), got {args['key']!r}")
        frame = raw.get("frame")
        if frame is not None and (isinstance(frame, bool) or not isinstance(frame, int) or frame < 0):
            raise BadInput(f"{where}: action {i} ({do}): frame must be a whole number >= 0, got {frame!r}")
        if do == "edit" and sum(k in args for k in ("replace", "append", "text")) != 1:
            raise BadInput(f"{where}: action {i} (edit): give exactly one of replace [old, new], append or text")
        if do == "edit" and "replace" in args:
            r = args["replace"]
            if not (isinstance(r, list) and len(r) == 2 and all(isinstance(x, str) for x in r)):
                raise BadInput(f"{where}: action {i} (edit): replace must be [old, new] (two strings)")
        if "at" in args and not (isinstance(args["at"], list) and len(args["at"]) == 2
                                 and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in args["at"])):
            raise BadInput(f"{where}: action {i} ({do}): at must be [fx, fy], fractions of the viewport")
        for k in ("button", "frames"):
            if k in args and (isinstance(args[k], bool) or not isinstance(args[k], int) or args[k] < 0):
                raise BadInput(f"{where}: action {i} ({do}): {k} must be a whole number, got {args[k]!r}")
        for k in ("position", "dx", "dy", "steps", "divider", "timeout", "fps"):
            if k in args and (isinstance(args[k], bool) or not isinstance(args[k], (int, float))):
                raise BadInput(f"{where}: action {i} ({do}): {k} must be a number, got {args[k]!r}")
        if "axis" in args and args["axis"] not in ("u", "v", None):
            raise BadInput(f"{where}: action {i} ({do}): axis must be \"u\" or \"v\"")
        if do == "screenshot" and args.get("what", "window") not in ("window", "scene"):
            raise BadInput(f"{where}: action {i} (screenshot): what must be \"window\" or \"scene\"")
        out.append(Action(i, do, args, frame))
    return out


KEYED = ("set", "slider", "drag")  # the actions that name a parameter


def check_keys(actions: list[Action], registry, where: str) -> None:
    """Every parameter key the script names must exist, before a window opens (exit 2).

    A method's own switch may name a method that the script itself creates
    (an ``edit`` of ``glints/NAME.glsl``): that one is checked when it runs.
    """
    created = {Path(a.args["file"]).stem for a in actions
               if a.do == "edit" and Path(a.args["file"]).parent.as_posix() == "glints"}
    for a in actions:
        if a.do not in KEYED:
            continue
        key = a.args["key"]
        parts = str(key).split(".")
        if len(parts) == 3 and parts[0] == "material" and parts[1] in created:
            continue
        registry.get(key, a.where(where))


def write_atomic(path: Path, text: str) -> None:
    """As an editor saves: a temporary file beside the target, renamed over it."""
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.unlink(tmp)
        raise


class Runner:
    """Runs the actions against a viewer, one frame step at a time (each action is a generator)."""

    def __init__(self, actions: list[Action], viewer, where: str = "script"):
        self.actions = list(actions)
        self.viewer = viewer
        self.where = where
        self._i = 0
        self._current = None
        self.last_edit: float | None = None  # time.time() of the last edit
        self.last_edit_path: Path | None = None  # and the file it wrote
        self.quit = False
        self.log: list[str] = []
        self.edits: list[list] = []  # [time.time(), file, "edit" | "delete"] of every edit and delete, in order

    @property
    def done(self) -> bool:
        return self.quit or (self._i >= len(self.actions) and self._current is None)

    def step(self, frame: int) -> None:
        """Advance: run actions until one waits for a later frame. Raises ScriptFailed."""
        while not self.done:
            if self._current is None:
                a = self.actions[self._i]
                if a.frame is not None and frame < a.frame:
                    return
                self._i += 1
                self._current = (a, getattr(self, f"_do_{a.do}")(a))
            a, gen = self._current
            try:
                next(gen)
                return  # the action waits for the next frame
            except StopIteration:
                self._current = None
                self.log.append(f"frame {frame}: {a.do} done")
            except ScriptFailed:
                raise
            except BadInput as e:  # a key or value of the script: bad input (exit 2), its location said once
                where = a.where(self.where)
                raise BadInput(str(e) if str(e).startswith(where) else f"{where}: {e}") from e
            except (WorkFailed, OSError, ValueError, KeyError) as e:
                raise ScriptFailed(f"{a.where(self.where)}: {e}") from e

    # ------------------------------------------------------------ actions
    def _do_set(self, a):
        v = self.viewer
        p = v.registry.get(a.args["key"], a.where(self.where))
        value = a.args["value"]
        if isinstance(value, str) and p.kind != "choice":
            value = p.parse_text(value, a.where(self.where))
        v.model.set(p.key, value, a.args.get("side"), where=a.where(self.where))
        return
        yield

    def _do_slider(self, a):
        from glintview.viewer import sliders

        v = self.viewer
        p = v.registry.get(a.args["key"], a.where(self.where))
        if sliders.widget(p) != "slider":
            raise ScriptFailed(f"{a.where(self.where)}: {p.key} has no slider (it is a {sliders.widget(p)})")
        axis = {"u": 0, "v": 1}.get(a.args.get("axis"))
        linked = axis is None
        sliders.apply_slider(v.model, p, float(a.args["position"]), axis=axis, linked=linked, side=a.args.get("side"))
        return
        yield

    def _do_drag(self, a):
        from imgui_bundle import imgui

        v = self.viewer
        key = a.args["key"]
        p = v.registry.get(key, a.where(self.where))
        axis = {"u": 0, "v": 1}.get(a.args.get("axis"))
        if axis is not None:
            v.panel.widgets.linked[(v.model.editing, p.key)] = False
        v.panel.open_section_of(p.key)
        v.panel.widgets.reveal = p.key
        for _ in range(3):  # open, lay out, scroll into view
            yield
        rect = v.panel.widgets.rect(p.key, axis)
        if rect is None:
            raise ScriptFailed(f"{a.where(self.where)}: no slider of {p.key} on the panel")
        x0, y0, x1, y1 = rect
        from glintview.viewer import sliders

        grab = imgui.get_style().grab_min_size
        pad = imgui.get_style().frame_padding.x
        def x_at(t):
            return x0 + pad + grab / 2 + t * (x1 - x0 - 2 * pad - grab)
        y = (y0 + y1) / 2
        value = v.model.get(p.key)
        start = sliders.position(p, value[axis or 0] if p.kind == "vec2" else value)
        io = imgui.get_io()
        io.add_mouse_pos_event(x_at(start), y)
        yield
        io.add_mouse_button_event(0, True)
        yield
        target = float(a.args["position"])
        for k in (1, 2, 3):  # a few motion events, as a hand makes
            io.add_mouse_pos_event(x_at(start + (target - start) * k / 3), y)
            yield
        io.add_mouse_button_event(0, False)
        yield
        io.add_mouse_pos_event(-1.0, -1.0)  # the mouse leaves: nothing stays hovered
        yield

    def _do_drag_view(self, a):
        from imgui_bundle import imgui

        v = self.viewer
        x, y, w, h = v.view_rect
        fx, fy = a.args.get("at", [0.5, 0.5])
        px, py = x + fx * w, y + fy * h
        button = int(a.args.get("button", 0))
        n = max(1, int(a.args.get("frames", 10)))
        io = imgui.get_io()
        io.add_mouse_pos_event(px, py)
        yield
        io.add_mouse_button_event(button, True)
        yield
        for k in range(1, n + 1):
            io.add_mouse_pos_event(px + float(a.args["dx"]) * k / n, py + float(a.args["dy"]) * k / n)
            yield
        io.add_mouse_button_event(button, False)
        yield
        io.add_mouse_pos_event(-1.0, -1.0)
        yield

    def _do_camera(self, a):
        self.viewer.select_camera(a.args["preset"])
        return
        yield

    def _do_reset(self, a):
        self.viewer.reset_camera()
        return
        yield

    def _do_orbit(self, a):
        self.viewer.move_camera("orbit", float(a.args["dx"]), float(a.args["dy"]))
        return
        yield

    def _do_pan(self, a):
        self.viewer.move_camera("pan", float(a.args["dx"]), float(a.args["dy"]))
        return
        yield

    def _do_zoom(self, a):
        self.viewer.move_camera("zoom", float(a.args["steps"]), 0.0)
        return
        yield

    def _do_compare(self, a):
        self.viewer.model.set_compare(a.args.get("on"), a.args.get("divider"), a.args.get("edit"))
        return
        yield

    def _do_copy(self, a):
        self.viewer.model.copy_side(a.args["from"], a.args["to"])
        return
        yield

    def _do_edit(self, a):
        root = self.viewer.shaders_root.resolve()
        path = (root / a.args["file"]).resolve()
        if root not in path.parents:
            raise ScriptFailed(f"{a.where(self.where)}: {a.args['file']}: not a file under the shaders root {root}")
        old = path.read_text(encoding="utf-8") if path.exists() else ""
        if "replace" in a.args:
            before, after = a.args["replace"]
            if before not in old:
                raise ScriptFailed(f"{a.where(self.where)}: {a.args['file']}: text to replace not found: {before!r}")
            new = old.replace(before, after, 1)
        elif "append" in a.args:
            new = old + a.args["append"]
        else:
            new = a.args["text"]
        self.last_edit = time.time()
        self.last_edit_path = path
        self.edits.append([self.last_edit, a.args["file"], "edit"])
        write_atomic(path, new)
        return
        yield

    def _do_delete(self, a):
        root = self.viewer.shaders_root.resolve()
        path = (root / a.args["file"]).resolve()
        if root not in path.parents or not path.is_file():
            raise ScriptFailed(f"{a.where(self.where)}: {a.args['file']}: not a file under the shaders root {root}")
        self.edits.append([time.time(), a.args["file"], "delete"])
        path.unlink()
        return
        yield

    def _do_wait_reload(self, a):
        v = self.viewer
        if self.last_edit is None:
            raise ScriptFailed(f"{a.where(self.where)}: no edit to wait for")
        deadline = time.monotonic() + float(a.args.get("timeout", 30.0))
        # a file that built programs use: wait for their rebuild, not only the method list's re-read
        # (a method file's save re-reads the list first; a second save before the rebuild would merge)
        from glintview.viewer.reload import label

        edited = self.last_edit_path
        users = {label(h) for h in v.library.handles if edited in {Path(f).resolve() for f in h.files}}
        while True:
            events = [e for e in v.reloader.events if e.when >= self.last_edit and (not users or e.program in users)]
            if events and not v.reloader.awaiting_image and not v.render_pending():
                return
            if time.monotonic() > deadline:
                raise ScriptFailed(f"{a.where(self.where)}: no reload within {a.args.get('timeout', 30.0)} s of the edit")
            yield

    def _do_wait_idle(self, a):
        v = self.viewer
        deadline = time.monotonic() + float(a.args.get("timeout", 30.0))
        yield  # let the previous actions' changes render first
        while v.render_pending():
            if time.monotonic() > deadline:
                raise ScriptFailed(f"{a.where(self.where)}: still refining after {a.args.get('timeout', 30.0)} s")
            yield

    def _do_wait_frames(self, a):
        for _ in range(int(a.args["n"])):
            yield

    def _do_screenshot(self, a):
        self.viewer.request_screenshot(Path(a.args["path"]), a.args.get("what", "window"))
        yield  # written at the end of this frame

    def _do_report(self, a):
        self.viewer.write_report(Path(a.args["path"]))
        return
        yield

    def _do_save_preset(self, a):
        self.viewer.save_preset(a.args["path"], strict=True)
        return
        yield

    def _do_load_preset(self, a):
        self.viewer.load_preset(a.args["path"], strict=True)
        return
        yield

    def _do_record(self, a):
        rec = self.viewer.recorder
        rec.start(a.args.get("path"), a.args.get("frames"), a.args.get("fps"))
        return
        yield

    def _do_stop_record(self, a):
        self.viewer.recorder.stop()
        return
        yield

    def _do_quit(self, a):
        self.quit = True
        return
        yield
