#version 410 core
// Test program: u01() of the 32-bit integers uBase + x along each row
// (tests/test_hash.py checks that 0 and 1 never occur, even for the extremes).
#include "lib/hash.glsl"

uniform uint uBase;

out vec4 fragColor;

void main() {
    fragColor = vec4(u01(uBase + uint(gl_FragCoord.x)), 0.0, 0.0, 1.0);
}
