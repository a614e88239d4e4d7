// The one signature every glint method implements (shaders/README.md).
//
//   GlintResult glint_ndf(GlintInput g);
//
// A method returns the NDF estimate D~(wm) in the units of the smooth
// Beckmann D_g (so that E[D~] = D_g far away); the shading pass assembles
// F G D~ / (4 |n.l| |n.v|) for every method alike, so no method owns the
// normalisation (docs/methods-background.md: the original's factor 1/4 and missing NoL).
//
// The material arrives per pixel in GlintInput (alpha_g, alpha_l, density):
// the scene's values with its maps applied (lib/maps.glsl), so a method that
// reads them from g follows the maps without a line of its own.
#include "lib/material.glsl"

struct GlintInput {
    vec2 uv;      // texture coordinate near the origin: mesh uv + fraction of the offset
    ivec2 uvTile; // integer part of the texture-coordinate offset: absolute uv = uvTile + uv
    vec2 duvdx;   // screen-space derivatives of uv (the pixel footprint)
    vec2 duvdy;
    vec3 wo;      // local frame (x = +u, y = +v, z = normal), unit: toward the viewer
    vec3 wi;      // toward the light
    vec3 wm;      // half vector normalize(wo + wi)
    vec2 alpha_g; // global Beckmann roughness along u and v at this pixel (uRoughness, times its map)
    vec2 alpha_l; // microdetail roughness along u and v, below alpha_g (uMicroRoughness, times its map)
    float density;// N_mu, microdetails per unit of texture area at this pixel (uDensity, times its map)
};

// The input with the material's own values (no maps): for test programs.
GlintInput glint_input(vec2 uv, ivec2 tile, vec2 duvdx, vec2 duvdy, vec3 wo, vec3 wi, vec3 wm) {
    return GlintInput(uv, tile, duvdx, duvdy, wo, wi, wm, uRoughness, min(uMicroRoughness, uRoughness * 0.999),
                      uDensity);
}

struct GlintResult {
    float D;          // NDF estimate D~(wm), 1/sr over projected area
    float level;      // continuous level of detail: log2 of the cell size in texture units
    float cells;      // texture cells evaluated for this pixel
    float expected;   // expected reflecting count N P_g in the footprint
    float anisotropy; // footprint anisotropy after the max-anisotropy clamp
    float points;     // microdetails placed (and tested against the footprint) for this pixel
};

GlintResult glint_result(float D) {
    return GlintResult(D, 0.0, 0.0, 0.0, 1.0, 0.0);
}
