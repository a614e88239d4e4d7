// @method The unstable baseline the talk rejects: one binomial draw per pixel, seeded from its footprint
//
// Talk: "We could directly apply this model to the footprint of each pixel
// ... However, this would lead to highly unstable results ... it is unclear
// how to stably and coherently seed individual pixels across multiple
// frames." The count is exact for a static image (N = N_mu times the
// footprint's area), but any motion of the footprint reseeds the pixel.
#include "lib/glint_api.glsl"
#include "lib/biscale.glsl"
#include "lib/hash.glsl"
#include "lib/binomial.glsl"
#include "lib/footprint.glsl"

GlintResult glint_ndf(GlintInput g) {
    Biscale b = biscale(g);
    Footprint f = footprint(g.uv, g.uvTile, g.duvdx, g.duvdy, vec2(1.0), uMaxAnisotropy);
    float n = g.density * f.area;
    // the seed is the footprint itself: its position's bits and its size
    uvec4 rnd = pcg4d(uvec4(floatBitsToUint(f.frac.x) ^ uint(f.base.x), floatBitsToUint(f.frac.y) ^ uint(f.base.y),
                            floatBitsToUint(f.area), 0x5EEDu));
    vec2 q = g.wm.xy / (1.0 + g.wm.z);
    ivec2 hc = ivec2(floor(q / (0.5 * b.alpha_l) + vec2(u01(rnd.z), u01(rnd.w))));
    uvec4 hr = pcg4d(uvec4(rnd.x, rnd.y, uint(hc.x), uint(hc.y)));
    float k = binomial_draw(n, b.p, u01(hr.x), u01(hr.y));
    GlintResult r;
    r.D = n > 0.0 ? k / n * b.peak : b.p * b.peak;
    r.level = f.lod;
    r.cells = 1.0;
    r.points = 0.0;
    r.expected = n * b.p;
    r.anisotropy = f.major / f.minor;
    return r;
}
