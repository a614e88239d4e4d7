#version 410 core
// Every mesh pass (depth pre-pass and shading) uses this vertex shader, so
// that the shading pass's depth test EQUAL matches the pre-pass exactly.
in vec3 in_position;
in vec3 in_normal;
in vec3 in_tangent;
in vec2 in_uv;

uniform mat4 uViewProj;
uniform vec2 uUvFrac;   // fractional part of the texture-coordinate offset
uniform vec2 uUvScale;  // material.uv_scale: glint density and maps are per unit of scaled uv

out vec3 vPosition;
out vec3 vNormal;
out vec3 vTangent;
out vec2 vUv;
out vec2 vMapUv;   // the mesh's own uv: where the maps are sampled (lib/maps.glsl)

invariant gl_Position;

void main() {
    vPosition = in_position;
    vNormal = in_normal;
    vTangent = in_tangent;
    vUv = in_uv * uUvScale + uUvFrac;
    vMapUv = in_uv;
    gl_Position = uViewProj * vec4(in_position, 1.0);
}
