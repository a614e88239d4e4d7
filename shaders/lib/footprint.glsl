// The pixel footprint in texture space, and exact cell indices far from the origin.
//
// Talk: "a stable nested texture-space power-of-2 grid ... which also enables
// us to leverage proven methods of anisotropic texture filtering". The
// footprint is the pixel's parallelogram (dFdx, dFdy of uv), replaced by the
// rectangle of the same area along its longer side; the short side is held
// to at least 1/max_aniso of the long one (the talk limits anisotropy to 16).
//
// Precision: the position is split into an integer cell of the level-0 grid
// (base) and a fraction; the split is done once per pixel in double precision
// from the integer tile of the offset, so cell indices stay exact wherever
// |index| < 2^31 at level 0 and the pixel is resolved by the float fraction
// (see shaders/README.md). Finer levels shift the integer base left (wrapping
// modulo 2^32, which the hash does not mind); coarser ones shift it right.

struct Footprint {
    ivec2 base;   // integer part of the grid-space pixel centre
    vec2 frac;    // fractional part, in [0, 1)
    vec2 dir;     // unit direction of the long side, grid space
    float major;  // long side, grid units
    float minor;  // short side after the anisotropy clamp
    float area;   // major * minor (the pixel's area unless clamped)
    float lod;    // log2(minor): the level whose cells the short side spans
};

// stretch scales texture space into grid space (anisotropic glints); it must
// preserve area (stretch.x * stretch.y == 1) so that densities stay per uv area.
Footprint footprint(vec2 uv, ivec2 tile, vec2 duvdx, vec2 duvdy, vec2 stretch, float max_aniso) {
    Footprint f;
    dvec2 p = (dvec2(tile) + dvec2(uv)) / dvec2(stretch);
    dvec2 fl = floor(p);
    f.base = ivec2(fl);
    f.frac = clamp(vec2(p - fl), vec2(0.0), vec2(0.99999994));
    vec2 dx = duvdx / stretch;
    vec2 dy = duvdy / stretch;
    // principal axes of the parallelogram (dx, dy): the eigenvectors of
    // dx dx^T + dy dy^T. For a rectangle (dx orthogonal to dy) this is the
    // longer side; for a sheared footprint (perspective, off-centre pixels)
    // it is its true long direction, which the longer side is not.
    float a = dot(vec2(dx.x, dy.x), vec2(dx.x, dy.x));
    float c = dot(vec2(dx.y, dy.y), vec2(dx.y, dy.y));
    float b = dx.x * dx.y + dy.x * dy.y;
    float hd = 0.5 * (a - c);
    float root = sqrt(hd * hd + b * b);
    float l1 = 0.5 * (a + c) + root;
    float major = sqrt(max(l1, 0.0));
    vec2 v = abs(b) > 1e-30 * l1 ? vec2(b, l1 - a) : (a >= c ? vec2(1.0, 0.0) : vec2(0.0, 1.0));
    f.dir = major > 0.0 ? normalize(v) : vec2(1.0, 0.0);
    float minor = major > 0.0 ? abs(dx.x * dy.y - dx.y * dy.x) / major : 0.0;
    minor = max(max(minor, major / max(max_aniso, 1.0)), 1e-30);
    f.major = max(major, minor);
    f.minor = minor;
    f.area = f.major * f.minor;
    f.lod = log2(minor);
    return f;
}

// Integer index of the level-L cell (cell size 2^L grid units) that holds
// the pixel centre, and the centre's position inside it in cell units.
void cell_of_centre(Footprint f, int L, out uvec2 cell, out vec2 inside) {
    if (L <= 0) {
        float s = exp2(float(-L));      // exact: a power of two
        vec2 fs = f.frac * s;
        vec2 fl = floor(fs);
        cell = (uvec2(f.base) << uint(-L)) + uvec2(ivec2(fl));
        inside = fs - fl;
    } else {
        ivec2 o = f.base >> L;          // arithmetic shift: floor division
        cell = uvec2(o);
        inside = (vec2(f.base - (o << L)) + f.frac) * exp2(float(-L));
    }
}

// The cells of level L (side 2^L grid units) that a footprint rectangle may
// touch, as a thick-line raster: the columns of the dominant axis of its long
// side, and in each column only the rows the rectangle's strip crosses, so a
// 16:1 footprint at any angle visits about area + perimeter cells. The walk
// works in swapped axes (the dominant one first); cell_walk_cell maps back.
struct CellWalk {
    uvec2 origin;  // the level-L cell holding the footprint's centre
    vec2 cc;       // the centre, in cells from origin's corner (swapped axes)
    vec2 e1, e2;   // the rectangle's long and short axis (swapped axes)
    float a, h;    // its half sides, in cells
    float r;       // a unit cell's half extent along e1 and along e2 (the same)
    bool swap;
    float hx, hy, slope, thick;
    int x0, x1;    // the columns
};

CellWalk cell_walk(Footprint f, int L) {
    CellWalk w;
    vec2 c;
    cell_of_centre(f, L, w.origin, c);
    float cs = exp2(float(L));
    w.a = 0.5 * f.major / cs;
    w.h = 0.5 * f.minor / cs;
    w.swap = abs(f.dir.y) > abs(f.dir.x);
    w.e1 = w.swap ? f.dir.yx : f.dir;
    w.e2 = vec2(-w.e1.y, w.e1.x);
    w.cc = w.swap ? c.yx : c;
    w.hx = w.a * abs(w.e1.x) + w.h * abs(w.e1.y);
    w.hy = w.a * abs(w.e1.y) + w.h * abs(w.e1.x);
    w.slope = w.e1.y / w.e1.x;
    w.thick = w.h / abs(w.e1.x);
    w.r = 0.5 * (abs(w.e1.x) + abs(w.e1.y));
    w.x0 = int(floor(w.cc.x - w.hx));
    w.x1 = int(floor(w.cc.x + w.hx));
    return w;
}

// The rows y0..y1 of column ix that the rectangle's strip crosses.
void cell_walk_rows(CellWalk w, int ix, out int y0, out int y1) {
    float xa = max(float(ix), w.cc.x - w.hx);
    float xb = min(float(ix + 1), w.cc.x + w.hx);
    float ya = w.cc.y + (xa - w.cc.x) * w.slope;
    float yb = w.cc.y + (xb - w.cc.x) * w.slope;
    y0 = int(floor(max(min(ya, yb) - w.thick, w.cc.y - w.hy)));
    y1 = int(floor(min(max(ya, yb) + w.thick, w.cc.y + w.hy)));
}

// The index of the walk's cell (ix, iy), in the grid's own axes.
uvec2 cell_walk_cell(CellWalk w, int ix, int iy) {
    return w.origin + uvec2(w.swap ? ivec2(iy, ix) : ivec2(ix, iy));
}

// lod raised by whole levels (its fraction kept) until the footprint spans at
// most `most` cells of level floor(lod), or lod reaches `top`: a cap on the
// cells a walk visits must never cut a footprint short.
float lod_within_cells(Footprint f, float lod, float most, float top) {
    for (int i = 0; i < 8; ++i) {
        float cs0 = exp2(floor(lod));
        if ((f.major / cs0 + 2.0) * (f.minor / cs0 + 2.0) <= most || lod >= top) break;
        lod += 1.0;
    }
    return lod;
}
