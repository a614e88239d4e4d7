#version 410 core
// The environment behind the scene (environment.background): drawn after
// the shading pass where no surface was (depth test <= against the cleared
// 1.0), into the HDR target with alpha 0, so the image's A still marks the
// surfaces and the tonemap pass shows the radiance instead of its grey.
#include "lib/common.glsl"
#include "lib/environment.glsl"

uniform mat4 uInvViewProj;   // clip to world
uniform vec2 uViewport;      // the target's size in pixels

out vec4 fragColor;

void main() {
    vec2 ndc = gl_FragCoord.xy / uViewport * 2.0 - 1.0;
    vec4 near = uInvViewProj * vec4(ndc, -1.0, 1.0);
    vec4 far = uInvViewProj * vec4(ndc, 1.0, 1.0);
    // the view ray through the pixel (for an orthographic camera every ray is the view direction)
    vec3 dir = normalize(far.xyz / far.w - near.xyz / near.w);
    fragColor = vec4(env_background(dir), 0.0);
    gl_FragDepth = 1.0;
}
