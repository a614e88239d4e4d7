#version 410 core
// Test program: the per-cell random numbers of zk16 for a block of cells of
// one level: pixel (x, y) shows cell uOrigin + (x, y) at level uLevel
// (tests/test_hash.py checks uniformity, independence and the swizzle).
#include "glints/zk16.glsl"

uniform uvec2 uOrigin;
uniform int uLevel;

out vec4 fragColor;

void main() {
    uvec4 r = cell_random(uOrigin + uvec2(gl_FragCoord.xy), uLevel);
    fragColor = vec4(u01(r.x), u01(r.y), u01(r.z), u01(r.w));
}
