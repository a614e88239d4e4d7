// Shadows from the glint light (light.shadows; define SHADOWS): a depth map
// rendered from the light (glintview/shadows.py fits it to the scene's
// bounding sphere), read with hardware depth comparison.
//
// Filtering: 2 x 2 taps half a texel either side of the point, each a
// bilinear 2 x 2 comparison (GL_LINEAR on a depth texture with
// GL_COMPARE_REF_TO_TEXTURE): together a 3 x 3 texel tent, soft enough not to
// alias at the edges, narrow enough that a glint is never lit where the light
// is blocked (a blocker wider than two texels gives visibility 0). Against
// nine taps one texel apart (a 4 x 4 tent), measured interleaved in one run
// (llvmpipe, 960 x 540, shade pass): snow 0.97 (smooth) and 0.99 (fpp) of
// the time, sponza 0.90 and 0.95.
//
// Bias: a normal offset (the point moved along the geometric normal by
// about a texel, more where the light grazes, sin of its angle) and a
// constant half texel toward the light: acne would switch glints on and off
// in stripes, so the bias errs on the side of light leaking at contact.
#ifdef SHADOWS
uniform sampler2DShadow uShadowMap;
uniform mat4 uLightViewProj;   // world to the light's clip space
uniform float uShadowTexel;    // world size of one texel at the scene's centre
uniform vec2 uShadowInvSize;   // 1 / the map's size in texels

float shadow_visibility(vec3 p, vec3 ng_world, vec3 wi_world) {
    vec3 n = dot(ng_world, wi_world) < 0.0 ? -ng_world : ng_world;   // the side the light is on
    float c = clamp(dot(n, wi_world), 0.0, 1.0);
    vec3 po = p + n * (uShadowTexel * (0.75 + 1.5 * sqrt(1.0 - c * c))) + wi_world * (0.5 * uShadowTexel);
    vec4 clip = uLightViewProj * vec4(po, 1.0);
    vec3 s = clip.xyz / clip.w * 0.5 + 0.5;
    if (clip.w <= 0.0 || any(lessThan(s, vec3(0.0))) || any(greaterThan(s, vec3(1.0)))) {
        return 1.0;   // outside the map: nothing there casts a shadow
    }
    vec2 h = 0.5 * uShadowInvSize;
    float v = texture(uShadowMap, vec3(s.xy + vec2(-h.x, -h.y), s.z))
            + texture(uShadowMap, vec3(s.xy + vec2(h.x, -h.y), s.z))
            + texture(uShadowMap, vec3(s.xy + vec2(-h.x, h.y), s.z))
            + texture(uShadowMap, vec3(s.xy + vec2(h.x, h.y), s.z));
    return 0.25 * v;
}
#else
float shadow_visibility(vec3 p, vec3 ng_world, vec3 wi_world) {
    return 1.0;
}
#endif
