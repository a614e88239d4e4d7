"""What a sequence compares (``--compare METHOD_OR_SETTINGS``), and how the images are put together.

Each ``--compare`` adds a panel: a method name (``naive``: the scene with
``material.method = naive``) or settings, ``KEY=VALUE`` pairs separated by
commas (``material.zk16.coverage=points,material.zk16.swizzle=false``), on top
of the scene's values. ``side`` puts the panels next to each other (each at
the requested size, 2 px apart); ``split`` shows the left half of the first
and the right half of the second, as the viewer's A/B split does. Each panel's
name is burnt into its top-left corner.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from glintview.animate import burn
from glintview.errors import BadInput
from glintview.scene import Scene

LAYOUTS = ("side", "split")
GAP = 2  # pixels between side-by-side panels
GAP_COLOUR = (24, 24, 28)
DIVIDER_COLOUR = (230, 230, 230)


@dataclass(frozen=True)
class Panel:
    name: str
    scene: Scene


def _split_items(text: str) -> list[str]:
    """Comma-separated items; commas inside [...] belong to a value."""
    items, depth, cur = [], 0, []
    for ch in text:
        depth += ch == "["
        depth -= ch == "]"
        if ch == "," and depth == 0:
            items.append("".join(cur))
            cur = []
        else:
            cur.append(ch)
    items.append("".join(cur))
    return [i.strip() for i in items if i.strip()]


def _short(key: str, text: str) -> str:
    leaf = key.rsplit(".", 1)[-1]
    return f"{leaf}={text.strip()}"


def compare_panel(catalog, base: Scene, text: str, where: str = "--compare") -> Panel:
    """The panel ``text`` describes: a method name, or KEY=VALUE settings."""
    text = text.strip()
    if not text:
        raise BadInput(f"{where}: expected a method name (one of {', '.join(catalog.method_names)}) or "
                       f"KEY=VALUE settings, got nothing")
    if "=" not in text:
        method = catalog.check_method(text, where)
        scene = base.with_values({"material.method": method}, f"{base.label} with {where} {text}")
        return Panel(method, scene)
    changes, names = {}, []
    for item in _split_items(text):
        key, value = catalog.registry.parse_assignment(item, f"{where} {text}")
        changes[key] = value
        if key != "material.method":
            names.append(_short(key, item.partition("=")[2]))
    scene = base.with_values(changes, f"{base.label} with {where} {text}")
    catalog.warn_inert(list(changes), [scene.values["material.method"]], where=where)
    return Panel(", ".join([scene.values["material.method"], *names]), scene)


def panels(catalog, base: Scene, compares, layout: str = "side") -> list[Panel]:
    if layout not in LAYOUTS:
        raise BadInput(f"--layout: expected one of {', '.join(LAYOUTS)}, got {layout!r}")
    out = [Panel(base.values["material.method"], base)]
    out += [compare_panel(catalog, base, c) for c in compares]
    if layout == "split" and len(out) != 2:
        raise BadInput(f"--layout split: shows two panels (the scene and one --compare); got {len(out)}")
    return out


def width(size: tuple[int, int], n: int, layout: str = "side") -> int:
    """The composed frame's width for ``n`` panels of ``size``."""
    return size[0] if layout == "split" or n == 1 else n * size[0] + (n - 1) * GAP


def compose(images: list[np.ndarray], layout: str = "side", fill=GAP_COLOUR) -> np.ndarray:
    """The panels' images (H, W, C) as one frame."""
    if len(images) == 1:
        return images[0]
    if layout == "split":
        a, b = images
        x = a.shape[1] // 2
        out = np.concatenate([a[:, :x], b[:, x:]], axis=1)
        out[:, x:x + 1] = np.asarray(DIVIDER_COLOUR if out.dtype == np.uint8 else (1.0, 1.0, 1.0))[: out.shape[2]]
        return out
    h, _, c = images[0].shape
    gap = np.empty((h, GAP, c), dtype=images[0].dtype)
    gap[...] = np.asarray(fill if images[0].dtype == np.uint8 else (0.0,) * c, dtype=images[0].dtype)[:c]
    parts = []
    for i, im in enumerate(images):
        if i:
            parts.append(gap)
        parts.append(im)
    return np.concatenate(parts, axis=1)


def named(images: list[np.ndarray], names: list[str], layout: str = "side") -> list[np.ndarray]:
    """Each image with its panel's name burnt in (split: the second name at the top right)."""
    if len(images) == 1:
        return images
    if layout == "split":
        return [burn.label(images[0], names[0], "top-left"), burn.label(images[1], names[1], "top-right")]
    return [burn.label(im, n, "top-left") for im, n in zip(images, names)]
