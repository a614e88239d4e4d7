// Material maps (glintview/maps.py): images in the mesh's own texture
// coordinates (vMapUv: before material.uv_scale and the probe's offset, so a
// map painted on an asset stays on it), mipmapped, wrapping. Each map is a
// program variant (MAP_DENSITY, MAP_ROUGHNESS, MAP_MICRO_ROUGHNESS,
// MAP_DIFFUSE, MAP_F0): a material without maps carries none of this code.
//
// Data maps scale their parameter; colour maps replace theirs:
//   density:          N_mu x value (R). The value is also the coverage of
//                     the specular: the methods estimate D~ with the pixel's
//                     N_mu (E[D~] = D_g), and shade.frag weights it by the
//                     value, so that D~ value = K / (N_mu A) D_l(0): where
//                     the map is 0 there is no glint and no specular, where it
//                     is 1/2 half the glints and half the mean specular.
//   roughness:        alpha_g x value (R along u, G along v), kept in [0.01, 1]
//   micro_roughness:  alpha_l x value (R, G), kept in [0.001, 0.999 alpha_g]
//   diffuse, f0:      the value replaces material.diffuse / material.f0
// Textures must be sampled in uniform control flow (implicit derivatives
// choose the mip level): material_at() is called first thing in main().
#include "lib/material.glsl"

#ifdef MAP_DENSITY
uniform sampler2D uDensityMap;
#endif
#ifdef MAP_ROUGHNESS
uniform sampler2D uRoughnessMap;
#endif
#ifdef MAP_MICRO_ROUGHNESS
uniform sampler2D uMicroRoughnessMap;
#endif
#ifdef MAP_DIFFUSE
uniform sampler2D uDiffuseMap;
#endif
#ifdef MAP_F0
uniform sampler2D uF0Map;
#endif

struct MaterialSample {
    vec2 alpha_g;    // global roughness along u, v
    vec2 alpha_l;    // microdetail roughness along u, v (< alpha_g)
    float density;   // N_mu
    float coverage;  // weight of the specular term (the density map's value; 1 without it)
    vec3 f0;
    vec3 diffuse;
};

MaterialSample material_at(vec2 map_uv) {
    MaterialSample m = MaterialSample(uRoughness, uMicroRoughness, uDensity, 1.0, uF0, uDiffuse);
#ifdef MAP_ROUGHNESS
    m.alpha_g = clamp(uRoughness * texture(uRoughnessMap, map_uv).rg, vec2(0.01), vec2(1.0));
#endif
#ifdef MAP_MICRO_ROUGHNESS
    m.alpha_l = uMicroRoughness * texture(uMicroRoughnessMap, map_uv).rg;
#endif
#if defined(MAP_ROUGHNESS) || defined(MAP_MICRO_ROUGHNESS)
    m.alpha_l = clamp(m.alpha_l, vec2(0.001), 0.999 * m.alpha_g);
#endif
#ifdef MAP_DENSITY
    m.coverage = max(texture(uDensityMap, map_uv).r, 0.0);
    m.density = uDensity * m.coverage;
#endif
#ifdef MAP_DIFFUSE
    m.diffuse = max(texture(uDiffuseMap, map_uv).rgb, vec3(0.0));
#endif
#ifdef MAP_F0
    m.f0 = clamp(texture(uF0Map, map_uv).rgb, vec3(0.0), vec3(1.0));
#endif
    return m;
}
