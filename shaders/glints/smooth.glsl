// @method The smooth Beckmann microfacet BRDF: the limit that every glint method must converge to.
#include "lib/glint_api.glsl"
#include "lib/material.glsl"
#include "lib/beckmann.glsl"

GlintResult glint_ndf(GlintInput g) {
    return glint_result(beckmann_D(g.wm, g.alpha_g));
}
