#version 410 core
// Test program for lib/environment.glsl (tests/test_environment_gl.py): pixel (x, y) of a W x H target
// is the map direction of equirectangular texel (x, y); uMode picks what is written.
#include "lib/common.glsl"
#include "lib/beckmann.glsl"
#include "lib/environment.glsl"

uniform int uMode;      // 0 env_irradiance(d), 1 env_background_lod(d, 0), 2 env_specular(d, d, uAlpha, uF0Test), 3 env_background(d)
uniform vec2 uAlpha;
uniform vec3 uF0Test;
uniform vec2 uSize;
out vec4 fragColor;

void main() {
    vec2 uv = gl_FragCoord.xy / uSize;  // row r of the read-back array is at y = r + 0.5: map row r, v = (r + 0.5) / H
    float p = PI * (1.0 - 2.0 * uv.x), t = PI * uv.y;
    vec3 d = vec3(sin(t) * cos(p), sin(t) * sin(p), cos(t));
    // the test's directions are in the map; a rotation turns them back into the world
    float c = cos(uEnvRotation), s = sin(uEnvRotation);
    d = vec3(c * d.x - s * d.y, s * d.x + c * d.y, d.z);
    vec3 v = uMode == 3 ? env_background(d) : vec3(0.0);
    if (uMode == 0) v = env_irradiance(d);
    else if (uMode == 1) v = env_background_lod(d, 0.0);
    else if (uMode == 2) v = env_specular(d, d, uAlpha, uF0Test);
    fragColor = vec4(v, 1.0);
}
