#version 410 core
// Test program: a method's glint_ndf over an arbitrary footprint. Pixel
// (x, y) sits at R (x s, y s a) in uv, so its footprint is the rectangle
// (s, s a) turned by uAngle; it writes X = D~ / D_g, the cells evaluated and
// the expected count (tests/test_footprint.py: rotated and sheared cases the
// probe scene cannot make).
#include "lib/common.glsl"
#include "lib/material.glsl"
#include "lib/beckmann.glsl"
#include "lib/glint_api.glsl"
#include GLINT_METHOD

uniform float uPixel;     // footprint side along the first axis, uv units
uniform float uAspect;    // second side over the first
uniform float uAngle;     // rotation of the footprint, radians
uniform ivec2 uTile;      // integer texture-coordinate offset
uniform vec3 uHalf;       // half vector, local frame (normalised here)

out vec4 fragColor;

void main() {
    mat2 R = mat2(cos(uAngle), sin(uAngle), -sin(uAngle), cos(uAngle));
    vec2 dx = R * vec2(uPixel, 0.0);
    vec2 dy = R * vec2(0.0, uPixel * uAspect);
    vec2 uv = gl_FragCoord.x * dx + gl_FragCoord.y * dy;
    vec3 wm = normalize(uHalf);
    GlintResult r = glint_ndf(glint_input(uv, uTile, dx, dy, vec3(0.0, 0.0, 1.0), vec3(0.0, 0.0, 1.0), wm));
    fragColor = vec4(r.D / beckmann_D(wm, uRoughness), r.cells, r.expected, 1.0);
}
