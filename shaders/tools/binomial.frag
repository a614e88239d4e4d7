#version 410 core
// Test program: one Binomial(uN, uP) draw per pixel, uniforms from the hash
// seeded by the pixel and uSeed. The ruler compares the histogram with the
// exact probability mass function (tests/test_binomial.py).
#include "lib/hash.glsl"
#include "lib/binomial.glsl"

uniform float uN;
uniform float uP;
uniform uint uSeed;
uniform float uQuantile;  // in (0, 1): every pixel uses this quantile instead of a random one

out vec4 fragColor;

void main() {
    uvec4 h = pcg4d(uvec4(uvec2(gl_FragCoord.xy), uSeed, 0xB1u));
    float u = uQuantile > 0.0 && uQuantile < 1.0 ? uQuantile : u01(h.x);
    fragColor = vec4(binomial_draw(uN, uP, u, u01(h.y)), 0.0, 0.0, 1.0);
}
