"""Render a scene headless to a PNG (tonemapped), an EXR (linear float32) or an NPY (linear float32).

For the beauty view the NPY holds linear RGB (H, W, 3); for the other views
(ndf-ratio, level, cells, expected, anisotropy, points) it holds the raw value (H, W).
The EXR holds the same numbers as named channels (glintview.output.view_channels):
R, G, B and A for the beauty view, the view's value, ``lit`` (and ``points``) for the others.
"""

from glintview import views
from glintview.output import check_image_path, view_channels, write_exr, write_npy, write_png
from glintview.scene import parse_size
from glintview.session import Session

NAME = "render"
HELP = "render a scene (or a mesh file) to .png, .exr or .npy"


def configure(p):
    p.add_argument("scene", help="a scene file, the name of one in scenes/ (probe, fullscreen, ...), or a mesh file (.obj, .gltf, .glb, .ply)")
    p.add_argument("-o", "--output", required=True, help="output file: .png (tonemapped sRGB), .exr (linear float32 channels) or .npy (linear float32)")
    p.add_argument("--size", help="WIDTHxHEIGHT (default: the scene's render.size)")
    p.add_argument("--camera", help="a camera preset of the scene (default: the scene's camera.default)")
    p.add_argument("--method", metavar="NAME", help="glint method, a file of shaders/glints/ (as --set material.method=NAME)")
    p.add_argument("--view", choices=views.NAMES, help="what to write (default: render.view, beauty)")
    p.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                   help="override a parameter by its scene key, e.g. material.density=1e8 (repeatable)")


def run(args) -> int:
    out = check_image_path(args.output)
    size = parse_size(args.size) if args.size else None
    with Session() as s:
        scene = s.load_scene(args.scene, args.set, {"render.view": args.view} if args.view else None, args.method)
        scene.camera(args.camera)  # bad camera name: exit 2 before any GL work
        s.renderer.render(scene, args.camera, size)
        if out.suffix.lower() == ".png":
            write_png(out, s.renderer.read_ldr())
        elif out.suffix.lower() == ".exr":
            write_exr(out, view_channels(scene.values["render.view"], s.renderer.read_hdr()))
        else:
            hdr = s.renderer.read_hdr()
            write_npy(out, hdr[..., :3] if scene.values["render.view"] == "beauty" else hdr[..., 0])
    w, h = size or scene.size
    print(f"wrote {out} ({w}x{h}, {scene.values['material.method']}, view {scene.values['render.view']})")
    return 0
