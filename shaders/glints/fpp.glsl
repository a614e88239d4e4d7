// @method Fixed point process: every microdetail has a fixed place and rank; a pixel counts the reflecting ones in its footprint
// @param cell_count float 64.0 range=1:256 scale=log "reflecting microdetails a cell of the material's grid holds at the normal half vector: sets the one grid every pixel counts on"
// @param level_bias float 0.0 range=-4:4 "shift of the material's grid by levels (between two: both, with shares): changes the cost, never the statistics"
// @param hv_scale float 1.0 range=0.125:8 scale=log "half-vector cell width in units of alpha_l"
// @param aniso_glints bool true "stretch the texture grid by the meso-roughness anisotropy (glints follow brushing)"
// @param density_field choice auto choices=auto|bilinear|none define "the density randomisation's field: bilinear between log-normal factors at the grid's corners, or none (no randomisation, its code left out); auto: none where material.density_randomization is 0"
// @param layout choice auto choices=auto|stratified|uniform define "places of a crossed cell's reflecting microdetails: stratified (exact for any P_g), uniform (cheaper; a crossed cell's variance too high by up to 1 / (1 - P_g)), auto: stratified where alpha_l / alpha_g > 1/4"
//
// The exact model of docs/accuracy.md as one fixed point process, evaluated
// cheaply. The microdetails of a texture cell sit at fixed places in it; a
// pixel counts the reflecting ones inside its footprint rectangle, so
// disjoint footprints count disjoint microdetails (no neighbour
// correlation), a moving footprint gains and loses them one at a time (the
// exact flicker), and the count of a region is Binomial(N_mu A, P_g).
//
//  1. Biscale Beckmann, P_g = D_g / D_l(0) (lib/biscale.glsl); the grid is
//     stretched by the meso anisotropy as in zk16 (Heitz: anisotropic
//     roughness is a stretched isotropic surface) and scaled by
//     sigma in [1, 2) so that a cell of level L holds exactly
//     n_L = 4^(L + Lambda) microdetails (glint_ndf).
//  2. One grid, level C, fixed by the material alone: its cells hold about
//     cell_count reflecting microdetails at the normal half vector. Every
//     pixel counts on it whatever its footprint, so every pixel at every
//     distance sees the same microdetails: the camera moves over one set.
//  3. Between two levels (a non-integer level_bias, or a far footprint,
//     one wider than FPP_FAR_CELLS cells, whose level rises with its area to
//     bound its work), L0 = floor(lod) and L0 + 1 count disjoint shares 1 - t
//     and t of the microdetails (t = fract(lod)). A cell's share population is the
//     first n' = floor(share n_L + r) of its microdetails in rank order, its
//     reflecting count m = Binomial(n', P_g) at the cell's fixed quantile:
//     non-decreasing in the share and in P_g, so a zoom fades microdetails in
//     and out one at a time and never redraws a cell, and a moving light
//     adds and removes glints one at a time. Counts of disjoint populations
//     add: Binomial(N, P_g) at every t, so no contrast dip at level
//     transitions, and level_bias moves the cost, not the statistics.
//  4. The half-vector grid (talk: paraboloid map, cells as wide as alpha_l)
//     is jittered per cell, so cells change at different light positions.
//  5. A cell inside the footprint adds m with no placing; a cell outside is
//     skipped; a cell the footprint's edge crosses places its m reflecting
//     microdetails, a random m-subset of its share population
//     (fpp_permute), each at its rank's place in the cell's stratified
//     layout (fpp_place), and counts those inside. Stratified places make a
//     part w of the cell hold w n' of the population (as the exact model's
//     fixed N per region does), so the count in it is hypergeometric with the
//     exact variance w n' P (1 - P); independent uniform places (layout =
//     uniform) give w n' P (1 - w P), too high by up to 1 / (1 - P): 2.3x at
//     P = 0.57, 1.03x at the probe's default 0.02.
//  6. Density randomisation: log-normal factors (mean 1) at the grid's
//     corners, the density bilinear between them, so the density field is
//     continuous (a factor per cell showed the cells as squares).
//
// Error admitted: in a far footprint (step 3), a crossed cell with more than
// FPP_FAR_POINTS reflecting microdetails places a random FPP_FAR_POINTS of
// them and scales the count inside by m / FPP_FAR_POINTS (unbiased; the
// pixels sharing the cell count disjoint parts of the same placed ones, so
// their counts are anticorrelated), which raises that cell's variance by
// about m / FPP_FAR_POINTS. With 128 cells a far footprint's cells hold
// N P_g / 128 each: measured on the probe at N P_g = 1e4, contrast 0.985 and
// neighbour correlation within 0.014 (with 32 cells: 2.3 and -0.2); at 1e5
// (cells of ~800), contrast 2.4 on a relative noise of 0.3%, which
// tests/test_fpp.py bounds. Elsewhere a crossed cell places up to
// FPP_MAX_POINTS, more than any cell holds short of a level bias of +2 with
// density randomisation.
// Cell counts switch from the exact walk to the skew-corrected normal of
// lib/binomial.glsl (exact mean and variance) at a variance of 8, not 24:
// walks of at most ~20 steps (the draws are a fifth to a third of the
// frame: glintview profile); the sweep's bias and zero fraction did not move
// beyond their standard errors (glintview stats).
#define BINOMIAL_NORMAL_VARIANCE 8.0
#include "lib/glint_api.glsl"
#include "lib/biscale.glsl"
#include "lib/hash.glsl"
#include "lib/binomial.glsl"
#include "lib/footprint.glsl"

uniform float p_cell_count;
uniform float p_level_bias;
uniform float p_hv_scale;
uniform bool p_aniso_glints;
// P_LAYOUT (a define: each layout's code costs on a software rasterizer even
// where it is not taken): 0 auto (resolved by the host), 1 stratified, 2 uniform
#ifndef P_LAYOUT
#define P_LAYOUT 1
#endif
// P_DENSITY_FIELD (a define, like the layout): 0 auto (resolved by the host), 1 bilinear, 2 none
#ifndef P_DENSITY_FIELD
#define P_DENSITY_FIELD 1
#endif

// Cost on a software rasterizer (llvmpipe): every branch's code runs under a
// lane mask whether or not a pixel takes it, so the shader keeps one copy of
// each costly part (one level loop, one binomial draw per cell).
#define FPP_MAX_CELLS_PER_LEVEL 160
#define FPP_MAX_POINTS 2048  // places a crossed cell may place: the grid's cells hold ~cell_count (up to 1.4x), a level bias of +2 16x that
#define FPP_FAR_CELLS 128.0  // a footprint wider than this many cells of the grid is far (glint_ndf) ...
#define FPP_FAR_POINTS 64    // ... and its crossed cells place at most this many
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

// A log-normal density factor of mean 1 at a grid corner: exp(sigma z) over
// its mean, z the standardised sum of four uniforms (variance 1, within
// +-3.5), which needs no erfinv and whose mean is known exactly.
float fpp_density(uvec3 corner) {
    uint hsh = pcg4d(uvec4(corner, 0xD3u)).x;
    vec4 u = (vec4(uvec4(hsh, hsh >> 8u, hsh >> 16u, hsh >> 24u) & 0xFFu) + 0.5) * (1.0 / 256.0);
    float sg = uDensityRandomization;
    // z = sqrt(3) (sum(u) - 2): each term sqrt(3) (u - 1/2), whose exp(sigma .)
    // has mean sinh(c) / c with c = sigma sqrt(3) / 2 (u continuous; the 8-bit
    // steps change it by under 1e-5 at sigma 3)
    float c = sg * 0.8660254;
    float mean1 = c > 1e-4 ? (exp(c) - exp(-c)) / (2.0 * c) : 1.0;
    float z = 1.7320508 * (u.x + u.y + u.z + u.w - 2.0);
    float m2 = mean1 * mean1;
    return exp(sg * z) / (m2 * m2);
}

// Places in the unit cell warped to the bilinear density of the corner
// factors f (x then y by their inverse CDFs, each the root of a quadratic):
// a monotone map, so a stratified layout stays stratified.
float fpp_linear_icdf(float u, float a, float b) {
    // the x in [0, 1] with integral_0^x ((1 - t) a + t b) dt = u (a + b) / 2
    return u * (a + b) / (a + sqrt(max(a * a + (b * b - a * a) * u, 0.0)));
}

vec2 fpp_warp(vec2 p, vec4 f) {
#if P_DENSITY_FIELD == 2
    return p;   // no density field: the places stay uniform
#endif
    float x = fpp_linear_icdf(p.x, f.x + f.z, f.y + f.w);
    float y = fpp_linear_icdf(p.y, mix(f.x, f.y, x), mix(f.z, f.w, x));
    return vec2(x, y);
}

struct FppSum {
    float k;      // reflecting microdetails counted in the footprint
    float cells;  // cells visited with some overlap
    float points; // microdetails placed and tested
};

// One level: cells of side 2^L grid units; this level counts the share
// `share` of every cell's microdetails.
FppSum fpp_level(Footprint f, int L, float lambda, float rho, Biscale b, vec2 q, vec2 hv_cell, float share, float most) {
    FppSum s = FppSum(0.0, 0.0, 0.0);
    CellWalk walk = cell_walk(f, L);   // lib/footprint.glsl, the raster zk16 walks too
    float a = walk.a, h = walk.h, r = walk.r;
    vec2 e1 = walk.e1, e2 = walk.e2, cc = walk.cc;
    bool swap = walk.swap;
    float n_cell = exp2(2.0 * (float(L) + lambda)) * rho;   // microdetails of one cell (see glint_ndf)
    int visited = 0;
    for (int ix = walk.x0; ix <= walk.x1 && visited < FPP_MAX_CELLS_PER_LEVEL; ++ix) {
        int y0, y1;
        cell_walk_rows(walk, ix, y0, y1);
        for (int iy = y0; iy <= y1; ++iy) {
            vec2 d = vec2(float(ix), float(iy)) + 0.5 - cc;
            float da = abs(dot(d, e1));
            float db = abs(dot(d, e2));
            if (da >= a + r || db >= h + r) continue;   // separated along a rectangle axis
            if (visited >= FPP_MAX_CELLS_PER_LEVEL) break;
            ++visited;
            s.cells += 1.0;
            uvec2 cell = cell_walk_cell(walk, ix, iy);
            uvec4 rnd = pcg4d(uvec4(cell, uint(L + 1024), FPP_SEED));
            float n = n_cell;
            // talk: "randomize the microdetail density per texture grid
            // cell". A factor per cell would show the grid's cells (fixed in
            // texture space, tens of pixels wide up close) as squares; the
            // factors sit at the cells' corners instead, shared with the
            // neighbours, and the density is bilinear between them: the cell
            // holds n times their mean, placed by the bilinear density
            // (fpp_warp). Each factor has mean 1 (fpp_density), so E[N] holds.
            vec4 fc = vec4(1.0);   // corner factors (0,0), (1,0), (0,1), (1,1)
#if P_DENSITY_FIELD != 2
            if (uDensityRandomization > 0.0) {
                uvec2 c0 = cell;
                uvec2 c1 = c0 + uvec2(1u);
                fc = vec4(fpp_density(uvec3(c0.x, c0.y, uint(L))), fpp_density(uvec3(c1.x, c0.y, uint(L))),
                          fpp_density(uvec3(c0.x, c1.y, uint(L))), fpp_density(uvec3(c1.x, c1.y, uint(L))));
                n *= 0.25 * (fc.x + fc.y + fc.z + fc.w);
            }
#endif
            ivec2 hc = ivec2(floor(q / hv_cell + vec2(u01(rnd.z), u01(rnd.w))));
            // the (cell, half-vector cell) words: one PCG hash of the cell's
            // word and the half-vector cell, then multiply-xorshift steps for
            // the others (a second pcg4d here cost ~8% of the frame)
            uvec4 hr;
            hr.x = (rnd.x ^ (uint(hc.x) * 0x27d4eb2du) ^ (uint(hc.y) * 0x165667b1u)) * 747796405u + 2891336453u;
            hr.x = ((hr.x >> ((hr.x >> 28u) + 4u)) ^ hr.x) * 277803737u;
            hr.x ^= hr.x >> 22u;
            hr.y = hr.x * 0x9E3779B1u + rnd.y;
            hr.z = (hr.y ^ (hr.y >> 15u)) * 0x85EBCA77u;
            hr.w = (hr.z ^ (hr.z >> 13u)) * 0xC2B2AE3Du;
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
            // place the share's m reflecting microdetails (at most
            // FPP_MAX_POINTS: the header's admitted error) and count those inside
            vec2 corner = vec2(float(ix), float(iy)) - cc;   // the cell's lower corner, swapped axes
            float placed = min(m, most);
            float inside = 0.0;
#if P_LAYOUT == 2
            // uniform: independent places, a hash stream in rank order
            for (int i = 0; i < FPP_MAX_POINTS; ++i) {
                if (float(i) >= placed) break;
                uint x = (uint(i) ^ hr.z) * 747796405u + 2891336453u;
                x = ((x >> ((x >> 28u) + 4u)) ^ x) * 277803737u;
                x ^= x >> 22u;
                vec2 at = fpp_warp((vec2(float(x & 0xFFFFu), float(x >> 16u)) + 0.5) * (1.0 / 65536.0), fc);
                vec2 dp = corner + (swap ? at.yx : at);   // at: cell-local, unswapped axes
                inside += (abs(dot(dp, e1)) <= a && abs(dot(dp, e2)) <= h) ? 1.0 : 0.0;
            }
#else
            // stratified: a random m-subset of the share's n' ranks (the
            // first accepted by a permutation of [0, 2^bits), skipping ranks
            // past the share: under 2 tries per rank), at their ranks' places
            uint bits = uint(clamp(ceil(log2(max(np, 1.0))), 0.0, 30.0));
            float k = 0.0;
            for (int i = 0; i < 4 * FPP_MAX_POINTS; ++i) {
                if (k >= placed) break;
                uint x = fpp_permute(uint(i), bits, hr.z);
                if (float(x) >= np) continue;   // a rank of the other level's share
                k += 1.0;
                vec2 at = fpp_warp(fpp_place(x, hr.w), fc);
                vec2 dp = corner + (swap ? at.yx : at);
                inside += (abs(dot(dp, e1)) <= a && abs(dot(dp, e2)) <= h) ? 1.0 : 0.0;
            }
#endif
            s.k += inside * (m / placed);
            s.points += placed;
        }
    }
    return s;
}

GlintResult glint_ndf(GlintInput g) {
    // The grid (its scale, stretch and level) is the material's, from its
    // own values, so that maps never move it; the pixel's (mapped) values
    // set only what is drawn on it: P_g, the half-vector cells, and the
    // density as a factor rho on every cell's population.
    Biscale b = biscale(g);
    Biscale b0 = biscale(g.wm, uRoughness, uMicroRoughness);
    float rho = g.density / max(uDensity, 1e-30);
    // Grid space: texture space stretched by the meso anisotropy (area-
    // preserving) and scaled by sigma in [1, 2), so that a cell of level L
    // (side 2^L grid units) holds exactly 4^(L + Lambda) microdetails, with
    // Lambda = ceil(log4 N_mu): nested cells hold a quarter each, and a cell's
    // microdetails fill a 2^(L + Lambda) square layout slot for slot.
    float lambda = ceil(0.5 * log2(max(uDensity, 1e-30)));
    float sigma = exp2(lambda - 0.5 * log2(max(uDensity, 1e-30)));
    vec2 stretch = p_aniso_glints ? b0.alpha_mu / sqrt(b0.alpha_mu.x * b0.alpha_mu.y) : vec2(1.0);
    Footprint f = footprint(g.uv, g.uvTile, g.duvdx, g.duvdy, stretch * sigma, uMaxAnisotropy);
    // The material's grid: cells of level C hold about cell_count reflecting
    // microdetails where P_g peaks (the normal half vector). Every pixel,
    // near or far, counts on it, so every pixel sees the same microdetails.
    // level_bias moves the grid (between two levels, both count, with shares
    // 1 - t and t): the cost changes, the statistics do not.
    float p_peak = (b0.alpha_l.x * b0.alpha_l.y) / (b0.alpha_g.x * b0.alpha_g.y);
    float C = floor(0.5 * log2(p_cell_count / p_peak) + 0.5) - lambda + p_level_bias;
    // Far: a footprint wider than FPP_FAR_CELLS of those cells (N P_g in the
    // thousands) counts on coarser cells, the level rising continuously with
    // its area (two levels with shares), so that its work stays bounded; its
    // statistics stay exact, and only there does the set of microdetails
    // depend on the distance (a zoom fades them from one level to the next).
    float far = 0.5 * log2(max(f.major * f.minor, 1e-37) / FPP_FAR_CELLS);
    float lod = clamp(max(C, far), -30.0, 28.0);
    float most = far > C ? float(FPP_FAR_POINTS) : float(FPP_MAX_POINTS);
    // the cells a level spans: beyond the cap move up by whole levels,
    // keeping the share t, rather than let the cap cut the footprint short
    lod = lod_within_cells(f, lod, float(FPP_MAX_CELLS_PER_LEVEL), 28.0);
    float L0 = floor(lod);
    float t = lod - L0;
    // paraboloid map of the half vector; near the normal a slope s is 2 q,
    // so cells of width alpha_l / 2 in q are one microdetail lobe wide
    vec2 q = g.wm.xy / (1.0 + g.wm.z);
    vec2 hv_cell = 0.5 * b.alpha_l * p_hv_scale;
    // the two levels and their shares, through one call site (one copy of
    // the level's code: see the cost note above)
    FppSum sum = FppSum(0.0, 0.0, 0.0);
    for (int i = 0; i < 2; ++i) {
        float share = i == 0 ? 1.0 - t : t;
        if (share < 0.0001) continue;
        FppSum l = fpp_level(f, int(L0) + i, lambda, rho, b, q, hv_cell, share > 0.9999 ? 1.0 : share, most);
        sum.k += l.k;
        sum.cells += l.cells;
        sum.points += l.points;
    }
    // the population counted is the footprint's, N = N_mu A (A in uv units:
    // the grid area times sigma^2); the shares add to 1
    float n = exp2(2.0 * lambda) * f.area * rho;
    GlintResult r;
    r.D = n > 0.0 ? sum.k / n * b.peak : b.p * b.peak;   // (K / N) D_l(0)
    r.level = lod;
    r.cells = sum.cells;
    r.points = sum.points;
    r.expected = n * b.p;
    r.anisotropy = f.major / f.minor;
    return r;
}
