// The one signature every glint method implements (shaders/README.md).
//
//   GlintResult glint_ndf(GlintInput g);
//
// A method returns the NDF estimate D~(wm) in the units of the smooth
// Beckmann D_g (so that E[D~] = D_g far away); the shading pass assembles
// F G D~ / (4 |n.l| |n.v|) for every method alike, so no method owns the
// normalisation (docs/methods-background.md: the original's factor 1/4 and missing NoL).

struct GlintInput {
    vec2 uv;      // texture coordinate near the origin: mesh uv + fraction of the offset
    ivec2 uvTile; // integer part of the texture-coordinate offset: absolute uv = uvTile + uv
    vec2 duvdx;   // screen-space derivatives of uv (the pixel footprint)
    vec2 duvdy;
    vec3 wo;      // local frame (x = +u, y = +v, z = normal), unit: toward the viewer
    vec3 wi;      // toward the light
    vec3 wm;      // half vector normalize(wo + wi)
};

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
