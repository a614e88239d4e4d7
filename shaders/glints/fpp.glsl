// @method Fixed point process: every reflecting microdetail has a fixed place; a pixel counts those in its footprint
// @param floor_count float 4.0 range=0.5:64 scale=log "reflecting microdetails a cell of the finest grid holds at the normal half vector: sets the finest grid, fixed for the material"
// @param level_bias float 0.0 range=-4:4 "shift of the evaluation level above the finest grid: changes the cost, never the statistics"
// @param hv_scale float 1.0 range=0.125:8 scale=log "half-vector cell width in units of alpha_l"
// @param aniso_glints bool true "stretch the texture grid by the meso-roughness anisotropy (glints follow brushing)"
//
// The exact model of docs/accuracy.md as one fixed point process, evaluated
// cheaply. The microdetails of a texture cell sit at fixed places in it; the
// pixel counts the reflecting ones inside its footprint rectangle, so
// disjoint footprints count disjoint microdetails (no neighbour
// correlation), a moving footprint gains and loses them one by one (exact
// flicker), and the count of any region is Binomial(N_mu A, P_g).
//
//  1. biscale Beckmann, P_g = D_g / D_l(0) (talk eq. for the reflecting
//     probability; lib/biscale.glsl), the grid stretched by the meso
//     anisotropy as in zk16 (Heitz: anisotropic roughness is a stretched
//     isotropic surface).
//  2. A finest grid fixed for the material, not for the pixel: level C, cells
//     of side 2^C holding about floor_count reflecting microdetails at the
//     normal half vector. A footprint no wider than ~one such cell is
//     evaluated there alone: one fixed set of microdetails for every pixel
//     and every distance (sparse, magnified glints: the regime where a
//     sparkle is seen one by one).
//  3. Wider footprints are evaluated on the level of their short side (no
//     finer than C), L0 = floor(lod) and L0 + 1, which count disjoint shares
//     1 - t and t of the microdetails (t = fract(lod)): each microdetail of a
//     cell has a fixed rank, and a share s keeps the first
//     Binomial(K, s) of them (an inverse CDF at a fixed quantile: non-
//     decreasing in s, so a zoom fades microdetails in and out one at a time
//     and never redraws a cell). Counts of disjoint populations add, so the
//     total is Binomial(N, P_g) at every t: no contrast dip at transitions,
//     and moving the level (level_bias) changes the cost only.
//  4. Per (cell, half-vector cell): the cell's reflecting count
//     K = Binomial(n_cell, P_g) at a fixed quantile (lib/binomial.glsl;
//     non-decreasing in P_g, so a moving light adds and removes glints one
//     at a time), the half-vector grid jittered per cell (talk: paraboloid
//     grid, cells as wide as alpha_l; the jitter spreads the cell changes
//     over the light's path).
//  5. Cells inside the footprint add their count, with no placing; cells
//     outside are skipped; only cells the footprint's edge crosses place
//     their reflecting microdetails. They are a random subset of the cell's
//     n microdetails on a jittered g x g stratified layout (g^2 ~ n), chosen
//     by a random permutation of the slots: the count inside a part w of
//     the cell is then hypergeometric with mean K w and the exact model's
//     variance n w P (1 - P) even where P_g is large (independent uniform
//     places would give n w P (1 - w P): up to 2.3x the variance at P = 0.57).
//  6. Density randomisation: a log-normal factor (mean 1) per cell.
//
// Error admitted, measured in tests/test_fpp.py: a crossed cell with more
// than FPP_MAX_POINTS reflecting microdetails (only at large level biases or
// near-smooth footprints, N P_g in the hundreds per cell) is thinned by a
// binomial draw of its own instead of placed: its count keeps its law but is
// shared by the pixels that cross it (neighbour correlation there).
#include "lib/glint_api.glsl"
#include "lib/biscale.glsl"
#include "lib/hash.glsl"
#include "lib/binomial.glsl"
#include "lib/footprint.glsl"

uniform float p_floor_count;
uniform float p_level_bias;
uniform float p_hv_scale;
uniform bool p_aniso_glints;

// Branches below are written as loops of at most one iteration where the
// body is costly and rarely taken: a software rasterizer (llvmpipe) runs an
// if's body under a lane mask even when no pixel takes it, but skips a loop
// that no pixel enters (measured: the untaken stratified branch alone doubled
// the shading time on llvmpipe).
#define FPP_MAX_CELLS_PER_LEVEL 160
#define FPP_MAX_POINTS 48
const uint FPP_SEED = 0x0F99u;

// A bijection of [0, 2^bits) (bits in 0..30): odd multiplies and xorshifts,
// each invertible modulo 2^bits. It ranks a cell's microdetail slots.
uint fpp_permute(uint x, uint bits, uint key) {
    uint mask = (1u << bits) - 1u;
    uint s = (bits + 1u) >> 1u;
    x = ((x ^ key) * 0x9E3779B1u) & mask;
    x ^= x >> s;
    x = (x * 0x85EBCA77u + (key >> 8u)) & mask;
    x ^= x >> s;
    x = (x * 0xC2B2AE3Du) & mask;
    x ^= x >> s;
    // a fourth and fifth round: with three, consecutive ranks still fell on
    // a lattice-like pattern (the count in a quarter of a 16 x 16 layout had
    // 0.82 of the hypergeometric variance; with five, 0.98 to 1.05)
    x = (x * 0x2C1B3C6Du + (key >> 3u)) & mask;
    x ^= x >> s;
    x = (x * 0x297A2D39u) & mask;
    x ^= x >> s;
    return x;
}

// The place of the microdetail of rank x in its cell (unit square): the
// rank's base-2 radical inverse, Owen-scrambled per cell (Laine & Karras'
// nested permutation, as in Burley's "Practical Hash-based Owen Scrambling",
// JCGT 2020), its bits dealt alternately to u and v. The first 4^k ranks
// fall one in each square of a 2^k x 2^k partition of the cell, each at a
// uniform place in it: any prefix of the order is a stratified layout, so a
// part w of the cell holds w n' of the first n' ranks, give or take the
// squares its edge crosses (the exact model's fixed N per region).
vec2 fpp_place(uint x, uint seed) {
    x += seed;
    x ^= x * 0x6c50b47cu;
    x ^= x * 0xb82f1e52u;
    x ^= x * 0xc7afe638u;
    x ^= x * 0x8d22f6e6u;
    uint v = bitfieldReverse(x);
    uvec2 c = uvec2(v >> 1u, v) & 0x55555555u;   // odd bits to u, even bits to v
    c = (c | (c >> 1u)) & 0x33333333u;
    c = (c | (c >> 2u)) & 0x0F0F0F0Fu;
    c = (c | (c >> 4u)) & 0x00FF00FFu;
    c = (c | (c >> 8u)) & 0x0000FFFFu;
    return (vec2(c) + 0.5) * (1.0 / 65536.0);
}

struct FppSum {
    float k;      // reflecting microdetails counted in the footprint
    float cells;  // cells visited with some overlap
};

// One level: cells of side 2^L grid units; this level counts the share
// `share` of every cell's microdetails.
FppSum fpp_level(Footprint f, int L, float lambda, Biscale b, vec2 q, vec2 hv_cell, float share) {
    FppSum s = FppSum(0.0, 0.0);
    float cs = exp2(float(L));
    uvec2 origin;
    vec2 c;
    cell_of_centre(f, L, origin, c);
    float a = 0.5 * f.major / cs;   // half sides of the footprint rectangle, in cells
    float h = 0.5 * f.minor / cs;
    // the thick-line raster of zk16: columns along the dominant axis of the
    // long side, in each only the rows the rectangle's strip crosses
    bool swap = abs(f.dir.y) > abs(f.dir.x);
    vec2 e1 = swap ? f.dir.yx : f.dir;
    vec2 e2 = vec2(-e1.y, e1.x);
    vec2 cc = swap ? c.yx : c;
    float hx = a * abs(e1.x) + h * abs(e1.y);
    float hy = a * abs(e1.y) + h * abs(e1.x);
    float slope = e1.y / e1.x;
    float thick = h / abs(e1.x);
    // a unit cell's half extent along e1 and along e2 (the same for both)
    float r = 0.5 * (abs(e1.x) + abs(e1.y));
    float n_cell = exp2(2.0 * (float(L) + lambda));   // microdetails of one cell (see glint_ndf)
    int x0 = int(floor(cc.x - hx));
    int x1 = int(floor(cc.x + hx));
    int visited = 0;
    for (int ix = x0; ix <= x1 && visited < FPP_MAX_CELLS_PER_LEVEL; ++ix) {
        float xa = max(float(ix), cc.x - hx);
        float xb = min(float(ix + 1), cc.x + hx);
        float ya = cc.y + (xa - cc.x) * slope;
        float yb = cc.y + (xb - cc.x) * slope;
        int y0 = int(floor(max(min(ya, yb) - thick, cc.y - hy)));
        int y1 = int(floor(min(max(ya, yb) + thick, cc.y + hy)));
        for (int iy = y0; iy <= y1; ++iy) {
            vec2 d = vec2(float(ix), float(iy)) + 0.5 - cc;
            float da = abs(dot(d, e1));
            float db = abs(dot(d, e2));
            if (da >= a + r || db >= h + r) continue;   // separated along a rectangle axis
            if (visited >= FPP_MAX_CELLS_PER_LEVEL) break;
            ++visited;
            s.cells += 1.0;
            ivec2 off = swap ? ivec2(iy, ix) : ivec2(ix, iy);
            uvec2 cell = origin + uvec2(off);
            uvec4 rnd = pcg4d(uvec4(cell, uint(L + 1024), FPP_SEED));
            float n = n_cell;
            for (int o = uDensityRandomization > 0.0 ? 0 : 1; o < 1; ++o) {
                // talk: "randomize the microdetail density per texture grid
                // cell"; log-normal with mean 1 so E[N] is unchanged
                float sg = uDensityRandomization;
                n *= exp(sg * normal_quantile(u01(rnd.x)) - 0.5 * sg * sg);
            }
            ivec2 hc = ivec2(floor(q / hv_cell + vec2(u01(rnd.z), u01(rnd.w))));
            uvec4 hr = pcg4d(uvec4(rnd.x, rnd.y, uint(hc.x), uint(hc.y)));
            // this level's share of the cell's n microdetails, and the
            // reflecting ones among them: Binomial(share n, P_g) at the
            // cell's fixed quantile, so the count never decreases as the
            // share or P_g grows; they are the cell's first m in rank order
            float np = floor(n * share + u01(rnd.y));   // the share's microdetails: E[n'] = share n
            float m = binomial_draw(np, b.p, u01(hr.x), 0.0);
            if (m < 0.5) continue;
            if (da + r <= a && db + r <= h) {   // the whole cell is inside
                s.k += m;
                continue;
            }
            bool many = m > float(FPP_MAX_POINTS);
            for (int o = many ? 0 : 1; o < 1; ++o) {
                // many: the covered part w of the cell (the square-in-
                // rectangle overlap, exact for axis-aligned footprints) holds
                // a hypergeometric share of them: mean m w, variance
                // m w (1 - w) (n' - m) / (n' - 1) of the share's n' = share n
                // microdetails, drawn as a rounded normal deviate of the
                // cell's own (the admitted error of the header)
                float w = clamp(max(0.0, min(da + r, a) - max(da - r, -a)) * max(0.0, min(db + r, h) - max(db - r, -h))
                                / (4.0 * r * r), 0.0, 1.0);
                float v = m * w * (1.0 - w) * max(np - m, 0.0) / max(np - 1.0, 1.0);
                s.k += clamp(floor(m * w + sqrt(v) * normal_quantile(u01(hr.w)) + 0.5), 0.0, m);
            }
            if (many) continue;
            // place the share's m reflecting microdetails: a random m-subset
            // (the first m accepted by a permutation of [0, 2^bits), skipping
            // ranks past the share) of the share's microdetails, the first
            // n' ranks of the cell's stratified order
            vec2 corner = vec2(float(ix), float(iy)) - cc;   // the cell's lower corner, swapped axes
            uint bits = uint(clamp(ceil(log2(max(np, 1.0))), 0.0, 30.0));
            float k = 0.0;
            for (int i = 0; i < 2 * FPP_MAX_POINTS; ++i) {
                if (k >= m) break;
                uint x = fpp_permute(uint(i), bits, hr.z);
                if (float(x) >= np) continue;   // ranks of the other level's share
                k += 1.0;
                vec2 at = fpp_place(x, hr.w);   // cell-local, unswapped axes
                vec2 dp = corner + (swap ? at.yx : at);
                s.k += (abs(dot(dp, e1)) <= a && abs(dot(dp, e2)) <= h) ? 1.0 : 0.0;
            }
        }
    }
    return s;
}

GlintResult glint_ndf(GlintInput g) {
    Biscale b = biscale(g.wm);
    // Grid space: texture space stretched by the meso anisotropy (area-
    // preserving) and scaled by sigma in [1, 2), so that a cell of level L
    // (side 2^L grid units) holds exactly 4^(L + Lambda) microdetails, with
    // Lambda = ceil(log4 N_mu): nested cells hold a quarter each, and a cell's
    // microdetails fill a 2^(L + Lambda) square layout slot for slot.
    float lambda = ceil(0.5 * log2(max(uDensity, 1e-30)));
    float sigma = exp2(lambda - 0.5 * log2(max(uDensity, 1e-30)));
    vec2 stretch = p_aniso_glints ? b.alpha_mu / sqrt(b.alpha_mu.x * b.alpha_mu.y) : vec2(1.0);
    Footprint f = footprint(g.uv, g.uvTile, g.duvdx, g.duvdy, stretch * sigma, uMaxAnisotropy);
    // the finest grid, from the material alone: its cells hold about
    // floor_count reflecting microdetails where P_g peaks (the normal)
    float p_peak = (b.alpha_l.x * b.alpha_l.y) / (b.alpha_g.x * b.alpha_g.y);
    float C = floor(0.5 * log2(p_floor_count / p_peak) + 0.5) - lambda;
    C = clamp(C, -30.0, 28.0);
    float lod = clamp(max(f.lod + p_level_bias, C), -30.0, 28.0);
    // the cells a level spans: beyond the cap move up by whole levels,
    // keeping the share t, rather than let the cap cut the footprint short
    for (int i = 0; i < 8; ++i) {
        float cs0 = exp2(floor(lod));
        if ((f.major / cs0 + 2.0) * (f.minor / cs0 + 2.0) <= float(FPP_MAX_CELLS_PER_LEVEL) || lod >= 28.0) break;
        lod += 1.0;
    }
    float L0 = floor(lod);
    float t = lod - L0;
    // paraboloid map of the half vector; near the normal a slope s is 2 q,
    // so cells of width alpha_l / 2 in q are one microdetail lobe wide
    vec2 q = g.wm.xy / (1.0 + g.wm.z);
    vec2 hv_cell = 0.5 * b.alpha_l * p_hv_scale;
    FppSum s0 = FppSum(0.0, 0.0);
    FppSum s1 = FppSum(0.0, 0.0);
    if (t < 0.9999) s0 = fpp_level(f, int(L0), lambda, b, q, hv_cell, t > 0.0001 ? 1.0 - t : 1.0);
    if (t > 0.0001) s1 = fpp_level(f, int(L0) + 1, lambda, b, q, hv_cell, t < 0.9999 ? t : 1.0);
    // the population counted is the footprint's, N = N_mu A (A in uv units:
    // the grid area times sigma^2); the shares add to 1
    float n = exp2(2.0 * lambda) * f.area;
    GlintResult r;
    r.D = n > 0.0 ? (s0.k + s1.k) / n * b.peak : b.p * b.peak;   // (K / N) D_l(0)
    r.level = lod;
    r.cells = s0.cells + s1.cells;
    r.expected = n * b.p;
    r.anisotropy = f.major / f.minor;
    return r;
}
