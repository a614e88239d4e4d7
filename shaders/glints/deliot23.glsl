// @method Deliot & Belcour 2023: binomial counts on four skewed triangular grids, chosen by tetrahedral interpolation over rotation, anisotropy and level
// @param screen_space_scale float 1.5 range=0.25:8 scale=log "footprint scale before the grid level is chosen (paper: 1.5 recommended; 1 aliases)"
// @param fix_count bool false "count beyond the first hit at most n - 1 (the authors' code: _FixSampledMicrofacetCount; off as published)"
// @param round_count bool false "round each slope corner's count to an integer (the authors' code: _RoundSampledMicrofacetCount; off as published)"
// @texture noise generator=glintview.peers.noise:generate size=64 seed=2023 "slope-space uniforms and normals, four corners per texel (glintview/peers/noise.py)"
//
// Deliot & Belcour, "Real-Time Rendering of Glinty Appearances using
// Distributed Binomial Laws on Anisotropic Grids" (HPG 2023 / CGF), after the
// authors' HLSL as published in tomix1024/AreaLightGlintsUnityProject
// (Runtime/Material/Glints/Glints2023.hlsl); written anew.
//
//  1. Footprint ellipse (sec. 4.1): the eigen decomposition of J^T J, J the
//     rows duvdx, duvdy; minor and major are the square roots of its
//     eigenvalues, the major axis the eigenvector of the larger one, turned
//     into the half plane x <= 0 (the code's sign: the angle below is then in
//     [0, 180] degrees).
//  2. Level (sec. 4.2): lod = log2(minor * screen_space_scale); the grids of
//     floor(lod) and floor(lod) + 1 have cells 2^lod uv wide; t_lod = fract.
//  3. Anisotropy (sec. 4.2): ratio = major / minor, snapped down to a power
//     of two r0 and up to r1 = 2 r0, t_ratio = (ratio - r0) / (r1 - r0).
//  4. Rotation (sec. 4.2): the angle of the major axis from +v, in bins of
//     90 / max(r0, 2) degrees; within a bin the two bin edges and their
//     middle, t_theta across the half bin.
//  5. Tetrahedral interpolation (sec. 4.2, Fig. 6): the point (t_theta,
//     t_ratio, t_lod) in the prism of (rotation, ratio, level) corners is
//     located in one of its tetrahedra (r0 = 1, no anisotropy: a different
//     triangulation whose ratio-0 corners have no rotation); the tetrahedron's
//     four corners are four grids, weighted by the point's barycentric
//     coordinates.
//  6. Each grid (sec. 4.3): uv turned by its angle, divided by its cell size
//     (2^lod, and ratio x that along v), skewed into a triangular grid; the
//     triangle holding the pixel gives three vertices, interpolated
//     barycentrically. Each vertex draws its microfacet count
//     n = area exp(N(log density, sigma)) (area = ratio 4^lod uv^2, the log
//     density clamped to 0..50); with p = roughness D(h) / D(0) its count is
//     a first hit gated with probability 1 - (1 - p)^(w n) (w the grid's
//     weight; a smooth gate of width 0.1 near 0 and 1, and w n p below one
//     microfacet) plus a normal (w n - 1) p +- sqrt((w n - 1) p (1 - p))
//     clamped to 0..w n, from the noise texture at the vertex's random offset
//     in a slope grid of cells `roughness` wide in h.xy, bilinear across the
//     slope cell. The vertex's value is that count over n.
//  7. D = (sum over the four grids) D(0) / roughness, whose mean is D(h)
//     where counts are dense (the gate and the normal of step 6 have mean
//     w n p up to O(1) in the count).
//
// Mapping onto glintview's material: the paper's target NDF is the renderer's
// Beckmann D_g (alpha_g = material.roughness; the published code passes its
// GGX), D(0) its value at the normal, so the method converges to Beckmann.
// log density is ln(material.density) (microfacets per uv unit^2), sigma is
// material.density_randomization (a normal log density: its density factor
// has mean exp(sigma^2 / 2), not 1; the count is divided by the same n, so
// the mean of D is unchanged), and the microfacet roughness is
// material.micro_roughness (the geometric mean of its two axes: the code's is
// one number). material.max_anisotropy is not used (the method has none).
//
// Deviations from the published code:
//  - Grid coordinates are formed in double precision from the split texture
//    coordinate (shaders/README.md) and cell ids wrap modulo 2^32 as the
//    code's int + 2^31 does; the code's float uv loses the pixel far from the
//    origin (NaN at an offset of 1e5, docs/methods-background.md).
//  - The eigenvector takes the better conditioned of its two forms (the
//    code's own commented-out alternative): the code's (L - d, c) is (0, 0)
//    for an axis-aligned footprint longer in v, and normalize() gives NaN.
//  - Guards where the code relies on HLSL or gets NaN: the ratio is at most
//    1e4, p at most 1 (D(h) / D(0) exceeds 1 at grazing half vectors; the
//    code's pow of a negative base is NaN), the normal's variance at least 0
//    (HLSL's max() drops the NaN the code makes below one microfacet; GLSL's
//    need not), the uniform of the log density clamped to (0, 1), the grid
//    seed's float below 2^32. The final non-negative-finite sanitising is
//    the code's.
//  - Barycentric weights of the tetrahedron by a 3 x 3 inverse (the code
//    eliminates by hand: the same numbers).
//  - The noise texture is glintview's (glintview/peers/noise.py): the same
//    law, other numbers, 16-bit fixed point instead of half floats.
//  - The original HDRP code and its ports (doodlum/skyrim-community-shaders
//    Glints2023.hlsli) differ from the code followed here: they floor the
//    normal count, take the ellipse from the inverse Jacobian with lod =
//    log2(minor screen_space_scale / 2) truncated toward 0, and clamp the
//    result to 20 D(0); the code followed here has none of these.
#include "lib/glint_api.glsl"
#include "lib/biscale.glsl"
#include "lib/beckmann.glsl"
#include "lib/binomial.glsl"

uniform float p_screen_space_scale;
uniform bool p_fix_count;
uniform bool p_round_count;
uniform usampler2D t_noise;

// The code's pcg3d on three words, as uniforms in [0, 1).
vec3 dl_pcg3d(uvec3 v) {
    v = v * 1664525u + 1013904223u;
    v.x += v.y * v.z;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    v ^= v >> 16u;
    v.x += v.y * v.z;
    v.y += v.z * v.x;
    v.z += v.x * v.y;
    return vec3(v) * (1.0 / 4294967296.0);
}

// Dave Hoskins' "hash without sine" 3 -> 1, as the code seeds each grid.
float dl_hash13(vec3 p3) {
    p3 = fract(p3 * 0.1031);
    p3 += dot(p3, p3.yzx + 33.33);
    return fract((p3.x + p3.y) * p3.z);
}

struct DlGrids {
    vec4 weight;     // barycentric weight of each of the four grids
    vec3 corner[4];  // (rotation index 0..3, ratio index 0..1, level index 0..1) of each grid
    vec4 thetas;     // the rotation bins, degrees: bin0, middle, bin1, 0
    vec2 lods;       // floor(lod), floor(lod) + 1
    vec2 ratios;     // r0, r1
    float lod;
    float ratio;
};

// Steps 1-5: which four grids, and their weights.
DlGrids dl_grids(vec2 duvdx, vec2 duvdy, float screen_scale) {
    DlGrids G;
    float a = dot(vec2(duvdx.x, duvdy.x), vec2(duvdx.x, duvdy.x));
    float d = dot(vec2(duvdx.y, duvdy.y), vec2(duvdx.y, duvdy.y));
    float b = duvdx.x * duvdx.y + duvdy.x * duvdy.y;
    float T = a + d;
    float D = a * d - b * b;
    float root = sqrt(max(0.0, T * T / 4.0 - D));
    float L1 = T / 2.0 - root;
    float L2 = T / 2.0 + root;
    vec2 v0 = vec2(L2 - d, b);
    vec2 v1 = vec2(b, L2 - a);
    vec2 v = dot(v0, v0) >= dot(v1, v1) ? v0 : v1;
    vec2 major_axis = dot(v, v) > 0.0 ? -normalize(v) : vec2(-1.0, 0.0);
    if (major_axis.x > 0.0) major_axis = -major_axis;
    float major = sqrt(max(L2, 0.0));
    float minor = max(sqrt(max(L1, 0.0)), max(major * 1e-4, 1e-30));
    float ratio = max(major / minor, 1.0);
    G.ratio = ratio;

    float lod = log2(minor * screen_scale);
    float lod0 = floor(lod);
    float t_lod = lod - lod0;
    G.lod = lod;
    G.lods = vec2(lod0, lod0 + 1.0);

    float r0 = max(exp2(floor(log2(ratio))), 1.0);
    float t_ratio = clamp((ratio - r0) / r0, 0.0, 1.0);
    G.ratios = vec2(r0, 2.0 * r0);

    float theta = degrees(atan(-major_axis.x, major_axis.y));   // [0, 180]
    float grid = 90.0 / max(r0, 2.0);
    float bin = trunc(theta / grid) * grid + grid / 2.0;
    float bin0 = theta < bin ? bin - grid / 2.0 : bin;
    float binH = bin0 + grid / 4.0;
    float bin1 = bin0 + grid / 2.0;
    float t_theta = (theta - bin0) / (bin1 - bin0);
    bin0 = bin0 <= 0.0 ? 180.0 + bin0 : bin0;
    G.thetas = vec4(bin0, binH, bin1, 0.0);

    bool centre = r0 == 1.0;
    vec3 p0, p1, p2, p3;
    if (centre) {
        // no anisotropy: the ratio-0 corners are one grid without rotation
        vec3 A = vec3(0, 1, 0), B = vec3(0, 0, 0), C = vec3(1, 1, 0);
        vec3 Dd = vec3(0, 1, 1), E = vec3(0, 0, 1), F = vec3(1, 1, 1);
        if (t_lod > 1.0 - t_ratio) {
            if ((t_lod - (1.0 - t_ratio)) / t_ratio > t_theta) { p0 = A; p1 = E; p2 = Dd; p3 = F; }
            else { p0 = F; p1 = E; p2 = C; p3 = A; }
        } else { p0 = B; p1 = A; p2 = C; p3 = E; }
        t_theta *= t_ratio;
    } else {
        vec3 A = vec3(0, 1, 0), B = vec3(0, 0, 0), C = vec3(0.5, 1, 0), Dd = vec3(1, 0, 0), E = vec3(1, 1, 0);
        vec3 F = vec3(0, 1, 1), Gg = vec3(0, 0, 1), H = vec3(0.5, 1, 1), I = vec3(1, 0, 1), J = vec3(1, 1, 1);
        if (t_theta < 0.5 && t_theta * 2.0 < t_ratio) {            // prism A
            if (t_lod > 1.0 - t_ratio) {
                if ((t_lod - (1.0 - t_ratio)) / t_ratio > (t_theta * 2.0) / t_ratio) { p0 = A; p1 = F; p2 = H; p3 = Gg; }
                else { p0 = C; p1 = A; p2 = H; p3 = Gg; }
            } else { p0 = B; p1 = A; p2 = C; p3 = Gg; }
        } else if (1.0 - (t_theta - 0.5) * 2.0 > t_ratio) {        // prism B
            if (t_lod < 1.0 - t_ratio) {
                float lo = 0.5 - (1.0 - t_ratio) * 0.5;
                float hi = 0.5 + (1.0 - t_ratio) * 0.5;
                if (t_lod / (1.0 - t_ratio) > (t_theta - lo) / (hi - lo)) { p0 = B; p1 = Gg; p2 = I; p3 = C; }
                else { p0 = Dd; p1 = B; p2 = C; p3 = I; }
            } else { p0 = C; p1 = Gg; p2 = H; p3 = I; }
        } else {                                                    // prism C
            if (t_lod > 1.0 - t_ratio) {
                if ((t_lod - (1.0 - t_ratio)) / t_ratio > ((t_theta - 0.5) * 2.0 - (1.0 - t_ratio)) / t_ratio) {
                    p0 = C; p1 = J; p2 = H; p3 = I;
                } else { p0 = E; p1 = I; p2 = C; p3 = J; }
            } else { p0 = Dd; p1 = E; p2 = C; p3 = I; }
        }
    }
    vec3 q = vec3(t_theta, t_ratio, t_lod);
    mat3 M = mat3(p0 - p3, p1 - p3, p2 - p3);
    vec3 w = inverse(M) * (q - p3);
    G.weight = vec4(w, 1.0 - w.x - w.y - w.z);
    vec3 c[4] = vec3[4](p0, p1, p2, p3);
    for (int k = 0; k < 4; ++k) {
        c[k].x *= 2.0;
        if (centre && c[k].y == 0.0) c[k].x = 3.0;
        G.corner[k] = c[k];
    }
    return G;
}

// N_mu of the pixel being shaded (g.density: the material's, times its map), set by glint_ndf
float dl_density;

// Step 6 for one vertex's four slope corners: the count over n.
float dl_vertex(vec3 rnd, vec2 slope, float inv_rough, float area, float p, float weight) {
    ivec2 size = textureSize(t_noise, 0);
    vec2 s2 = abs(slope) * inv_rough + rnd.yz * vec2(size);
    vec2 lerp_ = fract(s2);
    ivec2 coord = ivec2(mod(floor(s2), vec2(size)));
    uvec4 cellbits = texelFetch(t_noise, coord, 0);
    vec4 randB = (vec4(cellbits >> 16u) + 0.5) / 65536.0;
    vec4 randG = (vec4(cellbits & 0xFFFFu) - 32768.0) / 4096.0;

    float logd = log(max(dl_density, 1e-30));
    float ld = clamp(logd + uDensityRandomization * normal_quantile(clamp(rnd.x, 1e-7, 1.0 - 1e-7)), 0.0, 50.0);
    float n = max(area * exp(ld), 1e-30);
    float nb = n * weight;
    float one = 1.0 - pow(1.0 - p, max(nb, 0.0));
    float mean = (nb - 1.0) * p;
    float sd = sqrt(max((nb - 1.0) * p * (1.0 - p), 0.0));
    float width = 0.1 * clamp(one * 10.0, 0.0, 1.0) * clamp((1.0 - one) * 10.0, 0.0, 1.0);
    one = nb < 1.0 ? p * nb : one;
    vec4 gate = width > 1e-7 ? clamp((one + width - randB) / (2.0 * width), 0.0, 1.0)
                             : vec4(lessThan(randB, vec4(one)));
    float cap = p_fix_count ? max(0.0, nb - 1.0) : nb;
    vec4 count = gate * (1.0 + clamp(randG * sd + mean, 0.0, cap));
    if (p_round_count) count = floor(count + 0.5);
    float lo = mix(count.x, count.z, lerp_.x);
    float hi = mix(count.y, count.w, lerp_.x);
    return mix(lo, hi, lerp_.y) / n;
}

// Step 6: one grid.
float dl_grid(dvec2 uv, float theta_deg, float lod, float ratio, vec2 slope, float inv_rough, float p, float weight) {
    float th = radians(theta_deg);
    double c = double(cos(th));
    double s = double(sin(th));
    dvec2 r = dvec2(c * uv.x + s * uv.y, c * uv.y - s * uv.x);
    r /= dvec2(exp2(lod), exp2(lod) * ratio);
    dvec2 sk = dvec2(r.x - 0.57735027 * r.y, 1.15470054 * r.y);
    dvec2 base = floor(sk);
    vec2 fr = vec2(sk - base);
    base -= 4294967296.0 * floor(base / 4294967296.0);   // int + 2^31 modulo 2^32, as the code's
    uvec2 id = uvec2(base) + 2147483648u;
    float zz = 1.0 - fr.x - fr.y;
    float sgn = zz <= 0.0 ? 1.0 : 0.0;
    float s2 = 2.0 * sgn - 1.0;
    uvec2 u1 = uvec2(uint(sgn));
    uvec2 g0 = id + u1;
    uvec2 g1 = id + uvec2(uint(sgn), uint(1.0 - sgn));
    uvec2 g2 = id + uvec2(uint(1.0 - sgn), uint(sgn));
    vec3 bary = vec3(-zz * s2, sgn - fr.y * s2, sgn - fr.x * s2);
    uint seed = uint(min(dl_hash13(vec3(lod, mod(theta_deg, 360.0), ratio)), 0.99999994) * 4294967296.0);
    float area = ratio * exp2(2.0 * lod);
    float v0 = dl_vertex(dl_pcg3d(uvec3(g0, seed)), slope, inv_rough, area, p, weight);
    float v1 = dl_vertex(dl_pcg3d(uvec3(g1, seed)), slope, inv_rough, area, p, weight);
    float v2 = dl_vertex(dl_pcg3d(uvec3(g2, seed)), slope, inv_rough, area, p, weight);
    return dot(vec3(v0, v1, v2), bary);
}

GlintResult glint_ndf(GlintInput g) {
    dl_density = g.density;
    vec2 alpha = g.alpha_g;
    float rough = sqrt(g.alpha_l.x * g.alpha_l.y);
    float d_max = beckmann_D(vec3(0.0, 0.0, 1.0), alpha);
    float target = beckmann_D(g.wm, alpha);
    float p = clamp(rough * target / d_max, 0.0, 1.0);
    DlGrids G = dl_grids(g.duvdx, g.duvdy, max(p_screen_space_scale, 1e-6));
    dvec2 uv = dvec2(g.uvTile) + dvec2(g.uv);
    vec2 slope = g.wm.xy;   // the code's "orthographic slope": h.xy
    float sum = 0.0;
    for (int k = 0; k < 4; ++k) {
        vec3 c = G.corner[k];
        sum += dl_grid(uv, G.thetas[int(c.x)], G.lods[int(c.z)], G.ratios[int(c.y)], slope, 1.0 / rough, p,
                       G.weight[k]);
    }
    float D = sum * d_max / rough;
    GlintResult r = glint_result(0.0);   // every field set, whatever debug values the struct gains
    r.D = (D >= 0.0 && D <= 3.0e38) ? D : 0.0;   // the code's SanitizePositiveFinite
    r.level = G.lod;
    r.cells = 12.0;   // three vertices on each of four grids, one noise fetch each
    r.expected = g.density * abs(g.duvdx.x * g.duvdy.y - g.duvdx.y * g.duvdy.x) * biscale(g).p;
    r.anisotropy = G.ratio;
    return r;
}
