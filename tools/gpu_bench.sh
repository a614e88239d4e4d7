#!/usr/bin/env bash
# The bench on a bare GPU machine (no network, Python 3.12 with numpy and pillow, no moderngl, maybe no
# GL loader libraries): gather what it needs here, run it there with one command (docs/bench.md).
#
#   tools/gpu_bench.sh           here, with network: GL loader .debs into .gl/, wheels into .whl/
#                                (both git-ignored), then print the command to run there
#   tools/gpu_bench.sh --print   print that command only
#   tools/gpu_bench.sh --run [BENCH ARGS]
#                                there, from the repository root: unpack the loaders into a private
#                                prefix (no root needed, nothing of the system replaced), install the
#                                wheels, find NVIDIA's EGL vendor file, run `glintview bench --timer gpu`
#                                and write bench.json, bench.md and bench.log to $OUT (else out/)
#
# Environment for --run: PYTHON (default python3); GPU_BENCH_ALLOW_SOFTWARE=1 to keep a table made on a
# software rasterizer (to try the script where there is no GPU; the bench says so in its warnings).
set -euo pipefail

ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
GL_DIR="$ROOT/.gl"
WHL_DIR="$ROOT/.whl"
# the loader libraries of docs/platform.md: glvnd's EGL and OpenGL dispatch (NVIDIA's driver brings the vendor side)
DEBS=(libvulkan1 libegl1 libglvnd0 libopengl0 libgl1 libglx0 libgles2)
WHEELS=(moderngl==5.13.0 glcontext pyrr multipledispatch)

die() { echo "gpu_bench: error: $*" >&2; exit 1; }

print_command() {
    cat <<'EOF'
Run this on the GPU machine, from the repository root, with .gl/ and .whl/ carried along
(they are git-ignored: name them in what travels, e.g. the device tool's carry: [".gl", ".whl"]):

    bash tools/gpu_bench.sh --run

It writes bench.json, bench.md and bench.log to $OUT (else out/); arguments after --run go to
glintview bench (e.g. --run snow --size 960x540). Bring bench.md back for docs/bench.md.
EOF
}

fetch() {
    command -v apt-get >/dev/null || die "apt-get not found: fetch the .debs (${DEBS[*]}, amd64) into .gl/ by hand"
    local py="python3"
    [ -x "$ROOT/.venv/bin/python" ] && py="$ROOT/.venv/bin/python"
    mkdir -p "$GL_DIR" "$WHL_DIR"
    rm -f "$GL_DIR"/*.deb "$WHL_DIR"/*.whl
    (cd "$GL_DIR" && apt-get download "${DEBS[@]/%/:amd64}") \
        || die "apt-get download failed (run apt-get update first?)"
    "$py" -m pip download -q --no-deps --only-binary=:all: --python-version 3.12 --implementation cp \
        --platform manylinux_2_28_x86_64 --platform manylinux_2_17_x86_64 --platform manylinux2014_x86_64 \
        -d "$WHL_DIR" "${WHEELS[@]}" || die "pip download failed"
    echo "prepared: $(ls "$GL_DIR"/*.deb | wc -l) packages in .gl/ ($(du -sh "$GL_DIR" | cut -f1)), $(ls "$WHL_DIR"/*.whl | wc -l) wheels in .whl/ ($(du -sh "$WHL_DIR" | cut -f1))"
    echo
    print_command
}

# A .deb is an ar archive holding data.tar.*: unpacked with Python where dpkg is missing.
unpack_deb() {
    local deb="$1" dest="$2"
    if command -v dpkg >/dev/null; then
        dpkg -x "$deb" "$dest"
        return
    fi
    "$PY" - "$deb" "$dest" <<'EOF'
import io, sys, tarfile
data = open(sys.argv[1], "rb").read()
assert data[:8] == b"!<arch>\n", "not a .deb (ar) archive"
pos = 8
while pos + 60 <= len(data):
    name, size = data[pos:pos + 16].decode().strip().rstrip("/"), int(data[pos + 48:pos + 58])
    body = data[pos + 60:pos + 60 + size]
    if name.startswith("data.tar"):
        archive = tarfile.open(fileobj=io.BytesIO(body), mode="r:*")
        # Python 3.12 warns without an extraction filter; "tar" keeps the library symlinks
        archive.extractall(sys.argv[2], **({"filter": "tar"} if hasattr(tarfile, "tar_filter") else {}))
        break
    pos += 60 + size + (size & 1)
else:
    sys.exit(f"{sys.argv[1]}: no data.tar member")
EOF
}

run_there() {
    cd "$ROOT"
    PY="${PYTHON:-python3}"
    local out="${OUT:-$ROOT/out}"
    mkdir -p "$out"
    local log="$out/bench.log"
    : > "$log"
    say() { echo "gpu_bench: $*" | tee -a "$log" >&2; }
    compgen -G ".gl/*.deb" >/dev/null || die "no .gl/*.deb here: run tools/gpu_bench.sh where there is network, and carry .gl/ and .whl/"

    local prefix="$HOME/.glintview-gl"
    rm -rf "$prefix" && mkdir -p "$prefix"
    for f in .gl/*.deb; do unpack_deb "$f" "$prefix"; done
    export LD_LIBRARY_PATH="$prefix/usr/lib/x86_64-linux-gnu${LD_LIBRARY_PATH:+:$LD_LIBRARY_PATH}"
    say "GL loaders unpacked into $prefix (on LD_LIBRARY_PATH)"

    # glvnd finds a vendor's EGL through its JSON file; without NVIDIA's, EGL would offer only
    # Mesa's software device (or none), so name it, and put the driver's folder on the path
    if [ -z "${__EGL_VENDOR_LIBRARY_FILENAMES:-}" ]; then
        for f in /usr/local/nvidia/share/glvnd/egl_vendor.d/10_nvidia.json /usr/share/glvnd/egl_vendor.d/10_nvidia.json \
                 /etc/glvnd/egl_vendor.d/10_nvidia.json; do
            if [ -f "$f" ]; then export __EGL_VENDOR_LIBRARY_FILENAMES="$f"; break; fi
        done
    fi
    say "EGL vendor file: ${__EGL_VENDOR_LIBRARY_FILENAMES:-none found (the bench will say which renderer it got)}"
    for d in /usr/local/nvidia/lib64 /usr/local/nvidia/lib; do
        [ -d "$d" ] && export LD_LIBRARY_PATH="$LD_LIBRARY_PATH:$d"
    done
    command -v nvidia-smi >/dev/null && nvidia-smi -L 2>&1 | tee -a "$log" >&2 || true

    local site="$HOME/.glintview-site"
    if "$PY" -c "import moderngl" 2>/dev/null; then
        say "moderngl is installed: the wheels are not needed"
    else
        compgen -G ".whl/*.whl" >/dev/null || die "no .whl/*.whl here and no moderngl: carry .whl/"
        "$PY" -m pip install -q --no-index --no-deps --target "$site" .whl/*.whl || die "cannot install the wheels of .whl/"
    fi
    export PYTHONPATH="$site:$ROOT${PYTHONPATH:+:$PYTHONPATH}"
    "$PY" -c "from glintview import egl; [print('EGL device', d.describe()) for d in (egl.devices() or [])]" 2>&1 \
        | tee -a "$log" >&2 || true

    local t0=$SECONDS
    "$PY" -m glintview bench --timer gpu "$@" --format json -o "$out/bench.json" 2>&1 | tee -a "$log" >&2 \
        || die "the bench failed (exit ${PIPESTATUS[0]}): see $log"
    "$PY" -c 'import sys; from glintview import bench; sys.stdout.write(bench.to_markdown(bench.from_json(open(sys.argv[1]).read())))' \
        "$out/bench.json" > "$out/bench.md"
    say "bench took $((SECONDS - t0)) s; wrote $out/bench.json, bench.md and bench.log"
    if "$PY" -c 'import json, sys; sys.exit(0 if json.load(open(sys.argv[1]))["meta"]["software_renderer"] else 1)' "$out/bench.json"; then
        [ "${GPU_BENCH_ALLOW_SOFTWARE:-0}" = 1 ] || die "the bench ran on a software rasterizer, not a GPU: see the warnings in $log"
        say "software rasterizer (GPU_BENCH_ALLOW_SOFTWARE=1): these figures test the path, they are no GPU table"
    fi
}

case "${1:-}" in
    "") fetch ;;
    --print) print_command ;;
    --run) shift; run_there "$@" ;;
    -h|--help) awk 'NR > 1 && /^#/ { sub(/^# ?/, ""); print; next } NR > 1 { exit }' "$0" ;;
    *) die "unknown argument $1 (expected nothing, --print, --run [BENCH ARGS] or --help)" ;;
esac
