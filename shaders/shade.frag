#version 410 core
// The shading pass: one glint method (GLINT_METHOD, a file of shaders/glints/)
// behind glint_ndf(), assembled into the microfacet BRDF the same way for all.
#include "lib/common.glsl"
#include "lib/material.glsl"
#include "lib/beckmann.glsl"
#include "lib/glint_api.glsl"
#include "lib/maps.glsl"
#include "lib/shadow.glsl"
#include "lib/environment.glsl"
#include GLINT_METHOD

in vec3 vPosition;
in vec3 vNormal;
in vec3 vTangent;
in vec2 vUv;
in vec2 vMapUv;

uniform ivec2 uUvTile;        // integer part of the texture-coordinate offset
uniform vec3 uCameraPos;
uniform vec3 uCameraForward;
uniform bool uOrthographic;
uniform int uLightType;       // 0 directional, 1 point
uniform vec3 uLightDirection; // toward the light (directional), world
uniform vec3 uLightPosition;  // point light, world
uniform float uLightIntensity;
uniform vec3 uLightColor;
uniform int uView;            // glintview/views.py: 0 beauty, 1 ndf-ratio, 2 level, 3 cells, 4 expected, 5 anisotropy, 6 points

out vec4 fragColor;

void main() {
    // derivatives and map lookups first, in uniform control flow
    MaterialSample mat = material_at(vMapUv);
    vec2 duvdx = dFdx(vUv);
    vec2 duvdy = dFdy(vUv);
    // A footprint side is at most 2^29 uv units (the probe's widest, extent 1e7 at tilt 89.9: 3.6e8):
    // past that, material.uv_scale took float32 out of range (N_mu A beyond 3e38) while every method
    // is at its smooth limit anyway (N_mu A of 1e17 and more at a density of 1)
    const float FOOTPRINT_MAX = 536870912.0;
    duvdx *= min(1.0, FOOTPRINT_MAX / max(length(duvdx), 1e-30));
    duvdy *= min(1.0, FOOTPRINT_MAX / max(length(duvdy), 1e-30));
    vec3 dpdx = dFdx(vPosition);
    vec3 dpdy = dFdy(vPosition);

    vec3 n = normalize(vNormal);
    vec3 n_world = n;
    vec3 t = normalize(vTangent - n * dot(n, vTangent));
    vec3 b = cross(n, t);
    mat3 to_local = transpose(mat3(t, b, n));

    vec3 wo_world = uOrthographic ? -uCameraForward : normalize(uCameraPos - vPosition);
    vec3 wo = to_local * wo_world;
    vec3 wi_world;
    vec3 radiance = uLightColor * uLightIntensity;
    if (uLightType == 0) {
        wi_world = normalize(uLightDirection);
    } else {
        vec3 d = uLightPosition - vPosition;
        float d2 = max(dot(d, d), 1e-12);
        wi_world = d * inversesqrt(d2);
        radiance /= d2;
    }
    vec3 wi = to_local * wi_world;
    vec3 wm = normalize(wo + wi);

    // The interpolated (shading) normal may face away from the viewer or the
    // light where the triangle itself faces both: at silhouettes and crests
    // of a smooth mesh. The specular term then has no valid frame and is 0
    // (the same for every method); the diffuse body does not depend on the
    // view, and where the shading normal turns from the light it takes the
    // cosine of the geometric normal (the triangle's own, turned toward the
    // viewer, since a visible triangle faces it), so a lit surface is never
    // black. Where both see the light nothing changes.
    bool lit = wo.z > 0.0 && wi.z > 0.0;
    vec3 ng = cross(dpdx, dpdy);
    float ng_len2 = dot(ng, ng);
    ng = ng_len2 > 0.0 ? ng * inversesqrt(ng_len2) : n;
    ng = dot(ng, wo_world) < 0.0 ? -ng : ng;
    float diffuse_cos = wi.z > 0.0 ? wi.z : max(dot(ng, wi_world), 0.0);
    // the light's visibility (lib/shadow.glsl; 1 without light.shadows):
    // direct light and glints alike, so no glint sparkles in a shadow
    float visible = shadow_visibility(vPosition, ng, wi_world);
    radiance *= visible;
    GlintResult r = glint_result(0.0);
    if (wm.z > 0.0 && ((lit && visible > 0.0) || uView != 0)) {
        r = glint_ndf(GlintInput(vUv, uUvTile, duvdx, duvdy, wo, wi, wm, mat.alpha_g, mat.alpha_l, mat.density));
    }

    float value;
    if (uView == 0) {
        vec3 color = mat.diffuse * INV_PI * radiance * diffuse_cos;
#ifdef ENVIRONMENT
        // The environment lights the smooth part of the material: the diffuse
        // body by its irradiance, and the specular lobe prefiltered at alpha_g
        // (E[D~] = D_g: the glints' mean), weighted like the glints by the
        // density map's coverage. The environment's own glints are not drawn:
        // every glint method counts microdetails toward one light direction,
        // and an environment is a light from every direction (README).
        color += mat.diffuse * env_irradiance(n_world);
        color += env_specular(wo_world, n_world, mat.alpha_g, mat.f0) * mat.coverage;
#endif
        if (lit && visible > 0.0) {
            vec3 F = fresnel_schlick(mat.f0, dot(wo, wm));
            float G = smith_G2(wo, wi, mat.alpha_g);
            // mat.coverage: the density map's weight (lib/maps.glsl)
            color += F * (G * r.D * mat.coverage / (4.0 * wo.z * wi.z)) * radiance * wi.z;
        }
        // A: the pixel's footprint in (scaled) texture space, |duv/dx x duv/dy|
        // in uv units^2 (never 0 on a surface: 0 marks the background), from
        // which the viewer shows texels and microdetails per pixel
        fragColor = vec4(color, max(abs(duvdx.x * duvdy.y - duvdx.y * duvdy.x), 1e-37));
        return;
    } else if (uView == 1) {
        float dg = beckmann_D(wm, mat.alpha_g);
        value = dg > 0.0 ? r.D / dg : 1.0;
    } else if (uView == 2) {
        value = r.level;
    } else if (uView == 3) {
        value = r.cells;
    } else if (uView == 6) {
        value = r.points;
    } else if (uView == 4) {
        value = r.expected;
    } else {
        value = r.anisotropy;
    }
    // G: whether the beauty view shades this pixel (lit and facing the
    // viewer), so that cell counts can be taken over the work a frame does;
    // B, in the cells view: the points too, the other unit of that work
    // (one frame gives the bench both)
    fragColor = vec4(value, lit ? 1.0 : 0.0, uView == 3 ? r.points : 0.0, 1.0);
}
