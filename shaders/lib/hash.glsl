// Integer hashing: no fract(sin(x)) (docs/methods-background.md: it collapses on llvmpipe and
// repeats far from the origin). pcg4d is Jarzynski & Olano's 4D PCG variant
// ("Hash Functions for GPU Rendering", JCGT 2020): full 32-bit avalanche on
// every output from every input, and four independent outputs per call.
uvec4 pcg4d(uvec4 v) {
    v = v * 1664525u + 1013904223u;
    v.x += v.y * v.w; v.y += v.z * v.x; v.z += v.x * v.y; v.w += v.y * v.z;
    v ^= v >> 16u;
    v.x += v.y * v.w; v.y += v.z * v.x; v.z += v.x * v.y; v.w += v.y * v.z;
    return v;
}

// A uniform in the open interval (0, 1): 23 bits, offset by half a step so
// that neither 0 nor 1 occurs (the inverse CDFs below are finite on it).
// Every step is exact in float32: k 2^-23 + 2^-24 for k < 2^23 lies in
// [2^-24, 1 - 2^-24]. (With 24 bits, (k + 0.5) 2^-24 rounds to exactly 1.)
float u01(uint x) {
    return float(x >> 9u) * (1.0 / 8388608.0) + (1.0 / 16777216.0);
}
