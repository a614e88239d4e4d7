// @method Zirr & Kaplanyan 2016: one binomial count per texture cell and half-vector cell, nested power-of-two grids
// @param swizzle bool true "coherent index swizzle: each coarser level keeps a representative of the finer one"
// @param hv_jitter bool true "per-texture-cell random offset of the half-vector grid, so glints do not change all at once"
// @param hv_scale float 1.0 range=0.125:8 scale=log "half-vector cell width in units of alpha_l"
// @param aniso_glints bool true "stretch the texture grid by the meso-roughness anisotropy (glints follow brushing)"
// @param coverage choice count choices=weight|count|points define "partly covered cells: weight their counts (talk), count the covered share (exact variance), or place the reflecting microdetails and count those inside (exact variance and flicker)"
// @param level_blend choice linear choices=linear|split "two levels: blend their estimates (talk; smears transitions) or split the footprint's microdetails between them (exact variance)"
// @param level_bias float 0.0 range=-4:4 "shift of the level of detail: negative is finer and sparkier, positive smoother"
//
// The method of the talk (Zirr & Kaplanyan, i3D 2016; docs/methods-background.md), every part switchable:
//  1. biscale Beckmann, P_g = D_g / D_l(0)                      (lib/biscale.glsl)
//  2. a nested power-of-two texture-space grid, the footprint sampled along
//     its long axis, two levels blended by the fractional level  (lib/footprint.glsl)
//  3. one binomial draw per (texture cell, half-vector cell)    (lib/binomial.glsl)
//  4. a paraboloid half-vector grid, cells as wide as alpha_l, jittered per cell
//  5. coherent index swizzling between levels
//  6. anisotropic glints: the grid stretched by alpha_mu's anisotropy
//  7. randomised density per cell (material.density_randomization)
#include "lib/glint_api.glsl"
#include "lib/biscale.glsl"
#include "lib/hash.glsl"
#include "lib/binomial.glsl"
#include "lib/footprint.glsl"

uniform bool p_swizzle;
uniform bool p_hv_jitter;
uniform float p_hv_scale;
uniform bool p_aniso_glints;
// P_COVERAGE (a define: the points rule's loop should not ride along when off): 0 weight, 1 count, 2 points
#ifndef P_COVERAGE
#define P_COVERAGE 1
#endif
uniform int p_level_blend; // 0 linear, 1 split
uniform float p_level_bias;

// The level is raised where a footprint would need more cells than this
// (max anisotropy above 16, a negative level bias), so the cap is never what
// decides which part of a footprint is counted.
#define ZK16_MAX_CELLS_PER_LEVEL 192
#define ZK16_MAX_POINTS 16  // points mode: cells with more reflecting microdetails use the count rule
const uint ZK16_SEED = 0x2016u;

// The seed key of a cell. Talk: "always shift grid cell indices such that the
// lowest bit is set" so that the seed of child 2j re-appears in parent j. We
// strip the trailing zero bits of each axis and keep, beside the odd part,
// the level at which that index first appeared (L + stripped bits): child
// (2i, 2j) at level L and parent (i, j) at L + 1 share a key, while two cells
// of one level never do (the bare odd part would give 1, 2, 4, 8 ... one
// seed, which is why the original needed its start offset of ~100).
uint axis_key(uint x, int L, out int first_level) {
    if (x == 0u) {               // no odd part: a key of its own per level
        first_level = L + 32;
        return 0u;
    }
    int tz = findLSB(x);
    first_level = L + tz;
    // arithmetic shift: a negative index -2j must give -j, its parent
    return uint(int(x) >> tz);
}

uvec4 cell_random(uvec2 cell, int L) {
    uvec4 key;
    if (p_swizzle) {
        int lx, ly;
        key.x = axis_key(cell.x, L, lx);
        key.y = axis_key(cell.y, L, ly);
        key.z = uint(lx + 1024) | (uint(ly + 1024) << 16u);
    } else {
        key.xy = cell;
        key.z = uint(L + 1024);
    }
    key.w = ZK16_SEED;
    return pcg4d(key);
}

struct LevelSum {
    float k;      // counted reflecting microdetails (weighted in weight mode)
    float n;      // microdetails they were counted from
    float cells;  // cells visited with non-zero coverage
    float points; // microdetails placed and tested (coverage=points)
};

// share: the fraction of the footprint's microdetails this level counts
// (1 except in the split blend).
LevelSum zk16_level(Footprint f, int L, Biscale b, float density, vec2 q, vec2 hv_cell, float share) {
    LevelSum s = LevelSum(0.0, 0.0, 0.0, 0.0);
    float cs = exp2(float(L));
    CellWalk walk = cell_walk(f, L);   // lib/footprint.glsl
    float a = walk.a, h = walk.h, r = walk.r;
    vec2 e1 = walk.e1, e2 = walk.e2, cc = walk.cc;
    bool swap = walk.swap;
    // a cell is treated as a square of half-width r in the rectangle's frame:
    // exact coverage when the footprint is axis-aligned
    float inv_cell_area = 1.0 / (4.0 * r * r);
    float cell_n = density * cs * cs * share;   // stretch preserves area: cs^2 of uv
    int visited = 0;
    bool capped = false;
    for (int ix = walk.x0; ix <= walk.x1 && !capped; ++ix) {
        int y0, y1;
        cell_walk_rows(walk, ix, y0, y1);
        for (int iy = y0; iy <= y1; ++iy) {
            vec2 d = vec2(float(ix), float(iy)) + 0.5 - cc;
            float da = dot(d, e1);
            float db = dot(d, e2);
            float w = max(0.0, min(da + r, a) - max(da - r, -a)) * max(0.0, min(db + r, h) - max(db - r, -h))
                      * inv_cell_area;
            if (w <= 0.0) continue;  // the square's projections bound the cell's: no overlap
            if (visited >= ZK16_MAX_CELLS_PER_LEVEL) {
                capped = true;
                break;
            }
            ++visited;
            uvec2 cell = cell_walk_cell(walk, ix, iy);
            uvec4 rnd = cell_random(cell, L);
            float n = cell_n;
            if (uDensityRandomization > 0.0) {
                // talk: "randomize the microdetail density per texture grid
                // cell"; log-normal with mean 1 so E[N] is unchanged
                float sg = uDensityRandomization;
                n *= exp(sg * normal_quantile(u01(rnd.x)) - 0.5 * sg * sg);
            }
            vec2 jitter = p_hv_jitter ? vec2(u01(rnd.z), u01(rnd.w)) : vec2(0.0);
            ivec2 hc = ivec2(floor(q / hv_cell + jitter));
            uvec4 hr = pcg4d(uvec4(rnd.x, rnd.y, uint(hc.x), uint(hc.y)));
            float u = u01(hr.x);
            float round_r = u01(rnd.y);  // fixed per cell: the cell's own microdetail count
#if P_COVERAGE == 2
            {
                // The cell's reflecting microdetails, drawn for the whole
                // cell, each at a fixed random place in it (seeded by the
                // cell and half-vector cell, so they stay put as the
                // footprint moves); the footprint counts those inside. The
                // count inside is Binomial(covered area x n, P_g) as in the
                // exact model, and as the footprint moves glints enter and
                // leave it one by one, as microdetails do.
                float kc = binomial_draw(n, b.p, u, round_r);
                kc = floor(kc + u01(hr.y));  // the normal branch's count is not an integer: place whole points
                float k = kc;
                if (w < 0.9999) {
                    if (kc <= float(ZK16_MAX_POINTS)) {
                        k = 0.0;
                        for (int j = 0; j < ZK16_MAX_POINTS; ++j) {
                            if (float(j) >= kc) break;
                            uvec4 pr = pcg4d(uvec4(hr.z, hr.w, uint(j), 0x9017u));
                            vec2 at = vec2(u01(pr.x), u01(pr.y));  // cell-local, unswapped axes
                            vec2 dp = vec2(float(ix), float(iy)) + (swap ? at.yx : at) - cc;
                            k += (abs(dot(dp, e1)) <= a && abs(dot(dp, e2)) <= h) ? 1.0 : 0.0;
                            s.points += 1.0;
                        }
                    } else {
                        // many: thin the whole-cell count by the coverage with
                        // random numbers of its own (using u again would tie
                        // the thinning to the count: biased)
                        k = binomial_draw(kc, w, u01(hr.z), u01(hr.w));
                    }
                }
                s.k += k;
                s.n += w * n;
            }
#elif P_COVERAGE == 1
            {
                // count the microdetails inside the footprint only: a cell
                // covered by w holds w n of them, so the footprint's total is
                // Binomial(sum w n, P_g), the exact model's variance
                float nw = w * n;
                s.k += binomial_draw(nw, b.p, u, round_r);
                s.n += nw;
            }
#else
            {
                s.k += w * binomial_draw(n, b.p, u, round_r);
                s.n += w * n;
            }
#endif
            s.cells += 1.0;
        }
    }
    if (P_COVERAGE == 2 && !capped) {
        // points are counted against the exact rectangle, so the population
        // they are drawn from is the rectangle's: N_mu A share (a fixed
        // denominator; the cells' approximate coverages only guide the walk)
        s.n = density * f.area * share;
    }
    return s;
}

GlintResult glint_ndf(GlintInput g) {
    Biscale b = biscale(g);
    // Heitz: anisotropic roughness equals a stretched isotropic surface, so
    // the grid is stretched (area-preserving) along the rougher meso axis
    vec2 stretch = p_aniso_glints ? b.alpha_mu / sqrt(b.alpha_mu.x * b.alpha_mu.y) : vec2(1.0);
    Footprint f = footprint(g.uv, g.uvTile, g.duvdx, g.duvdy, stretch, uMaxAnisotropy);
    float lod = clamp(f.lod + p_level_bias, -31.0, 30.0);
    // cells the fine level spans (at most 34 x 4 = 136 up to the talk's 16:1):
    // beyond the cap (max anisotropy above 16, a negative level bias) move up
    // by whole levels, keeping the blend fraction, rather than let the cap cut
    // the footprint short
    lod = lod_within_cells(f, lod, float(ZK16_MAX_CELLS_PER_LEVEL), 29.0);
    float L0 = floor(lod);
    float t = lod - L0;
    // paraboloid map of the half vector; near the normal a slope s is 2 q,
    // so cells of width alpha_l / 2 in q are one microdetail lobe wide
    vec2 q = g.wm.xy / (1.0 + g.wm.z);
    vec2 hv_cell = 0.5 * b.alpha_l * p_hv_scale;

    // Linear (talk): D~ = mix(X0, X1, t) of the two levels' estimates; the
    // mix of two partly independent estimates has less variance than either
    // (docs/accuracy.md: about 0.71 of the contrast mid-transition if independent).
    // Split: the fine level counts a share 1 - t of the footprint's
    // microdetails and the coarse level the share t; counts of disjoint
    // populations add, so the total is Binomial(N, P_g) with the exact
    // variance at every t, and with fixed random numbers each count moves
    // monotonically with t (no popping as the level changes).
    bool split = p_level_blend == 1;
    LevelSum s0 = LevelSum(0.0, 0.0, 0.0, 0.0);
    LevelSum s1 = LevelSum(0.0, 0.0, 0.0, 0.0);
    if (t < 0.9999) s0 = zk16_level(f, int(L0), b, g.density, q, hv_cell, split ? 1.0 - t : 1.0);
    if (t > 0.0001) s1 = zk16_level(f, int(L0) + 1, b, g.density, q, hv_cell, split ? t : 1.0);
    float frac;
    if (split) {
        float n = s0.n + s1.n;
        frac = n > 0.0 ? (s0.k + s1.k) / n : b.p;
    } else {
        float x0 = s0.n > 0.0 ? s0.k / s0.n : b.p;
        float x1 = s1.n > 0.0 ? s1.k / s1.n : b.p;
        frac = t < 0.9999 ? (t > 0.0001 ? mix(x0, x1, t) : x0) : x1;
    }
    float cells = s0.cells + s1.cells;
    GlintResult r;
    r.D = frac * b.peak;   // (K / N) D_l(0)
    r.level = lod;
    r.cells = cells;
    r.points = s0.points + s1.points;
    r.expected = g.density * f.area * b.p;
    r.anisotropy = f.major / f.minor;
    return r;
}
