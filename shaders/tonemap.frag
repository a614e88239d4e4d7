#version 410 core
// The tonemap pass: HDR shading result to 8-bit sRGB. The beauty view gets
// exposure and a filmic curve; the scalar views get a colour ramp over the
// range of glintview/views.py.
#include "lib/common.glsl"

uniform sampler2D uHdr;
uniform int uView;
uniform float uExposure;      // stops
uniform vec2 uViewRange;      // ramp [lo, hi]
uniform bool uViewLog;        // ramp over log2(value)
uniform vec3 uBackground;     // where no surface was drawn (linear)
uniform bool uEnvBackground;  // the background pass drew the environment there (alpha 0, radiance in RGB)
uniform float uRampPos[5];
uniform vec3 uRampColor[5];

out vec4 fragColor;

// Narkowicz's fit of the ACES filmic curve (2015).
vec3 filmic(vec3 x) {
    return clamp((x * (2.51 * x + 0.03)) / (x * (2.43 * x + 0.59) + 0.14), 0.0, 1.0);
}

vec3 srgb(vec3 c) {
    return mix(c * 12.92, 1.055 * pow(c, vec3(1.0 / 2.4)) - 0.055, step(vec3(0.0031308), c));
}

vec3 ramp(float t) {
    vec3 c = uRampColor[0];
    for (int i = 1; i < 5; ++i) {
        float w = saturate((t - uRampPos[i - 1]) / (uRampPos[i] - uRampPos[i - 1]));
        c = t >= uRampPos[i - 1] ? mix(uRampColor[i - 1], uRampColor[i], w) : c;
    }
    return c;
}

void main() {
    vec4 hdr = texelFetch(uHdr, ivec2(gl_FragCoord.xy), 0);
    vec3 c;
    if (hdr.a <= 0.0 && !(uEnvBackground && uView == 0)) {
        c = uBackground;
    } else if (uView == 0) {
        c = filmic(max(hdr.rgb, 0.0) * exp2(uExposure));
    } else {
        float v = uViewLog ? log2(max(hdr.r, 1e-30)) : hdr.r;
        c = ramp(saturate((v - uViewRange.x) / (uViewRange.y - uViewRange.x)));
    }
    fragColor = vec4(srgb(clamp(c, 0.0, 1.0)), 1.0);
}
