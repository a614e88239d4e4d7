#version 410 core
// The shading pass: one glint method (GLINT_METHOD, a file of shaders/glints/)
// behind glint_ndf(), assembled into the microfacet BRDF the same way for all.
#include "lib/common.glsl"
#include "lib/material.glsl"
#include "lib/beckmann.glsl"
#include "lib/glint_api.glsl"
#include GLINT_METHOD

in vec3 vPosition;
in vec3 vNormal;
in vec3 vTangent;
in vec2 vUv;

uniform ivec2 uUvTile;        // integer part of the texture-coordinate offset
uniform vec3 uCameraPos;
uniform vec3 uCameraForward;
uniform bool uOrthographic;
uniform int uLightType;       // 0 directional, 1 point
uniform vec3 uLightDirection; // toward the light (directional), world
uniform vec3 uLightPosition;  // point light, world
uniform float uLightIntensity;
uniform vec3 uLightColor;
uniform int uView;            // glintview/views.py: 0 beauty, 1 ndf-ratio, 2 level, 3 cells, 4 expected, 5 anisotropy

out vec4 fragColor;

void main() {
    // derivatives first, in uniform control flow
    vec2 duvdx = dFdx(vUv);
    vec2 duvdy = dFdy(vUv);

    vec3 n = normalize(vNormal);
    vec3 t = normalize(vTangent - n * dot(n, vTangent));
    vec3 b = cross(n, t);
    mat3 to_local = transpose(mat3(t, b, n));

    vec3 wo = to_local * (uOrthographic ? -uCameraForward : normalize(uCameraPos - vPosition));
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

    bool lit = wo.z > 0.0 && wi.z > 0.0;
    GlintResult r = glint_result(0.0);
    if (wm.z > 0.0 && (lit || uView != 0)) {
        r = glint_ndf(GlintInput(vUv, uUvTile, duvdx, duvdy, wo, wi, wm));
    }

    float value;
    if (uView == 0) {
        vec3 color = vec3(0.0);
        if (lit) {
            vec3 F = fresnel_schlick(uF0, dot(wo, wm));
            float G = smith_G2(wo, wi, uRoughness);
            color = (F * (G * r.D / (4.0 * wo.z * wi.z)) + uDiffuse * INV_PI) * radiance * wi.z;
        }
        fragColor = vec4(color, 1.0);
        return;
    } else if (uView == 1) {
        float dg = beckmann_D(wm, uRoughness);
        value = dg > 0.0 ? r.D / dg : 1.0;
    } else if (uView == 2) {
        value = r.level;
    } else if (uView == 3) {
        value = r.cells;
    } else if (uView == 4) {
        value = r.expected;
    } else {
        value = r.anisotropy;
    }
    // G: whether the beauty view shades this pixel (lit and facing the
    // viewer), so that cell counts can be taken over the work a frame does
    fragColor = vec4(value, lit ? 1.0 : 0.0, 0.0, 1.0);
}
